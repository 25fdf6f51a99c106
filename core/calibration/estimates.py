"""Dead-zone estimates, their truth on a simulated unit, and the calibration memory.

Eq. 5.1: at stationarity ``y = K (u − b)`` with ``y`` the angle relative to limp-home
[deg], ``u`` the motor voltage [V], ``K`` the side's static gain [deg/V] and ``b`` its
dead-zone edge [V].
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from core.plant import UnitParams
from core.plant.dynamics import PlantModel

SIDES = ("upper", "lower")


@dataclass(frozen=True)
class DeadZoneEstimate:
    """Edges [V], gains [deg/V] and limp-home position [deg] of one unit."""

    b_u_v: float
    b_l_v: float
    K_u: float
    K_l: float
    limp_home_deg: float

    def __post_init__(self) -> None:
        if not (self.b_u_v > 0 > self.b_l_v):
            raise ValueError(f"edges must be b_u_v > 0 > b_l_v, got {self.b_u_v}, {self.b_l_v}")
        if not (self.K_u > 0 and self.K_l > 0):
            raise ValueError(f"gains must be positive, got K_u={self.K_u}, K_l={self.K_l}")

    def side(self, side: str) -> tuple[float, float]:
        """(K, b) of ``upper`` or ``lower``."""
        if side == "upper":
            return self.K_u, self.b_u_v
        if side == "lower":
            return self.K_l, self.b_l_v
        raise ValueError(f"side={side!r}: use 'upper' or 'lower'")

    def with_side(self, side: str, K: float, b_v: float) -> DeadZoneEstimate:
        if side == "upper":
            return replace(self, K_u=K, b_u_v=b_v)
        if side == "lower":
            return replace(self, K_l=K, b_l_v=b_v)
        raise ValueError(f"side={side!r}: use 'upper' or 'lower'")


#: data-sheet starting point (SPEC §4 nominal figures) when a unit has no memory yet
DATASHEET = DeadZoneEstimate(b_u_v=1.05, b_l_v=-1.20, K_u=95.0, K_l=14.0, limp_home_deg=17.5)


@dataclass(frozen=True)
class SideResult:
    """One side's estimate and the angle range [deg, absolute] its data covered."""

    side: str
    K: float
    b_v: float
    range_deg: tuple[float, float]


def truth_fit(
    unit: UnitParams, range_deg: tuple[float, float], temperature_c: float | None = None
) -> tuple[float, float]:
    """Eq. 5.1 fitted to the unit's friction-free, noise-free static map over a range.

    Returns ``(K [deg/V], b [V])`` of the least-squares line ``u = b + y/K`` over 200
    evenly spaced angles in ``range_deg`` (absolute degrees), ``y`` from true limp-home.
    """
    lo, hi = sorted(range_deg)
    if hi - lo < 1e-6:
        raise ValueError(f"range_deg={range_deg} is empty")
    model = PlantModel.from_unit(unit, temperature_c)
    th = np.linspace(lo, hi, 200)
    v = np.array([model.static_voltage_v(float(t)) for t in th])
    slope, b = np.polyfit(th - unit.limp_home_deg, v, 1)
    return float(1.0 / slope), float(b)


@dataclass(frozen=True)
class CalibrationMemory:
    """The last estimates of one unit and which side to calibrate next (split scheme).

    A pure value: the app persists it. :meth:`after` returns the memory updated with a
    one-sided calibration; the side alternates, so start-up and shut-down together
    refresh both sides within one drive cycle.
    """

    serial: str
    estimate: DeadZoneEstimate = DATASHEET
    next_side: str = "lower"
    runs: int = 0

    def __post_init__(self) -> None:
        if self.next_side not in SIDES:
            raise ValueError(f"next_side={self.next_side!r}: use 'upper' or 'lower'")

    def after(self, result: SideResult, limp_home_deg: float | None = None) -> CalibrationMemory:
        est = self.estimate.with_side(result.side, result.K, result.b_v)
        if limp_home_deg is not None:
            est = replace(est, limp_home_deg=float(limp_home_deg))
        other = "upper" if result.side == "lower" else "lower"
        return CalibrationMemory(self.serial, est, other, self.runs + 1)

    def to_dict(self) -> dict[str, object]:
        e = self.estimate
        return {
            "serial": self.serial,
            "next_side": self.next_side,
            "runs": self.runs,
            "b_u_v": e.b_u_v,
            "b_l_v": e.b_l_v,
            "K_u": e.K_u,
            "K_l": e.K_l,
            "limp_home_deg": e.limp_home_deg,
        }

    @staticmethod
    def from_dict(d: dict[str, object]) -> CalibrationMemory:
        def f(key: str) -> float:
            return float(d[key])  # type: ignore[arg-type]

        est = DeadZoneEstimate(f("b_u_v"), f("b_l_v"), f("K_u"), f("K_l"), f("limp_home_deg"))
        return CalibrationMemory(
            str(d["serial"]),
            est,
            str(d["next_side"]),
            int(d["runs"]),  # type: ignore[call-overload]
        )
