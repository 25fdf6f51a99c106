"""A set commissioned at one temperature, run at others: what resistance tracking buys.

Commissions each unit at ``--commission-c`` (the set carries no temperature), then runs
the verification battery on the same unit at each of ``--temperatures`` with the law as
commissioned (tracking the armature resistance from the measured current) and, as the
baseline in the same run, with ``track_resistance`` off. Prints per unit and in total
the steps passed and the law's tracked resistance ratio against the simulator's
(labelled: the truth enters only that column).

.venv/bin/python bench/temperature_drift.py [--seed S] [--units N]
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
from bench.seeds import REPORT_SPREAD_SEEDS, is_development_seed  # noqa: E402
from core.control.spec import law_from_content  # noqa: E402
from hardware.simulated import SimulatedThrottle  # noqa: E402

#: noise seeds of the commissioning run and of the batteries (not development seeds)
COMMISSION_NOISE, BATTERY_NOISE = 41, 42


def score(content: dict[str, Any], address: str, temperature_c: float, track: bool) -> Any:
    variant = copy.deepcopy(content)
    variant["controller"]["settings"]["track_resistance"] = track
    law = law_from_content(variant)
    driver = SimulatedThrottle(address, seed=BATTERY_NOISE, temperature_c=temperature_c)
    result = run_battery(driver, law)
    truth = driver.unit.resistance_at(temperature_c) / driver.unit.resistance_at(20.0)
    return result.passed, law.resistance_ratio, truth


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=REPORT_SPREAD_SEEDS[0])
    ap.add_argument("--units", type=int, default=4)
    ap.add_argument("--temperatures", default="-40,20,120")
    ap.add_argument("--commission-c", type=float, default=20.0)
    args = ap.parse_args()
    if is_development_seed(args.seed):
        print(f"note: spread seed {args.seed} is a development seed (bench/seeds.py)")
    temps = [float(t) for t in args.temperatures.split(",")]
    addresses = ["nominal"] + [f"spread:{args.seed}:{i}" for i in range(args.units - 1)]
    totals = {(t, k): 0 for t in temps for k in (True, False)}
    print(f"commissioned at {args.commission_c:g} C; battery steps passed of 16")
    print(f"{'unit':<16} {'T [C]':>6} {'tracking':>9} {'fixed':>6} {'R ratio':>8} {'true*':>6}")
    t0 = time.perf_counter()
    for address in addresses:
        driver = SimulatedThrottle(address, seed=COMMISSION_NOISE, temperature_c=args.commission_c)
        content = commission(driver, verify=False).content
        content["controller"].pop("gains", None)
        for t in temps:
            tracked, ratio, truth = score(content, address, t, True)
            fixed, _, _ = score(content, address, t, False)
            totals[(t, True)] += tracked
            totals[(t, False)] += fixed
            print(f"{address:<16} {t:>6.0f} {tracked:>9d} {fixed:>6d} {ratio:>8.3f} {truth:>6.3f}",
                  flush=True)  # fmt: skip
    n = 16 * len(addresses)
    for t in temps:
        print(f"at {t:>4.0f} C: tracking {totals[(t, True)]}/{n}, fixed {totals[(t, False)]}/{n}")
    print("* the simulator's resistance ratio to 20 C, for comparison only")
    print(f"wall {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
