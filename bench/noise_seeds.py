"""The nominal unit, commissioned, on noise seeds nobody tuned on: the battery per seed.

Commissions the nominal unit (the commissioning itself on each of ``--commission-seeds``,
since the law is built from what that run measured), builds the ``--controller`` law
from the content alone, and runs the SPEC §3 battery on each of ``--seeds`` (default
20 seeds outside bench/seeds.py's DEVELOPMENT_NOISE_SEEDS). Prints per seed the steps
passed of 16 and each failing item (step, metric, value against limit), and the held
voltage's chatter: the standard deviation and peak-to-peak of the applied voltage over
the last ``--hold-ms`` of each step window, the worst step's figure per seed.

``--estimates calibrated`` runs the set with the dead-zone estimates the start-up
calibration measured (the content's ``adaptation.converged_from``) instead of the
adapted ones, ``--estimates rest-position`` only the limp-home it measured at rest (the
edges adapted), to tell what the adaptation's estimates do to the battery.

.venv/bin/python bench/noise_seeds.py [--controller tuned] [--commission-seeds 41,42,43]
    [--seeds 1001-1020] [--hold-ms 100] [--unit nominal] [--estimates adapted]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.threads import limit_blas_threads

limit_blas_threads()

from app.experiments import commission  # noqa: E402
from app.experiments.battery import run_battery  # noqa: E402
from bench.seeds import DEVELOPMENT_NOISE_SEEDS  # noqa: E402
from core.battery import BatteryResult  # noqa: E402
from core.control.spec import law_from_content  # noqa: E402
from hardware.simulated import SimulatedThrottle  # noqa: E402


def parse_seeds(text: str) -> list[int]:
    """``1001-1020`` or ``41,42,43`` (or a mix) as a list of seeds."""
    out: list[int] = []
    for part in text.split(","):
        if "-" in part.strip()[1:]:
            lo, hi = part.split("-", 1)
            out.extend(range(int(lo), int(hi) + 1))
        else:
            out.append(int(part))
    return out


def hold_chatter(result: BatteryResult, hold_ms: int) -> tuple[float, float, str]:
    """(std, peak-to-peak) [V] of the voltage over each window's last ``hold_ms``, the
    worst step's (by peak-to-peak), and that step's name."""
    worst = (0.0, 0.0, "")
    for s in result.steps:
        v = np.asarray(s.voltage_v)[-hold_ms:]
        p2p = float(v.max() - v.min())
        if p2p >= worst[1]:
            worst = (float(v.std()), p2p, f"{s.from_deg:g}->{s.to_deg:g}")
    return worst


def failing_items(result: BatteryResult) -> list[str]:
    out = []
    for s in result.steps:
        for f in s.metrics.fails:
            value = "never" if f.value is None else f"{f.value:.3g}"
            out.append(f"{s.from_deg:g}->{s.to_deg:g} {f.item} {value}>{f.limit:g}")
    return out


def commissioned_content(unit: str, controller: str, noise_seed: int) -> dict[str, Any]:
    driver = SimulatedThrottle(unit, seed=noise_seed)
    return commission(driver, controller=controller, verify=False).content


def run(content: dict[str, Any], unit: str, seeds: list[int], hold_ms: int) -> int:
    """Print one line per battery seed; returns the seeds passing every step."""
    all_pass = 0
    for seed in seeds:
        result = run_battery(SimulatedThrottle(unit, seed=seed), law_from_content(content))
        std, p2p, where = hold_chatter(result, hold_ms)
        all_pass += result.passed == result.total
        fails = "; ".join(failing_items(result)) or "-"
        print(f"  seed {seed:>5}: {result.passed:>2}/{result.total}  hold std {std:5.2f} V "
              f"p2p {p2p:5.2f} V ({where:>9})  {fails}", flush=True)  # fmt: skip
    return all_pass


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--unit", default="nominal")
    ap.add_argument("--controller", default="tuned")
    ap.add_argument("--commission-seeds", default="41,42,43")
    ap.add_argument("--seeds", default="1001-1020")
    ap.add_argument("--hold-ms", type=int, default=100)
    ap.add_argument("--estimates", choices=("adapted", "calibrated", "rest-position"),
                    default="adapted")  # fmt: skip
    args = ap.parse_args()
    seeds = parse_seeds(args.seeds)
    commission_seeds = parse_seeds(args.commission_seeds)
    dev = sorted(set(seeds + commission_seeds) & set(DEVELOPMENT_NOISE_SEEDS))
    if dev:
        print(f"note: noise seeds {dev} are development seeds (bench/seeds.py)")
    t0 = time.perf_counter()
    totals = []
    for cs in commission_seeds:
        content = commissioned_content(args.unit, args.controller, cs)
        dz = content["dead_zone"]
        start = content["adaptation"].get("converged_from", dz)
        print(f"commissioned on noise seed {cs}: b_u {dz['b_u_v']:.3f} V, b_l {dz['b_l_v']:.3f} V, "
              f"limp-home {dz['limp_home_deg']:.3f} deg (adapted from b_u "
              f"{start['b_u_v']:.3f}, b_l {start['b_l_v']:.3f}, limp-home "
              f"{start['limp_home_deg']:.3f})", flush=True)  # fmt: skip
        if args.estimates == "calibrated":
            dz.update(start)
        if args.estimates == "rest-position":
            dz["limp_home_deg"] = start["limp_home_deg"]
        totals.append((cs, run(content, args.unit, seeds, args.hold_ms)))
    for cs, n in totals:
        print(f"commissioning seed {cs}: 16/16 on {n} of {len(seeds)} battery seeds")
    print(f"wall {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
