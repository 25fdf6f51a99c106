"""``throttlelab adapt``: online dead-zone adaptation on a simulated unit against its truth
(the procedure: :mod:`app.experiments.adaptation`).

``converged_s`` is the time after which every estimate stays within 5 % (edges) and
0.2° (position) to the end of the run (``null`` if it never does);
``edges_converged_s`` the same for the edges alone. Without ``--init-dzpos`` the
position estimate starts where the plate rests with the motor off (a measurement on
the unit, not its truth).
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from app.experiments.adaptation import ADAPTATION_PHYSICS, SWING_DEG, run_adaptation
from core.control import DeadZone
from core.control.factory import CONTROLLERS
from core.estimation import ESTIMATORS, LAWS
from core.plant import UnitParams, resolve_unit


def register(subparsers: Any) -> None:
    """Add the ``adapt`` sub-command."""
    p = subparsers.add_parser(
        "adapt",
        help="online dead-zone adaptation (Kalman, RLS, Lyapunov), scored against the truth",
        description=(
            "Run the closed loop on a simulated unit with a 1 Hz square-wave reference "
            f"{SWING_DEG:g}° either side of where the plate rests with the motor off, through the "
            "dead-zone, and an adaptation law in the control law's hook; print "
            "the estimates, their errors against the unit's truth and the convergence time."
        ),
    )
    p.add_argument("--unit", default="nominal", help="nominal or spread:SEED:INDEX")
    p.add_argument("--estimator", default="kalman", help=f"one of {', '.join(ESTIMATORS)}")
    p.add_argument("--kalman-law", default="9.16", help=f"one of {', '.join(LAWS)}")
    p.add_argument("--init-b-u", type=float, default=1.5, help="starting b_u [V] (> 0)")
    p.add_argument("--init-b-l", type=float, default=-1.5, help="starting b_l [V] (< 0)")
    p.add_argument(
        "--init-dzpos",
        type=float,
        default=None,
        help="starting position [deg]; default: the plate's measured rest (motor off)",
    )
    p.add_argument(
        "--no-recover-position",
        dest="recover_position",
        action="store_false",
        help="Kalman: do not recover from a position estimate off by more than its window",
    )
    p.add_argument("--duration-s", type=float, default=10.0, help="run time [s]")
    p.add_argument("--controller", default="tuned", help=f"one of {', '.join(CONTROLLERS)}")
    p.add_argument("--temperature-c", type=float, default=20.0, help="unit temperature [°C]")
    p.add_argument("--seed", type=int, default=1, help="seed of the sensor noise")
    p.add_argument(
        "--physics",
        default="datasheet",
        help="what the law and the estimator are built on: datasheet (the unit type's, "
        "as on a real bench) or truth (the simulated unit's own record at its true "
        "temperature: a labelled comparison)",
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def _check(args: argparse.Namespace) -> UnitParams:
    if args.estimator not in ESTIMATORS:
        raise ValueError(f"--estimator: {args.estimator!r} is not one of {', '.join(ESTIMATORS)}")
    if args.kalman_law not in LAWS:
        raise ValueError(f"--kalman-law: {args.kalman_law!r} is not one of {', '.join(LAWS)}")
    if args.physics not in ADAPTATION_PHYSICS:
        raise ValueError(
            f"--physics: {args.physics!r} is not one of {', '.join(ADAPTATION_PHYSICS)}"
        )
    if args.controller not in CONTROLLERS:
        raise ValueError(
            f"--controller: {args.controller!r} is not one of {', '.join(CONTROLLERS)}"
        )
    if not (np.isfinite(args.init_b_u) and 0 < args.init_b_u <= 12):
        raise ValueError(f"--init-b-u: {args.init_b_u} must be in (0, 12] V")
    if not (np.isfinite(args.init_b_l) and -12 <= args.init_b_l < 0):
        raise ValueError(f"--init-b-l: {args.init_b_l} must be in [-12, 0) V")
    if args.init_dzpos is not None and not (
        np.isfinite(args.init_dzpos) and 0 < args.init_dzpos < 40
    ):
        raise ValueError(f"--init-dzpos: {args.init_dzpos} must be in (0, 40) deg")
    if not (np.isfinite(args.duration_s) and 0.1 <= args.duration_s <= 600):
        raise ValueError(f"--duration-s: {args.duration_s} must be in [0.1, 600] s")
    if not -40.0 <= args.temperature_c <= 120.0:
        raise ValueError(f"--temperature-c: {args.temperature_c} is outside -40…120 °C")
    try:
        return resolve_unit(args.unit)
    except ValueError as exc:
        raise ValueError(f"--unit: {exc}") from None


def run(args: argparse.Namespace) -> int:
    """Adapt and print."""
    unit = _check(args)
    from_rest = args.init_dzpos is None
    initial = DeadZone(args.init_b_u, args.init_b_l, 0.0 if from_rest else args.init_dzpos)
    res = run_adaptation(
        unit,
        args.estimator,
        initial,
        duration_s=args.duration_s,
        controller=args.controller,
        temperature_c=args.temperature_c,
        seed=args.seed,
        kalman_law=args.kalman_law,
        dzpos_from_rest=from_rest,
        recover_position=args.recover_position,
        physics=args.physics,
    )
    data = {
        "unit": unit.serial,
        "dzpos_start": "rest" if from_rest else "given",
        "physics": args.physics,
        **res.to_dict(),
    }
    if args.json:
        print(json.dumps(data, indent=2))
        return 0
    f, t, e = res.final, res.truth, res.errors_pct
    built_on = (
        "the unit type's data sheet"
        if args.physics == "datasheet"
        else "TRUTH (labelled comparison: the simulator's own record and temperature)"
    )
    print(f"Adaptation on {unit.serial}: {args.estimator} with the {args.controller} controller")
    print(f"law and estimator built on {built_on}; errors against the simulator's truth")
    print(f"b_u {f.b_u_v:.4f} V (true {t.b_u_v:.4f}, {e['b_u_v']:+.2f} %)")
    print(f"b_l {f.b_l_v:.4f} V (true {t.b_l_v:.4f}, {e['b_l_v']:+.2f} %)")
    print(f"dzpos {f.dzpos_deg:.3f} deg (true {t.dzpos_deg:.3f}, {res.dzpos_error_deg:+.3f})")
    print(f"converged after {res.converged_s} s (edges alone {res.edges_converged_s} s)")
    return 0
