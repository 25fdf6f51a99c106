"""``throttlelab battery``: the SPEC §3 step battery on a unit, scored against SPEC §2."""

from __future__ import annotations

import argparse
import json

from core.battery import GROUPS, LockstepDriver, run_battery, select_steps
from core.control import DeadZone
from core.control.factory import CONTROLLERS, make_law
from core.plant import resolve_unit


def cmd_battery(args: argparse.Namespace) -> int:
    try:
        unit = resolve_unit(args.unit)
    except ValueError as exc:
        raise ValueError(f"--unit: {exc}") from None
    if not -40.0 <= args.temperature_c <= 120.0:
        raise ValueError(f"--temperature-c: {args.temperature_c} is outside -40…120 °C")
    groups = tuple(args.group) if args.group else None
    steps = select_steps(groups)
    # dead-zone parameters: the unit's true values at its temperature (adaptation is a
    # separate issue); the edges scale with the armature resistance
    scale = unit.resistance_at(args.temperature_c) / unit.resistance_ohm
    dz = DeadZone(unit.b_u_v * scale, unit.b_l_v * scale, unit.limp_home_deg)
    law = make_law(args.controller, unit, dz, temperature_c=args.temperature_c)
    driver: LockstepDriver
    if args.transport == "can":
        from hardware.can.virtual import SimulatedCanThrottle

        driver = SimulatedCanThrottle(unit, seed=args.seed, temperature_c=args.temperature_c)
    else:
        from hardware.simulated import SimulatedThrottle

        driver = SimulatedThrottle(unit, seed=args.seed, temperature_c=args.temperature_c)
    try:
        result = run_battery(driver, law, steps=steps)
    finally:
        close = getattr(driver, "close", None)
        if close is not None:
            close()
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
        return 0
    print(
        f"Step battery: unit {unit.serial}, controller {args.controller}, "
        f"{args.temperature_c:g} °C, seed {args.seed}, transport {args.transport}"
    )
    head = f"{'group':<8} {'step':>11} {'delay':>12} {'T_step':>12} {'overshoot':>12} "
    print(head + f"{'settling':>13} {'ss error':>13}  result")
    for s in result.steps:
        m = s.metrics
        lim = m.limits

        def cell(value: float | None, limit: float, unit_: str) -> str:
            v = "—" if value is None else f"{value:.1f}"
            return f"{v}/{limit:g}{unit_}"

        print(
            f"{s.group:<8} {s.from_deg:5.1f}→{s.to_deg:<5.1f} "
            f"{cell(m.delay_ms, lim.delay_ms, 'ms'):>12} "
            f"{cell(m.step_time_ms, lim.step_time_ms, 'ms'):>12} "
            f"{cell(m.overshoot_pct, lim.overshoot_pct, '%'):>12} "
            f"{cell(m.settling_ms, lim.settling_ms, 'ms'):>13} "
            f"{m.ss_error_pct:.3f}/{lim.ss_error_pct:g}% "
            f" {'pass' if m.passed else 'FAIL'}"
        )
    print(f"passed {result.passed} of {result.total} (figure/limit per item)")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("battery", help="run the SPEC §3 step battery")
    p.add_argument("--unit", default="nominal", help="nominal or spread:SEED:INDEX")
    p.add_argument("--controller", default="thesis", help=f"one of {', '.join(CONTROLLERS)}")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--temperature-c", type=float, default=20.0)
    p.add_argument("--group", action="append", choices=GROUPS, help="only these groups")
    p.add_argument("--transport", choices=("direct", "can"), default="direct")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_battery)
