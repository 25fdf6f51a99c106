"""Control-law factories the runtime worker imports by name (``LawSpec`` targets).

They run inside the worker process: they build the ``core.control`` law for a unit from
JSON-able arguments, using the unit's nominal dead-zone (or the given estimates).
"""

from __future__ import annotations

from typing import Any


def unit_law(
    address: str = "nominal",
    controller: str = "thesis",
    b_u_v: float | None = None,
    b_l_v: float | None = None,
    dzpos_deg: float | None = None,
    temperature_c: float | None = None,
    guard_mode: str | None = None,
) -> Any:
    """The named controller (``thesis``, ``tuned``, ``tuned-current``) for the unit ``address``;
    ``guard_mode`` (``refuse`` or ``two-stage``) overrides how references in the guard
    band around the dead-zone are treated (the trajectory laws need no guard band and
    have none; asked for one, they get the thesis' ±0.5°)."""
    from core.control.factory import make_law
    from core.control.law import DeadZone
    from core.plant import resolve_unit

    unit = resolve_unit(address)
    dead_zone = DeadZone(
        b_u_v=unit.b_u_v if b_u_v is None else float(b_u_v),
        b_l_v=unit.b_l_v if b_l_v is None else float(b_l_v),
        dzpos_deg=unit.limp_home_deg if dzpos_deg is None else float(dzpos_deg),
    )
    law = make_law(controller, unit, dead_zone, temperature_c=temperature_c)
    if guard_mode is not None:
        from dataclasses import replace

        from core.control.law import ControlLaw, LawConfig

        law = ControlLaw(
            law.above,
            law.below,
            dead_zone,
            replace(
                law.config,
                guard_mode=guard_mode,
                guard_band_deg=law.config.guard_band_deg or LawConfig.guard_band_deg,
            ),
            inverse=law.inverse,
        )
    # Warm up (JIT-compile) the tick here, at start-up, not in the loop's first tick.
    law.reset(unit.limp_home_deg)
    law.update(unit.limp_home_deg, unit.limp_home_deg + 5.0)
    law.reset(unit.limp_home_deg)
    return law
