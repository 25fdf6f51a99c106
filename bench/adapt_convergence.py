"""Kalman dead-zone adaptation: how often it converges within the run, over spread units.

For each unit of ``spread:SEED:0..N-1`` the ``throttlelab adapt`` loop (the tuned law, a
1 Hz square wave through the dead-zone, 10 s) runs from one kind of poor start:

* ``rest``      — edges 1.5 / −1.5 V, position from the measured rest (motor off);
* ``datasheet`` — edges 1.5 / −1.5 V, the data-sheet position 18.5°;
* ``edges+30`` / ``edges-30`` — both edges 30 % above / below the truth, position from rest;
* ``pos+2.5`` / ``pos-2.5`` — true edges, the position 2.5° above / below limp-home.

The estimator runs as ``throttlelab adapt`` runs it: position recovery on unless
``--no-recover-position``. It prints the share converged (every estimate within
5 % / 0.2° to the end of the run) and the slowest and failing units. The square wave
swings ±3.5° about the plate's measured rest, as ``throttlelab adapt`` runs it;
``--levels 14,21`` gives the fixed wave the experiment used before, for comparison. Run, e.g.:
    .venv/bin/python bench/adapt_convergence.py --seed 7777 --units 100 --start rest
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from app.experiments.adaptation import POOR_START, run_adaptation, true_dead_zone
from core.control import DeadZone
from core.plant import draw_unit

STARTS = ("rest", "datasheet", "edges+30", "edges-30", "pos+2.5", "pos-2.5")


def start_for(kind: str, truth: DeadZone) -> tuple[DeadZone, bool]:
    """The starting estimates and whether the position comes from the rest measurement."""
    if kind == "rest":
        return POOR_START, True
    if kind == "datasheet":
        return POOR_START, False
    if kind.startswith("edges"):
        f = 1.0 + float(kind[5:]) / 100.0
        return DeadZone(truth.b_u_v * f, truth.b_l_v * f, 0.0), True
    if kind.startswith("pos"):
        return DeadZone(truth.b_u_v, truth.b_l_v, truth.dzpos_deg + float(kind[3:])), False
    raise ValueError(f"--start: {kind!r} is not one of {', '.join(STARTS)}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=7777)
    ap.add_argument("--units", type=int, default=100)
    ap.add_argument("--first", type=int, default=0)
    ap.add_argument("--start", default="rest", choices=STARTS)
    ap.add_argument("--duration-s", type=float, default=10.0)
    ap.add_argument("--temperature-c", type=float, default=20.0)
    ap.add_argument(
        "--no-recover-position", dest="recover", action="store_false", help="as in adapt"
    )
    ap.add_argument("--physics", default="datasheet", choices=("datasheet", "truth"))
    ap.add_argument(
        "--levels", default=None, metavar="LOW,HIGH",
        help="the square wave's levels [deg] (default: ±3.5° about the measured rest)",
    )  # fmt: skip
    args = ap.parse_args()
    low, high = (float(v) for v in args.levels.split(",")) if args.levels else (None, None)
    t0 = time.perf_counter()
    times: list[float] = []
    failed: list[str] = []
    for i in range(args.first, args.first + args.units):
        unit = draw_unit(args.seed, i)
        truth = true_dead_zone(unit, args.temperature_c)
        initial, from_rest = start_for(args.start, truth)
        run = run_adaptation(
            unit,
            "kalman",
            initial,
            duration_s=args.duration_s,
            temperature_c=args.temperature_c,
            dzpos_from_rest=from_rest,
            recover_position=args.recover,
            physics=args.physics,
            low_deg=low,
            high_deg=high,
        )
        if run.converged_s is None:
            f = run.final
            failed.append(
                f"{unit.serial} (limp-home {truth.dzpos_deg:.2f}, start "
                f"{run.initial.dzpos_deg if run.initial else float('nan'):.2f}; final "
                f"{f.b_u_v:.3f}/{truth.b_u_v:.3f} V, {f.b_l_v:.3f}/{truth.b_l_v:.3f} V, "
                f"{f.dzpos_deg:.2f}°)"
            )
        else:
            times.append(run.converged_s)
    n = args.units
    print(
        f"start {args.start}: {len(times)}/{n} converged within {args.duration_s:g} s "
        f"({100.0 * len(times) / n:.0f} %), spread seed {args.seed} units "
        f"{args.first}..{args.first + n - 1} at {args.temperature_c:g} °C, "
        f"position recovery {'on' if args.recover else 'off'}, square wave "
        + (f"{low:g}/{high:g}°" if args.levels else "±3.5° about the measured rest")
    )
    if times:
        print(
            f"convergence time median {np.median(times):.2f} s, "
            f"90th percentile {np.percentile(times, 90):.2f} s, max {max(times):.2f} s"
        )
    for line in failed:
        print(f"  not converged: {line}")
    print(f"wall time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
