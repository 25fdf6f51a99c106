"""The controller method: a linear position loop sweeps each side, physics regression after.

Thesis §5.6 suggests running the experiment under the linear controller so the plate
need not settle. Here a PD loop with feed-forward from the starting estimates
(``v = b₀ + (r − θ0)/K₀ + k_p (r − θ) − k_d ω̂``) makes the plate follow a sine
reference through ``range`` on one side, so it keeps moving up and down; no sample
has to be stationary. The analysis then uses the plate's torque balance while moving,

    i = (b + y/K)/R + (D/K_m)·ω + (F/K_m)·sign ω,

a linear regression of the measured current on ``[1, y, ω, sign ω]`` per side (ω from a
Savitzky–Golay derivative, stuck samples and their neighbours left out), with the
armature resistance R from the electrical balance ``u = R i + L di/dt + K_m ω``
regressed over the whole record. Kinetic friction and damping are separated by
moving both ways, so they do not bias ``b`` and ``K``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import minimum_filter1d
from scipy.signal import savgol_filter

from core.calibration.estimates import DeadZoneEstimate, SideResult
from core.calibration.experiment import Observation, Trace
from core.calibration.scaling import CalibrationError


@dataclass(frozen=True)
class SweepPlan:
    """Per side: range offsets from limp-home [deg], PD gains [V/deg, V·s/deg], timing."""

    lower_range_deg: tuple[float, float] = (-3.0, -1.0)
    upper_range_deg: tuple[float, float] = (1.0, 5.0)
    lower_gains: tuple[float, float] = (0.6, 0.005)
    upper_gains: tuple[float, float] = (0.2, 0.004)
    period_samples: int = 100
    cycles: int = 2
    approach_samples: int = 20
    derivative_tau_s: float = 0.003
    h_s: float = 1e-3

    def references(self, sides: tuple[str, ...], limp_home_deg: float) -> list[tuple[str, float]]:
        """(side, reference [deg]) per sample."""
        out: list[tuple[str, float]] = []
        here = limp_home_deg
        n = self.period_samples * self.cycles
        t = np.arange(n) / self.period_samples
        for side in sides:
            lo, hi = self.lower_range_deg if side == "lower" else self.upper_range_deg
            c = limp_home_deg + 0.5 * (lo + hi)
            a = 0.5 * (hi - lo) + 0.2
            start = c - a if side == "upper" else c + a
            for r in np.linspace(here, start, self.approach_samples):
                out.append((side, float(r)))
            for r in c - a * np.cos(2 * np.pi * t) * (1 if side == "upper" else -1):
                out.append((side, float(r)))
            here = out[-1][1]
        return out


class SweepExperiment:
    """Closed-loop sweep of the sides in ``sides`` (lower and/or upper)."""

    def __init__(
        self,
        plan: SweepPlan,
        start: DeadZoneEstimate,
        sides: tuple[str, ...],
        voltage_limit_v: float = 12.0,
        limp_home_deg: float | None = None,
    ) -> None:
        self.plan = plan
        self.start = start
        self.sides = sides
        self._limit = voltage_limit_v
        self._refs: list[tuple[str, float]] | None = None
        self._k = 0
        self._prev = 0.0
        self._vel = 0.0
        self._a = math.exp(-plan.h_s / plan.derivative_tau_s)
        self.limp_home_deg: float | None = limp_home_deg

    def next(self, obs: Observation) -> float | None:
        y = obs.angle_deg
        if self._refs is None:
            if self.limp_home_deg is None:
                self.limp_home_deg = y
            self._refs = self.plan.references(self.sides, self.limp_home_deg)
            self._prev = y
        if self._k >= len(self._refs):
            return None
        side, r = self._refs[self._k]
        self._k += 1
        self._vel = self._a * self._vel + (1 - self._a) * (y - self._prev) / self.plan.h_s
        self._prev = y
        K0, b0 = self.start.side(side)
        kp, kd = self.plan.lower_gains if side == "lower" else self.plan.upper_gains
        assert self.limp_home_deg is not None
        v = b0 + (r - self.limp_home_deg) / K0 + kp * (r - y) - kd * self._vel
        return float(np.clip(v, -self._limit, self._limit))

    def side_slices(self) -> dict[str, slice]:
        n = self.plan.approach_samples + self.plan.period_samples * self.plan.cycles
        return {s: slice(i * n, (i + 1) * n) for i, s in enumerate(self.sides)}


def resistance_from_trace(trace: Trace, window: int = 15) -> float:
    """Armature resistance [Ω] from ``u = R i + L di/dt + K_m ω`` over a record."""
    h = trace.h_s
    i = trace.current_a
    w = savgol_filter(trace.angle_deg, window, 2, deriv=1, delta=h)
    im = 0.5 * (i[:-1] + i[1:])
    di = np.diff(i) / h
    A = np.column_stack([im, di, w[:-1]])
    coef, *_ = np.linalg.lstsq(A, trace.voltage_v[:-1], rcond=None)
    if not coef[0] > 0:
        raise CalibrationError(f"the record gives a non-positive resistance {coef[0]:.3g} Ω")
    return float(coef[0])


def analyse_sweep(
    trace: Trace,
    experiment: SweepExperiment,
    *,
    window: int = 15,
    moving_deg_s: float = 8.0,
    guard: int = 3,
) -> list[SideResult]:
    """The per-side regression described in the module docstring."""
    if experiment.limp_home_deg is None:
        raise CalibrationError("the sweep never ran")
    th0 = experiment.limp_home_deg
    r_ohm = resistance_from_trace(trace, window)
    out = []
    for side, sl in experiment.side_slices().items():
        y = trace.angle_deg[sl]
        cur = trace.current_a[sl]
        if y.shape[0] <= window:
            raise CalibrationError(f"the {side} sweep record is too short")
        ys = savgol_filter(y, window, 2)
        w = savgol_filter(y, window, 2, deriv=1, delta=trace.h_s)
        moving = minimum_filter1d((np.abs(w) > moving_deg_s).astype(int), 2 * guard + 1) > 0
        lo, hi = (
            experiment.plan.lower_range_deg if side == "lower" else experiment.plan.upper_range_deg
        )
        mask = moving & (ys > th0 + lo) & (ys < th0 + hi)
        if mask.sum() < 10:
            raise CalibrationError(f"the {side} sweep has {mask.sum()} usable samples")
        yy = ys[mask] - th0
        A = np.column_stack([np.ones_like(yy), yy, w[mask], np.sign(w[mask])])
        coef, *_ = np.linalg.lstsq(A, cur[mask], rcond=None)
        if coef[1] <= 0:
            raise CalibrationError(f"the {side} sweep gives a non-positive gain")
        K = 1.0 / (coef[1] * r_ohm)
        b = coef[0] * r_ohm
        rng = (float(ys[mask].min()), float(ys[mask].max()))
        out.append(SideResult(side, float(K), float(b), rng))
    return out
