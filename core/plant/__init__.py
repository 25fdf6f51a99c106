"""The physics of an electronic throttle body: parameters, dynamics, linearisation."""

from core.plant.params import (
    NOMINAL_SPREAD,
    Spread,
    SpringMap,
    UnitAddressError,
    UnitParams,
    draw_unit,
    draw_units,
    nominal_unit,
    resolve_unit,
)

__all__ = [
    "NOMINAL_SPREAD",
    "Spread",
    "SpringMap",
    "UnitAddressError",
    "UnitParams",
    "draw_unit",
    "draw_units",
    "nominal_unit",
    "resolve_unit",
]
