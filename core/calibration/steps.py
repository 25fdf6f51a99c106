"""The thesis' step methods: open loop (eqs. 5.1–5.4) and closed loop with feedback γ (5.5–5.8).

Both start at limp-home (the first sample is its reading, θ0) and use the starting
estimates (the calibration memory, or the data sheet) to place their steps. Each step
holds a reference voltage ``u``; the plate input is ``u − γ·y`` with ``y = θ − θ0``
(γ = 0 in open loop). The output at "stationarity" is the mean of the last third of the
hold (thesis §5.4). Below the dead-zone the steps go downwards, above upwards, each
after a kick away from limp-home ("the plate is moved from the dead-zone to reduce
friction effects"), so every step approaches its point from the same direction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.calibration.estimates import DeadZoneEstimate, SideResult
from core.calibration.experiment import Observation, Trace
from core.calibration.scaling import CalibrationError


@dataclass(frozen=True)
class Segment:
    """A held reference voltage [V] for ``samples``, with feedback ``gamma_v_per_deg``."""

    voltage_v: float
    samples: int
    gamma_v_per_deg: float = 0.0
    step: int = 0  # thesis step number (1…5) or 0 for a transition


class StepExperiment:
    """Plays a list of segments; ``v = u − γ (θ − θ0)``, θ0 given or read at the first sample."""

    def __init__(
        self,
        segments: list[Segment],
        voltage_limit_v: float = 12.0,
        limp_home_deg: float | None = None,
    ) -> None:
        self.segments = segments
        self._limit = voltage_limit_v
        self._bounds = np.cumsum([s.samples for s in segments])
        self._k = 0
        self.limp_home_deg: float | None = limp_home_deg

    @property
    def samples(self) -> int:
        return int(self._bounds[-1]) if len(self._bounds) else 0

    def segment_at(self, k: int) -> int:
        return int(np.searchsorted(self._bounds, k, side="right"))

    def next(self, obs: Observation) -> float | None:
        if self.limp_home_deg is None:
            self.limp_home_deg = obs.angle_deg
        if self._k >= self.samples:
            return None
        s = self.segments[self.segment_at(self._k)]
        self._k += 1
        v = s.voltage_v - s.gamma_v_per_deg * (obs.angle_deg - self.limp_home_deg)
        return float(np.clip(v, -self._limit, self._limit))


def step_values(
    trace: Trace, segments: list[Segment], limp_home_deg: float, angle_deg: np.ndarray | None = None
) -> dict[int, tuple[float, float, float]]:
    """Per thesis step: (u, γ, y) with y the mean of the hold's last third [V, V/deg, deg]."""
    angle = trace.angle_deg if angle_deg is None else angle_deg
    out: dict[int, tuple[float, float, float]] = {}
    start = 0
    for s in segments:
        end = start + s.samples
        if s.step:
            if end > angle.shape[0]:
                raise CalibrationError(f"the record ends before step {s.step}")
            tail = angle[end - max(1, s.samples // 3) : end]
            out[s.step] = (s.voltage_v, s.gamma_v_per_deg, float(np.mean(tail)) - limp_home_deg)
        start = end
    return out


# --- the two methods' plans --------------------------------------------------------------
@dataclass(frozen=True)
class StepPlan:
    """Step placement: target offsets [deg] from limp-home and hold times [samples].

    ``loop_gain`` is γ·K₀ of the closed-loop method (0: open loop).
    """

    lower_targets_deg: tuple[float, ...] = (-1.5, -2.5, -3.5)
    upper_targets_deg: tuple[float, ...] = (2.0, 4.0)
    hold_samples: int = 150
    kick_samples: int = 15
    kick_lower_v: float = -0.6
    kick_upper_v: float = 0.15
    loop_gain: float = 0.0

    def segments(self, start: DeadZoneEstimate, sides: tuple[str, ...]) -> list[Segment]:
        segs: list[Segment] = []
        closed = self.loop_gain > 0
        numbers = {"lower": (1, 2, 3) if not closed else (1, 2), "upper": (4, 5)}
        for side in sides:
            K0, b0 = start.side(side)
            gamma = self.loop_gain / K0 if closed else 0.0
            targets = self.lower_targets_deg if side == "lower" else self.upper_targets_deg
            if closed and side == "lower":
                targets = targets[:2]
            kick = self.kick_lower_v if side == "lower" else self.kick_upper_v
            if segs:  # ramp across the dead-zone to the other side (thesis §5.4)
                last = segs[-1].voltage_v
                for v in np.linspace(last, b0 + kick, 10):
                    segs.append(Segment(float(v), 2))
            segs.append(Segment(b0 + kick, self.kick_samples))
            for num, y in zip(numbers[side], targets, strict=False):
                u = b0 + y / K0 + gamma * y
                segs.append(Segment(u, self.hold_samples, gamma, num))
        return segs


OPEN_LOOP = StepPlan()
CLOSED_LOOP = StepPlan(hold_samples=80, loop_gain=2.0, lower_targets_deg=(-1.5, -3.0))


def analyse_steps(
    values: dict[int, tuple[float, float, float]], limp_home_deg: float
) -> list[SideResult]:
    """Eqs. 5.2–5.4 (γ = 0) and 5.6–5.8 (γ > 0) from the step values."""
    out = []
    closed = any(g > 0 for _, g, _ in values.values())
    if closed:
        pairs = {"lower": (1, 2, 2), "upper": (4, 5, 5)}
    else:
        pairs = {"lower": (2, 3, 1), "upper": (4, 5, 5)}
    for side, (i, j, e) in pairs.items():
        if i not in values or j not in values:
            continue
        (ui, gi, yi), (uj, gj, yj) = values[i], values[j]
        den = (uj - gj * yj) - (ui - gi * yi)
        if abs(den) < 1e-9 or abs(yj - yi) < 1e-6:
            raise CalibrationError(f"steps {i} and {j} ({side}) did not move the plate apart")
        K = (yj - yi) / den  # eq. 5.2 / 5.6
        ue, ge, ye = values[e]
        b = ue - ge * ye - ye / K  # eqs. 5.3, 5.4 / 5.7, 5.8
        ys = [values[n][2] for n in values if (n <= 3) == (side == "lower")]
        rng = (limp_home_deg + min(ys), limp_home_deg + max(ys))
        out.append(SideResult(side, float(K), float(b), rng))
    return out
