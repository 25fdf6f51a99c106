"""A set commissioned at one temperature, run at others: what resistance tracking buys.

Commissions each unit at ``--commission-c`` (the set carries no temperature), then runs
the verification battery on the same unit at each of ``--temperatures`` with the law as
commissioned and, as the baseline in the same run, with its resistance tracking off.
``--preset tuned-current`` (the default) tracks the armature resistance from the
measured current (``track_resistance``) and runs the battery as commissioned;
``--preset tuned`` (no current signal) tracks it from the edges the dead-zone
adaptation adapts (``track_resistance_from_edges``): each run first adapts for the
commissioning's adaptation time, then runs the battery with the adaptation still on
(:func:`app.experiments.commission.adapted_battery`), or with ``--adaptation frozen``
with the adapted edges and the resistance taken so far frozen. Prints per unit and in
total the steps passed and the law's tracked resistance ratio against the simulator's
(labelled: the truth enters only that column).

.venv/bin/python bench/temperature_drift.py [--preset tuned-current|tuned]
    [--adaptation running|frozen]
    [--seeds 101,202,303] [--units N (nominal + N-1 per seed)]
    [--temperatures -40,20,120] [--commission-c 20]
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.threads import limit_blas_threads

limit_blas_threads()

from app.experiments import commission  # noqa: E402
from app.experiments.battery import run_battery  # noqa: E402
from app.experiments.commission import adapted_battery  # noqa: E402
from bench.seeds import REPORT_SPREAD_SEEDS, is_development_seed  # noqa: E402
from core.control.spec import law_from_content  # noqa: E402
from hardware.simulated import SimulatedThrottle  # noqa: E402

#: noise seeds of the commissioning run and of the batteries (not development seeds)
COMMISSION_NOISE, BATTERY_NOISE = 41, 42
#: the setting that switches each preset's resistance tracking
TRACKING = {"tuned-current": "track_resistance", "tuned": "track_resistance_from_edges"}


def score(
    content: dict[str, Any],
    args: argparse.Namespace,
    address: str,
    temperature_c: float,
    track: bool,
) -> Any:
    variant = copy.deepcopy(content)
    variant["controller"]["settings"][TRACKING[args.preset]] = track
    driver = SimulatedThrottle(address, seed=BATTERY_NOISE, temperature_c=temperature_c)
    if args.preset == "tuned":
        keep = args.adaptation == "running"
        law, result = adapted_battery(driver, variant, keep_adapting=keep)
    else:
        law = law_from_content(variant)
        result = run_battery(driver, law)
    truth = driver.unit.resistance_at(temperature_c) / driver.unit.resistance_at(20.0)
    return result.passed, law.resistance_ratio, truth


def addresses(seeds: list[int], units: int) -> list[str]:
    """The nominal unit, then ``units - 1`` spread units per seed."""
    return ["nominal"] + [f"spread:{s}:{i}" for s in seeds for i in range(units - 1)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", choices=sorted(TRACKING), default="tuned-current")
    ap.add_argument("--adaptation", choices=("running", "frozen"), default="running")
    ap.add_argument("--seeds", "--seed", default=str(REPORT_SPREAD_SEEDS[0]))
    ap.add_argument(
        "--units", type=int, default=4, help="the nominal unit and N-1 spread units per seed"
    )
    ap.add_argument("--temperatures", default="-40,20,120")
    ap.add_argument("--commission-c", type=float, default=20.0)
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    for seed in seeds:
        if is_development_seed(seed):
            print(f"note: spread seed {seed} is a development seed (bench/seeds.py)")
    temps = [float(t) for t in args.temperatures.split(",")]
    units = addresses(seeds, args.units)
    totals = {(t, k): 0 for t in temps for k in (True, False)}
    mode = f", adaptation {args.adaptation}" if args.preset == "tuned" else ""
    print(f"{args.preset}{mode}: commissioned at {args.commission_c:g} C; steps passed of 16")
    print(f"{'unit':<16} {'T [C]':>6} {'tracking':>9} {'fixed':>6} {'R ratio':>8} {'true*':>6}")
    t0 = time.perf_counter()
    for address in units:
        driver = SimulatedThrottle(address, seed=COMMISSION_NOISE, temperature_c=args.commission_c)
        content = commission(driver, controller=args.preset, verify=False).content
        content["controller"].pop("gains", None)
        for t in temps:
            tracked, ratio, truth = score(content, args, address, t, True)
            fixed, _, _ = score(content, args, address, t, False)
            totals[(t, True)] += tracked
            totals[(t, False)] += fixed
            print(f"{address:<16} {t:>6.0f} {tracked:>9d} {fixed:>6d} {ratio:>8.3f} {truth:>6.3f}",
                  flush=True)  # fmt: skip
    n = 16 * len(units)
    for t in temps:
        print(f"at {t:>4.0f} C: tracking {totals[(t, True)]}/{n}, fixed {totals[(t, False)]}/{n}")
    print("* the simulator's resistance ratio to 20 C, for comparison only")
    print(f"wall {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
