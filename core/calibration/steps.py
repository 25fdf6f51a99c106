"""The thesis' step methods: open loop (eqs. 5.1–5.4) and closed loop with feedback γ (5.5–5.8).

Both start at limp-home (θ0: the scaling's limp-home reading, or the first sample) and use
the starting estimates (the calibration memory, or the data sheet) to place their steps.
Each step holds a reference voltage ``u``; the plate input is ``v = u − γ·y`` with
``y = θ − θ0`` [deg] and γ [V/deg] (γ = 0 in open loop), so eq. 5.1's ``K`` is in deg/V.

Stationarity (thesis §5.4: "y is calculated as the mean of the output at the latter part
of the step response"): a step is held until the mean of the last ``window`` samples
differs from the mean of the ``window`` before by less than ``still_deg`` (at least
``min_samples``, at most the segment's ``samples``); ``y`` is the mean of that last window.
A fixed hold would either cut the slow open-loop responses short (above the dead-zone the
time constant is ≈ 0.15 s) or waste time on the stuck ones.

Friction decides where the steps go. The plate only leaves the dead-zone if a step asks
for more than the static friction (0.046 V above, 0.31 V below on the nominal unit), and
it must be driven out of the overlap band around θ0 (±0.4°, where the spring torque falls
to zero): steps that target a degree or two stay inside the band, where eq. 5.1 does not
hold (the truth there is b ≈ 0). So the targets lie outside the friction band, and a
side's first step is retried further out while the plate stays within ``leave_deg`` of
θ0 (the starting edge was too small for this unit). All steps of a side go outwards, each
from the previous rest point, so every rest point is reached moving away from limp-home
and the kinetic friction ``f_c`` shifts them all alike: ``y = K (u − b ∓ f_c)``. Eq.
5.2/5.6 (a difference) cancels it; eqs. 5.3/5.4 and 5.7/5.8 (one point) cannot, so a
static step method measures ``b_u + f_cu`` and ``b_l − f_cl``: |b| too large by about
f_c/|b| (≈ 3 % above and ≈ 17 % below on the nominal unit, 0.034 V and 0.22 V), which no
averaging of the record removes. In closed loop the plate coasts a little past the point
where the drive equals f_c, so the shift is somewhat smaller and varies with the step
size. The gains carry a second, smaller error: eq. 5.1 is a line and the spring map is
not (below, the local gain rises from ≈ 14 °/V at the edge to ≈ 21 °/V 10° out), so the
secant of two steps differs from the line fitted over all the steps' range.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.calibration.estimates import DeadZoneEstimate, SideResult
from core.calibration.experiment import Observation, Trace
from core.calibration.scaling import LOWER_STOP_DEG, UPPER_STOP_DEG, CalibrationError


@dataclass(frozen=True)
class Segment:
    """A held reference voltage [V] with feedback ``gamma_v_per_deg`` [V/deg].

    ``samples`` is the hold's maximum; a thesis step (``step`` 1…5) ends earlier once
    stationary, but not before ``min_samples`` (None: the segment has a fixed length).
    ``step`` is 0 for a transition (kick, return to limp-home).

    ``leave_deg`` > 0 makes the step a side's first: if its rest point lies within
    ``leave_deg`` of limp-home the plate did not leave the dead-zone (the starting edge
    estimate was too small for this unit, or the static friction too large), so the step
    is held again further out — by ``retry_v`` [V, signed outwards] times the attempt's
    number (``retry_v``, then ``2·retry_v`` more, …), the same shift for every later step
    of the same ``side`` — at most ``retries`` times. The plate is still at
    limp-home, so the retried step is again approached outwards.
    """

    voltage_v: float
    samples: int
    gamma_v_per_deg: float = 0.0
    step: int = 0
    min_samples: int | None = None
    side: str = ""
    leave_deg: float = 0.0
    retry_v: float = 0.0
    retries: int = 0


@dataclass(frozen=True)
class StepHold:
    """One thesis step as played: reference ``u_v`` [V], γ [V/deg], samples ``start…end``."""

    step: int
    u_v: float
    gamma_v_per_deg: float
    start: int
    end: int
    attempts: int = 1


class StepExperiment:
    """Plays a list of segments; ``v = u − γ (θ − θ0)``, θ0 given or read at the first sample.

    Parameters
    ----------
    segments : the plan (see :meth:`StepPlan.segments`)
    voltage_limit_v : command limit [V]
    limp_home_deg : θ0 [deg]; None reads it at the first sample
    window_samples : stationarity window [samples]
    still_deg : largest change of the window mean that counts as stationary [deg]

    After the run, :attr:`holds` maps each thesis step to its :class:`StepHold` (the last
    attempt) and :attr:`bounds` lists every played segment's ``(start, end)`` sample.
    """

    def __init__(
        self,
        segments: list[Segment],
        voltage_limit_v: float = 12.0,
        limp_home_deg: float | None = None,
        window_samples: int = 40,
        still_deg: float = 0.02,
    ) -> None:
        if window_samples < 2:
            raise ValueError(f"window_samples={window_samples}: needs at least 2")
        if not still_deg > 0:
            raise ValueError(f"still_deg={still_deg}: must be positive")
        self.segments = segments
        self._limit = voltage_limit_v
        self.window_samples = int(window_samples)
        self.still_deg = float(still_deg)
        self.limp_home_deg: float | None = limp_home_deg
        self.bounds: list[tuple[int, int]] = []
        self.holds: dict[int, StepHold] = {}
        self._k = 0
        self._seg = 0
        self._seg_start = 0
        self._angles: list[float] = []
        self._offset_v: dict[str, float] = {}
        self._attempt = 1

    @property
    def max_samples(self) -> int:
        """Length if no step becomes stationary early and none is retried [samples]."""
        return int(sum(s.samples for s in self.segments))

    def _u(self, s: Segment) -> float:
        return s.voltage_v + (self._offset_v.get(s.side, 0.0) if s.step else 0.0)

    def _window_mean(self) -> float:
        w = min(self.window_samples, len(self._angles))
        return sum(self._angles[len(self._angles) - w :]) / max(1, w)

    def _stationary(self, s: Segment) -> bool:
        n = len(self._angles)
        w = self.window_samples
        if s.min_samples is None or n < max(s.min_samples, 2 * w):
            return False
        a = self._angles
        last = sum(a[n - w :]) / w
        before = sum(a[n - 2 * w : n - w]) / w
        return abs(last - before) < self.still_deg

    def _end_segment(self, s: Segment) -> None:
        assert self.limp_home_deg is not None
        if s.step and s.leave_deg > 0 and self._attempt <= s.retries and self._angles:
            if abs(self._window_mean() - self.limp_home_deg) < s.leave_deg:
                # still in the dead-zone: hold the step again, further out
                self.bounds.append((self._seg_start, self._k))
                self._offset_v[s.side] = self._offset_v.get(s.side, 0.0) + s.retry_v * self._attempt
                self._attempt += 1
                self._seg_start = self._k
                self._angles = []
                return
        self.bounds.append((self._seg_start, self._k))
        if s.step:
            self.holds[s.step] = StepHold(
                s.step, self._u(s), s.gamma_v_per_deg, self._seg_start, self._k, self._attempt
            )
        self._seg += 1
        self._seg_start = self._k
        self._angles = []
        self._attempt = 1

    def next(self, obs: Observation) -> float | None:
        if self.limp_home_deg is None:
            self.limp_home_deg = obs.angle_deg
        while self._seg < len(self.segments):
            s = self.segments[self._seg]
            held = self._k - self._seg_start
            if held > 0:
                self._angles.append(obs.angle_deg)  # the reading after the last command
            if held >= s.samples or (s.step and self._stationary(s)):
                self._end_segment(s)
                continue
            self._k += 1
            v = self._u(s) - s.gamma_v_per_deg * (obs.angle_deg - self.limp_home_deg)
            return float(np.clip(v, -self._limit, self._limit))
        return None


def step_values(
    trace: Trace,
    holds: dict[int, StepHold],
    limp_home_deg: float,
    angle_deg: np.ndarray | None = None,
    window_samples: int = 40,
) -> dict[int, tuple[float, float, float]]:
    """Per thesis step: (u [V], γ [V/deg], y [deg]), y the stationarity window's mean − θ0.

    ``holds`` are :attr:`StepExperiment.holds`. The window is the last ``window_samples``
    readings after the hold's commands, i.e. those of samples ``end − window + 1 … end``
    (the reading at ``end`` is the first of the next segment, taken before its command
    acts; the record's very last reading is not kept, so there the window ends at ``end − 1``).
    """
    angle = trace.angle_deg if angle_deg is None else angle_deg
    out: dict[int, tuple[float, float, float]] = {}
    for num, h in sorted(holds.items()):
        if h.end > angle.shape[0] or h.end - h.start < 1:
            raise CalibrationError(f"the record ends before step {num}")
        last = min(h.end + 1, angle.shape[0])
        first = max(h.start + 1, last - max(1, window_samples))
        y = float(np.mean(angle[first:last])) - limp_home_deg
        out[num] = (h.u_v, h.gamma_v_per_deg, y)
    return out


# --- the two methods' plans --------------------------------------------------------------
@dataclass(frozen=True)
class StepPlan:
    """Step placement: target offsets [deg] from limp-home and hold times [samples].

    Attributes
    ----------
    lower_targets_deg, upper_targets_deg : where the friction-free eq. 5.1 with the
        starting estimates would put the plate [deg from limp-home]; friction stops it
        ≈ f_c·K/(1 + γK) short (≈ 3° in open loop). The first of a side is retried further
        out until the plate leaves the dead-zone, the later ones keep their voltage
        spacing from it, so all stay clear of the lower stop (θ0 − 18° at worst).
    hold_samples, min_hold_samples : longest and shortest hold of a step [samples]
    kick_samples, kick_lower_v, kick_upper_v : before a side's first step the command is
        the edge plus the kick [V] for ``kick_samples`` — it breaks the plate away from
        limp-home (thesis §5.4) and is too short to carry it past the first step
    return_samples : motor off between the sides: the springs bring the plate back to
        limp-home, so the other side's first step again starts there (the thesis' ramp
        across the dead-zone threw the plate past step 4 and back)
    leave_deg, retry_lower_v, retry_upper_v, retries : see :class:`Segment`
    loop_gain : γ·K₀ of the closed-loop method (0: open loop); γ = loop_gain / K₀ per
        side. Above ≈ 2 the plate coasts past its rest point and sticks where friction
        catches it, so the rest points no longer share one friction offset.
    """

    lower_targets_deg: tuple[float, ...] = (-5.0, -8.0, -11.0)
    upper_targets_deg: tuple[float, ...] = (4.0, 10.0)
    hold_samples: int = 900
    min_hold_samples: int = 80
    kick_samples: int = 15
    kick_lower_v: float = -0.6
    kick_upper_v: float = 0.15
    return_samples: int = 60
    leave_deg: float = 2.0
    retry_lower_v: float = -0.1
    retry_upper_v: float = 0.04
    retries: int = 5
    loop_gain: float = 0.0

    def __post_init__(self) -> None:
        lo, up = self.lower_targets_deg, self.upper_targets_deg
        need = 2 if self.loop_gain > 0 else 3
        if len(lo) < need or len(up) < 2:
            raise ValueError(f"targets {lo}, {up}: need {need} below and 2 above for this method")
        if any(y >= 0 for y in lo) or any(y <= 0 for y in up):
            raise ValueError(f"targets {lo}, {up}: lower ones below 0, upper ones above")
        if self.loop_gain < 0:
            raise ValueError(f"loop_gain={self.loop_gain}: must be ≥ 0")

    @property
    def closed(self) -> bool:
        return self.loop_gain > 0

    def segments(self, start: DeadZoneEstimate, sides: tuple[str, ...]) -> list[Segment]:
        """The segments on ``sides`` (in that order), placed with ``start``'s estimates."""
        segs: list[Segment] = []
        numbers = {"lower": (1, 2) if self.closed else (1, 2, 3), "upper": (4, 5)}
        for side in sides:
            K0, b0 = start.side(side)
            gamma = self.loop_gain / K0 if self.closed else 0.0
            targets = self.lower_targets_deg if side == "lower" else self.upper_targets_deg
            kick = self.kick_lower_v if side == "lower" else self.kick_upper_v
            if segs:  # motor off: the springs bring the plate back to limp-home
                segs.append(Segment(0.0, self.return_samples))
            segs.append(Segment(b0 + kick, self.kick_samples))
            retry = self.retry_lower_v if side == "lower" else self.retry_upper_v
            for i, (num, y) in enumerate(zip(numbers[side], targets, strict=False)):
                u = b0 + y / K0 + gamma * y
                first = i == 0
                segs.append(
                    Segment(
                        u,
                        self.hold_samples,
                        gamma,
                        num,
                        self.min_hold_samples,
                        side,
                        self.leave_deg if first else 0.0,
                        retry if first else 0.0,
                        self.retries if first else 0,
                    )
                )
        return segs


OPEN_LOOP = StepPlan()
CLOSED_LOOP = StepPlan(
    loop_gain=1.2,
    lower_targets_deg=(-6.0, -10.0),
    upper_targets_deg=(5.0, 18.0),
    hold_samples=400,
    min_hold_samples=60,
    kick_samples=10,
)


#: a rest point this close to an end stop [deg] is the stop's, not eq. 5.1's
STOP_MARGIN_DEG = 1.0


def analyse_steps(
    values: dict[int, tuple[float, float, float]],
    limp_home_deg: float,
    stops_deg: tuple[float, float] = (LOWER_STOP_DEG, UPPER_STOP_DEG),
) -> list[SideResult]:
    """Eqs. 5.2–5.4 (γ = 0) and 5.6–5.8 (γ > 0) from the step values.

    The range reported for the truth fit is the absolute angles [deg] of the steps the
    side's estimate used (its two gain steps and its edge step). A step that rested
    within :data:`STOP_MARGIN_DEG` of an end stop ``stops_deg`` [deg] raises
    :class:`CalibrationError` (the starting estimates were too far from the unit).
    """
    lo_stop, hi_stop = stops_deg
    for num, (_, _, y) in sorted(values.items()):
        theta = limp_home_deg + y
        if theta < lo_stop + STOP_MARGIN_DEG or theta > hi_stop - STOP_MARGIN_DEG:
            raise CalibrationError(
                f"step {num} rested at {theta:.2f} deg, at an end stop ({lo_stop}, {hi_stop} "
                "deg): the starting estimates are too far from this unit"
            )
    out = []
    closed = any(g > 0 for _, g, _ in values.values())
    if closed:
        pairs = {"lower": (1, 2, 2), "upper": (4, 5, 5)}
    else:
        pairs = {"lower": (2, 3, 1), "upper": (4, 5, 5)}
    for side, (i, j, e) in pairs.items():
        if i not in values or j not in values or e not in values:
            continue
        (ui, gi, yi), (uj, gj, yj) = values[i], values[j]
        den = (uj - gj * yj) - (ui - gi * yi)
        if abs(den) < 1e-9 or abs(yj - yi) < 1e-6:
            raise CalibrationError(f"steps {i} and {j} ({side}) did not move the plate apart")
        K = (yj - yi) / den  # eq. 5.2 / 5.6
        ue, ge, ye = values[e]
        b = ue - ge * ye - ye / K  # eqs. 5.3, 5.4 / 5.7, 5.8
        ys = [values[n][2] for n in {i, j, e}]
        rng = (limp_home_deg + min(ys), limp_home_deg + max(ys))
        out.append(SideResult(side, float(K), float(b), rng))
    return out
