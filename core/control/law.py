"""The runtime control law: one object per unit, a sample in, a motor voltage out.

:class:`ControlLaw` wraps the compiled tick of :mod:`core.control.kernel` with the
reference handling (travel limits, the guard band around the dead-zone with "refuse" or
"two-stage" approach, SPEC §6) and the estimator hook through which an adaptation law
updates ``b_u``, ``b_l`` and the dead-zone position each tick.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import scipy.linalg

from core.control import kernel as K
from core.control import trajectory as T
from core.control.inverse import M_R, InverseModel
from core.control.tracking import TrajectoryTracking
from core.control.trajectory_config import KNOCK_STILL
from core.design.lqg import LqgDesign, LqgGains

#: what the kernels' matrices are built from: a full design or its gains alone
Gains = LqgDesign | LqgGains

COMPENSATIONS = {
    "none": K.COMP_NONE,
    "hard": K.COMP_HARD,
    "soft": K.COMP_SOFT,
    "reference": K.COMP_REFERENCE,
}


class ReferenceError_(ValueError):
    """A reference the law refuses (outside the travel, or in the guard band)."""


@dataclass(frozen=True)
class DeadZone:
    """Dead-zone estimates the compensation uses [V, V, deg]."""

    b_u_v: float
    b_l_v: float
    dzpos_deg: float


@dataclass(frozen=True)
class LawConfig:
    """Everything but the region designs.

    Attributes
    ----------
    compensation : none | hard | soft | reference
    soft_band_deg : half-width of the soft compensation's interpolation band
    soften_samples : samples over which a switch of the hard compensation is ramped
    overlap_fix : the overlapping-spring fix (thesis §10.3)
    fix_band_deg : the fix is active within this distance of the dead-zone
    feedforward : reference feed-forward through the model's steady state
    disturbance_feedback : subtract the observer's input-disturbance estimate
    prefilter_tau_s : first-order reference prefilter time constant (0: none)
    voltage_limit_v : saturation
    guard_band_deg : references this close to the dead-zone are refused or staged
    guard_mode : refuse | two-stage
    travel_deg : allowed reference range
    switch_hysteresis_deg : region switching hysteresis around the dead-zone position
    integrate_band_deg : integrate the error only while it is smaller than this
        (conditional integration; 0: always)
    anti_windup : tracking (the active integrator follows the saturated output, thesis
        Fig. 19) or clamping (the active integrator stops while saturated)
    current_offset_a : the current sense's reading at zero current [A], taken off every
        measured current (commissioning measures it with the motor off)
    track_resistance : follow the armature resistance from the measured current while the
        plate is still (:mod:`core.control.resistance`) and scale every voltage the
        feed-forward and the dead-zone compensation take from the set with it (the
        trajectory law with the current measured)
    track_resistance_from_edges : without the current fit, follow the armature resistance
        from the dead-zone edges an estimator adapts (each ∝ R,
        :class:`core.control.resistance.EdgeResistanceTracker`) against the set's edges,
        and scale the model as ``track_resistance`` does (the edges are the estimator's).
        Only for a set whose edges were adapted at the R of its physical model (a
        commissioned set after its adaptation stage): with edges from elsewhere, e.g. a
        poor start, their ratio measures their error, not R
    shared_observer : one observer state and integrator for both regions, whose
        matrices switch with the region (for designs in a common state basis, e.g. the
        unit's physical linearisation); otherwise each region has its own observer and
        the inactive controller tracks the active one
    reference_model_rad_s : natural frequency of a critically damped reference model;
        when set, the integrator integrates the deviation from the model's response
        instead of from the reference, so a nominal transient does not wind it up
    feedforward_by_reference : take the feed-forward's steady state from the model of
        the reference's side of the dead-zone (a step through it aims at the target's
        equilibrium from the start) instead of the active region's
    trajectory_rad_s : when set, two-degree-of-freedom tracking
        (:mod:`core.control.trajectory`): each reference step becomes a 4th-order
        trajectory of this bandwidth (for steps up to ``trajectory_step_deg``, falling as
        ``|Δ|^-trajectory_exponent`` beyond), the plant's inverse along it is the
        feed-forward, and the LQG regulates the deviation (needs an inverse model); the
        compensation, feed-forward and prefilter options above are then unused
    hold_band_deg : hold the mean voltage once the trajectory has arrived and the mean
        error over ``hold_window`` samples is within this band (0: never); released
        beyond ``hold_release_deg`` or on a new reference; only below the dead-zone
        (where static friction holds the plate) when ``hold_below_only``
    discrete_feedforward : the trajectory's inverse per sample (the armature's exact
        step between the demands at this point and the next) instead of the continuous
        inverse at the point; open loop it follows the trajectory better through the
        overlap band, but closed loop it does not improve the battery and it biases the
        Kalman adaptation when hot, so the continuous inverse is the default (figures:
        docs/recorded-results.md)
    current_noise_a : when > 0, the measured armature current (``update``'s
        ``current_a``) is the observer's second output with this noise σ [A]; the angle
        is then no longer the only window on the armature and the angle noise stops
        driving the voltage (trajectory law, physical basis only)
    observe_raw_feedforward : feed the observer the voltage relative to the unclipped
        feed-forward, so that where the trajectory asks for more than the supply gives
        (crossing the dead-zone's preloads) the shortfall is seen as what it is instead
        of as a disturbance
    dither_band_deg : below the dead-zone, once the trajectory has arrived, a plate that
        static friction holds further than this from the target is moved with the
        angle-only observer gains, whose noise-driven voltage ripple works the friction
        like a dither (the measured-current gains are quiet and would leave it there)
    knock_band_deg : when > 0, impulsive positioning below the dead-zone replaces the
        hold: once the trajectory has (nearly) arrived and the plate has stopped, it is
        held at the model's friction-free holding voltage, and while its averaged error
        is beyond this band, bipolar pulses knock it toward the target (trajectory law)
    knock_width : samples of each polarity of a knock (``+A`` then ``-A``)
    knock_wait : samples averaged after a knock before the next may follow
    knock_short_band_deg : the band for a plate resting short of the target (where a
        knock risks overshoot), when wider than ``knock_band_deg``
    knock_gain : the first knock's amplitude, as a multiple of the pulse that just
        reaches the estimated static friction (the amplitude then learns from results)
    feedforward_band_min_deg : the feed-forward flips the springs' preloads over at
        least this half-width around the dead-zone position, even where the unit's
        overlap band is narrower (trajectory law): the armature cannot flip its current
        by the two preloads (about 1 A) faster than ``L ΔI / 12 V`` ≈ 6 ms, so a flip
        demanded within a narrow band is clipped and leaves the plate stuck at the
        dead-zone while the trajectory moves on
    torque_disturbance : with the current measured, the observer's disturbance state is a
        torque on the plate (in volts at stall) instead of a voltage on the armature, and
        the loop holds the standing current that cancels it: a voltage disturbance is
        pinned by the measured current, so an error in the edges (a torque) went unseen
    current_disturbance_noise : when > 0, the process noise of the disturbance state in
        the current-measuring observer (the region designs' otherwise)
    crossing_stop : through the dead-zone, the plan stops at the edge of the overlap band
        while a one-sample current controller flips the armature current to the far
        edge's holding value (the measured current, or the armature model's), then starts
        again from rest at the far edge, at the bandwidth of the rest of the step; the
        plate sits against the far spring's preload meanwhile whatever the plan says
    """

    compensation: str = "hard"
    soft_band_deg: float = 0.5
    soften_samples: int = 3
    overlap_fix: bool = False
    fix_band_deg: float = 2.0
    feedforward: bool = False
    disturbance_feedback: bool = False
    prefilter_tau_s: float = 0.0
    voltage_limit_v: float = 12.0
    guard_band_deg: float = 0.5
    guard_mode: str = "two-stage"
    travel_deg: tuple[float, float] = (-0.5, 90.0)
    switch_hysteresis_deg: float = 0.0
    integrate_band_deg: float = 0.0
    anti_windup: str = "tracking"
    shared_observer: bool = False
    reference_model_rad_s: float = 0.0
    feedforward_by_reference: bool = False
    trajectory_rad_s: float = 0.0
    trajectory_step_deg: float = 3.0
    trajectory_exponent: float = 0.5
    hold_band_deg: float = 0.0
    hold_release_deg: float = 0.07
    hold_window: int = 32
    hold_below_only: bool = True
    discrete_feedforward: bool = False
    current_noise_a: float = 0.0
    observe_raw_feedforward: bool = False
    dither_band_deg: float = 1e9
    knock_band_deg: float = 0.0
    knock_width: int = 2
    knock_wait: int = 14
    knock_gain: float = 1.3
    knock_short_band_deg: float = 0.0
    feedforward_band_min_deg: float = 0.0
    torque_disturbance: bool = False
    current_disturbance_noise: float = 0.0
    crossing_stop: bool = False
    track_resistance: bool = False
    track_resistance_from_edges: bool = False
    current_offset_a: float = 0.0
    h_s: float = 1e-3

    def __post_init__(self) -> None:
        if self.compensation not in COMPENSATIONS:
            raise ValueError(
                f"compensation={self.compensation!r}: use one of {', '.join(COMPENSATIONS)}"
            )
        if self.guard_mode not in ("refuse", "two-stage"):
            raise ValueError(f"guard_mode={self.guard_mode!r}: use 'refuse' or 'two-stage'")
        if self.anti_windup not in ("tracking", "clamping"):
            raise ValueError(f"anti_windup={self.anti_windup!r}: use 'tracking' or 'clamping'")
        if self.voltage_limit_v <= 0:
            raise ValueError(f"voltage_limit_v must be positive, got {self.voltage_limit_v}")
        if self.trajectory_rad_s < 0 or self.trajectory_step_deg <= 0:
            raise ValueError(
                f"trajectory_rad_s={self.trajectory_rad_s} must be >= 0 and "
                f"trajectory_step_deg={self.trajectory_step_deg} positive"
            )
        if self.knock_band_deg < 0 or self.knock_width < 1 or self.knock_wait < 2:
            raise ValueError(
                f"knock_band_deg={self.knock_band_deg} must be >= 0, knock_width="
                f"{self.knock_width} >= 1 and knock_wait={self.knock_wait} >= 2"
            )
        still = 2 * KNOCK_STILL
        if self.knock_band_deg > 0 and self.hold_window < still:
            raise ValueError(
                f"hold_window={self.hold_window}: positioning (knock_band_deg > 0) needs "
                f"at least {still} samples to see that the plate has stopped"
            )
        if self.torque_disturbance and self.current_noise_a <= 0:
            raise ValueError("torque_disturbance needs the measured current (current_noise_a > 0)")
        if self.current_disturbance_noise < 0:
            raise ValueError(
                f"current_disturbance_noise must be >= 0, got {self.current_disturbance_noise}"
            )
        if self.crossing_stop and self.trajectory_rad_s <= 0:
            raise ValueError("crossing_stop needs the trajectory law (trajectory_rad_s > 0)")
        if self.track_resistance_from_edges and self.trajectory_rad_s <= 0:
            raise ValueError(
                "track_resistance_from_edges needs the trajectory law (trajectory_rad_s > 0)"
            )
        if self.knock_gain <= 0:
            raise ValueError(f"knock_gain must be positive, got {self.knock_gain}")
        if self.hold_window < 2 or self.hold_release_deg < self.hold_band_deg:
            raise ValueError(
                f"hold_window={self.hold_window} must be >= 2 and hold_release_deg="
                f"{self.hold_release_deg} at least hold_band_deg={self.hold_band_deg}"
            )


class Estimator(Protocol):
    """Adaptation hook: sees each tick's data and may return new dead-zone estimates."""

    def update(self, law: ControlLaw, angle_deg: float, voltage_v: float) -> DeadZone | None: ...


@dataclass
class _TwoStage:
    final_deg: float
    settled: int = 0


def _scipy_log(a: np.ndarray) -> np.ndarray:
    """The real matrix logarithm (scipy's inverse scaling and squaring)."""
    return np.real(scipy.linalg.logm(a))


def _eigen_log(a: np.ndarray) -> np.ndarray:
    """The real matrix logarithm from the eigen-decomposition: the same matrix to
    rounding for a diagonalisable ``a`` at a small fraction of :func:`_scipy_log`'s
    cost (which serves when the eigenvectors are nearly dependent)."""
    w, v = np.linalg.eig(a)
    if np.any(w == 0) or np.linalg.cond(v) > EIGEN_LOG_MAX_COND:
        return _scipy_log(a)
    return np.real(v @ np.diag(np.log(w.astype(complex))) @ np.linalg.inv(v))


def _steady_state(design: Gains) -> tuple[np.ndarray, float]:
    A, B, C = design.model.A, design.model.B, design.model.C
    n = A.shape[0]
    x_per_u = np.linalg.solve(np.eye(n) - A, B).ravel()
    g0 = float(C.ravel() @ x_per_u)
    return x_per_u / g0, 1.0 / g0


#: the eigenvector matrix's condition number up to which :func:`_eigen_log` trusts it
EIGEN_LOG_MAX_COND = 1e8
#: a law tracking the resistance keeps its scheduled design until another is nearer to
#: the ratio by this fraction of the schedule's spacing
SCHEDULE_HYSTERESIS = 0.5


@dataclass(frozen=True)
class _FeedbackState:
    """The feedback's state at a change of model: the disturbance estimate's voltage
    gain, the region's state feedback, the observer state and the integrator."""

    gain: float
    ll: np.ndarray
    xh: np.ndarray
    xi: float


@dataclass(frozen=True)
class RegionMatrices:
    """The compiled kernels' matrices of the two regions (row 0 above, row 1 below):
    the augmented model ``phi``/``gam``/``co`` (state plus input disturbance), the
    observer gain ``kk`` and state feedback ``ll``, the steady state per degree
    ``nx``/``nu``, and the current-measuring observer's model ``phic`` and gain ``kkc``."""

    phi: np.ndarray
    gam: np.ndarray
    co: np.ndarray
    kk: np.ndarray
    ll: np.ndarray
    nx: np.ndarray
    nu: np.ndarray
    kkc: np.ndarray
    phic: np.ndarray

    def copy(self) -> RegionMatrices:
        return RegionMatrices(**{k: v.copy() for k, v in self.__dict__.items()})


@dataclass
class ControlLaw:
    """Gain-scheduled LQG with dead-zone compensation (regions: above, below)."""

    above: LqgDesign
    below: LqgDesign
    dead_zone: DeadZone
    config: LawConfig = field(default_factory=LawConfig)
    estimator: Estimator | None = None
    inverse: InverseModel | None = None
    #: designs at other armature resistances, as (ratio to the inverse model's R, above,
    #: below): the law switches to the nearest when it tracks the resistance
    resistance_schedule: tuple[tuple[float, Gains, Gains], ...] = ()

    def __post_init__(self) -> None:
        n = self.above.model.A.shape[0]
        if self.below.model.A.shape[0] != n:
            raise ValueError("above and below designs must have the same order")
        m = n + 1
        mats = self._region_matrices(self.above, self.below, self.inverse)
        self._phi, self._gam, self._co = mats.phi, mats.gam, mats.co
        self._kk, self._ll, self._nx, self._nu = mats.kk, mats.ll, mats.nx, mats.nu
        self._kkc, self._phic = mats.kkc, mats.phic
        #: the region matrices at each scheduled resistance ratio (see ``resistance_schedule``)
        #: and the one running (the law's own design is the schedule's ratio 1)
        self._scheduled = tuple(
            (ratio, mats.copy() if ratio == 1.0 else self._scheduled_matrices(ratio, a, b))
            for ratio, a, b in self.resistance_schedule
        )
        ratios = [ratio for ratio, _ in self._scheduled]
        self._schedule_index: int | None = ratios.index(1.0) if 1.0 in ratios else None
        self._xh = np.zeros((4, m))
        self._xi = np.zeros(2)
        self._st = np.zeros(K.N_STATE)
        c = self.config
        cfg = np.zeros(K.N_CONFIG)
        cfg[K.C_H] = c.h_s
        cfg[K.C_VMAX] = c.voltage_limit_v
        cfg[K.C_COMP] = COMPENSATIONS[c.compensation]
        cfg[K.C_SOFT_BAND] = c.soft_band_deg
        cfg[K.C_SOFTEN_N] = c.soften_samples
        cfg[K.C_FIX] = 1.0 if c.overlap_fix else 0.0
        cfg[K.C_FIX_BAND] = c.fix_band_deg
        cfg[K.C_USE_FF] = 1.0 if c.feedforward else 0.0
        cfg[K.C_DIST_FB] = 1.0 if c.disturbance_feedback else 0.0
        cfg[K.C_PREFILTER] = (
            float(np.exp(-c.h_s / c.prefilter_tau_s)) if c.prefilter_tau_s > 0 else 0.0
        )
        cfg[K.C_SWITCH_HYST] = c.switch_hysteresis_deg
        cfg[K.C_INT_BAND] = c.integrate_band_deg
        cfg[K.C_AW_CLAMP] = 1.0 if c.anti_windup == "clamping" else 0.0
        cfg[K.C_SHARED] = 1.0 if c.shared_observer else 0.0
        cfg[K.C_REFMODEL_W] = c.reference_model_rad_s
        cfg[K.C_FF_BY_REF] = 1.0 if c.feedforward_by_reference else 0.0
        self._cfg = cfg
        self._stage: _TwoStage | None = None
        self._reference = self.dead_zone.dzpos_deg
        self._commanded = self._reference
        self._tracking: TrajectoryTracking | None = None
        if c.trajectory_rad_s > 0:
            if self.inverse is None:
                raise ValueError("trajectory_rad_s is set but the law has no inverse model")
            self._edges0 = (self.dead_zone.b_u_v, self.dead_zone.b_l_v)
            self._tracking = TrajectoryTracking(c, self.inverse, self._edges0)
            self._tracking.retarget(
                self._reference, self._reference, self.dead_zone.dzpos_deg, self._xh
            )
        self.set_dead_zone(self.dead_zone)

    def _scheduled_matrices(self, ratio: float, above: Gains, below: Gains) -> RegionMatrices:
        if self.inverse is None:
            raise ValueError("a resistance schedule needs the law's inverse model")
        inverse = self.inverse.at_resistance_ratio(ratio)
        return self._region_matrices(above, below, inverse, log=_eigen_log)

    def _region_matrices(
        self,
        above: Gains,
        below: Gains,
        inverse: InverseModel | None,
        log: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> RegionMatrices:
        """The kernels' matrices of a design pair (the current observer on ``inverse``)."""
        n = above.model.A.shape[0]
        m = n + 1
        mats = RegionMatrices(
            phi=np.zeros((2, m, m)),
            gam=np.zeros((2, m)),
            co=np.zeros((2, m)),
            kk=np.zeros((2, m)),
            ll=np.zeros((2, m)),
            nx=np.zeros((2, n)),
            nu=np.zeros(2),
            kkc=np.zeros((2, 2, m)),
            phic=np.zeros((2, m, m)),
        )
        for j, d in enumerate((above, below)):
            A, B, C = d.model.A, d.model.B, d.model.C
            mats.phi[j, :n, :n] = A
            mats.phi[j, :n, n] = B.ravel()
            mats.phi[j, n, n] = 1.0
            mats.gam[j, :n] = B.ravel()
            mats.co[j, :n] = C.ravel()
            mats.kk[j] = np.asarray(d.K).ravel()
            mats.ll[j] = np.asarray(d.L).ravel()
            mats.nx[j], mats.nu[j] = _steady_state(d)
        mats.phic[:] = mats.phi
        if self.config.current_noise_a > 0:
            self._current_observer(mats, (above, below), inverse, log or _scipy_log)
        return mats

    def _current_observer(
        self,
        mats: RegionMatrices,
        designs: tuple[Gains, Gains],
        inv: InverseModel | None,
        log: Callable[[np.ndarray], np.ndarray],
    ) -> None:
        """Observer designs that also measure the armature current (physical basis).

        With the current measured, the angle is no longer the only window on the
        armature: the steady-state predictor gain for the outputs [angle, current] comes
        from the Riccati equation with the region's process noise and the measurement
        noises (angle: the design's; current: ``current_noise_a``). The model, the
        input-disturbance state and the state feedback stay the region's.
        """
        if inv is None or mats.phi.shape[1] != 4:
            raise ValueError(
                "current_noise_a needs the trajectory law's physical basis [θ, ω, i] "
                "and an inverse model"
            )
        for j, d in enumerate(designs):
            a = mats.phi[j].copy()
            if self.config.torque_disturbance:
                # the disturbance as a torque on the plate (in volts at stall, so the
                # feedback's -d still cancels it at rest): the ZOH effect over a sample
                n = a.shape[0] - 1
                h = self.config.h_s
                a_c = log(a[:n, :n]) / h
                big = np.zeros((n + 1, n + 1))
                big[:n, :n] = a_c * h
                km, r, jm = inv.torque_constant_nm_per_a, inv.resistance_ohm, inv.inertia_kgm2
                big[1, n] = km / (r * jm) * h
                a[:n, n] = scipy.linalg.expm(big)[:n, n]
            mats.phic[j] = a
            c = np.vstack([mats.co[j], [0.0, 0.0, 1.0, 0.0]])
            obs = d.weights.observer
            q = np.asarray(obs.R1, dtype=float).copy()
            if self.config.current_disturbance_noise > 0:
                q[-1, -1] = self.config.current_disturbance_noise
            rn = np.diag([float(np.asarray(obs.R2).ravel()[0]), self.config.current_noise_a**2])
            p = scipy.linalg.solve_discrete_are(a.T, c.T, q, rn)
            gain = a @ p @ c.T @ np.linalg.inv(c @ p @ c.T + rn)
            mats.kkc[j] = gain.T

    # --- reference handling ----------------------------------------------------------
    def check_reference(self, reference_deg: float) -> None:
        """Raise :class:`ReferenceError_` naming the problem if a reference is refused."""
        lo, hi = self.config.travel_deg
        r = float(reference_deg)
        if not (lo <= r <= hi):
            raise ReferenceError_(f"reference_deg={r} is outside the travel [{lo}, {hi}]°")
        g = self.config.guard_band_deg
        dz = self.dead_zone.dzpos_deg
        if self.config.guard_mode == "refuse" and abs(r - dz) < g:
            raise ReferenceError_(
                f"reference_deg={r} lies in the guard band ±{g}° around the dead-zone at {dz:.2f}°"
            )

    def set_reference(self, reference_deg: float) -> None:
        """Validate and take a new reference (two-stage approach inside the guard band)."""
        self.check_reference(reference_deg)
        r = float(reference_deg)
        self._commanded = r
        g = self.config.guard_band_deg
        dz = self.dead_zone.dzpos_deg
        if abs(r - dz) < g:
            side = 1.0 if r >= dz else -1.0
            self._stage = _TwoStage(final_deg=r)
            self._reference = dz + side * (g + 0.5)
        else:
            self._stage = None
            self._reference = r

    @property
    def reference_deg(self) -> float:
        """The reference the loop is tracking now (a stage target while staging)."""
        return self._reference

    # --- the tick --------------------------------------------------------------------
    def reset(self, angle_deg: float) -> None:
        """Start from rest at ``angle_deg`` (observers and integrators cleared)."""
        self._xh[:] = 0.0
        self._xi[:] = 0.0
        self._st[:] = 0.0
        dz = self.dead_zone.dzpos_deg
        above = angle_deg >= dz
        self._st[K.S_REGION] = 0.0 if above else 1.0
        edge = self.dead_zone.b_u_v if above else self.dead_zone.b_l_v
        if self.config.compensation in ("hard", "reference"):
            self._st[K.S_COMP] = self._st[K.S_COMP_TARGET] = self._st[K.S_COMP_FROM] = edge
            self._st[K.S_SOFTEN_K] = self.config.soften_samples
        # observer states at the steady state of the present angle (plant at rest)
        for j in range(2):
            n = self._nx.shape[1]
            self._xh[j, :n] = self._nx[j] * (angle_deg - dz)
        self._reference = float(angle_deg)
        self._commanded = float(angle_deg)
        self._stage = None
        if self._tracking is not None:
            self._tracking.reset(angle_deg, dz, self._xh)

    def update(
        self,
        angle_deg: float,
        reference_deg: float | None = None,
        current_a: float | None = None,
    ) -> float:
        """One tick: returns the motor voltage for the next sample.

        ``current_a`` is the measured motor current at the same sample, when the driver
        has one (used by the trajectory law when ``measured_current`` is set).
        """
        if reference_deg is not None and reference_deg != self._commanded:
            self.set_reference(reference_deg)
        if self._stage is not None:
            if abs(angle_deg - self._reference) < 0.2:
                self._stage.settled += 1
                if self._stage.settled >= 30:
                    self._reference = self._stage.final_deg
                    self._stage = None
            else:
                self._stage.settled = 0
        if current_a is not None and self.config.current_offset_a != 0.0:
            current_a = current_a - self.config.current_offset_a
        if self._tracking is not None:
            tr = self._tracking
            tr.follow_resistance(angle_deg, current_a)
            v = self._tick_trajectory(tr, angle_deg, current_a)
            tr.last_v = v
        else:
            v = self._tick(angle_deg)
        if self.estimator is not None:
            new = self.estimator.update(self, angle_deg, v)
            if new is not None:
                self.set_dead_zone(new)
        return v

    def _tick_trajectory(
        self, tr: TrajectoryTracking, angle_deg: float, current_a: float | None
    ) -> float:
        if self._reference != tr.target_deg:
            ratio = tr.take_resistance(self.dead_zone if self.estimator is not None else None)
            if ratio is not None:
                self._switch_resistance(tr, ratio)
            tr.retarget(self._reference, float(tr.s["p"]), self.dead_zone.dzpos_deg, self._xh)
        return T.tick_trajectory(
            angle_deg,
            math.nan if current_a is None else float(current_a),
            self.estimator is not None,
            self._cfg,
            tr.record,
            tr.plans,
            *tr.model,
            self._phi,
            self._gam,
            self._co,
            self._ll,
            self._kk,
            self._kkc,
            self._phic,
            self._xh,
            self._xi,
            tr.state,
            tr.windows,
            tr.pair,
            self._st,
        )

    def _tick(self, angle_deg: float) -> float:
        return K.tick(
            angle_deg,
            self._reference,
            self._cfg,
            self._phi,
            self._gam,
            self._co,
            self._kk,
            self._ll,
            self._nx,
            self._nu,
            self._xh,
            self._xi,
            self._st,
        )

    # --- estimates and telemetry -----------------------------------------------------
    def _switch_resistance(self, tr: TrajectoryTracking, ratio: float) -> None:
        """Run from now on at the tracked resistance ``ratio``: the model's voltages, the
        dead-zone edges (unless an estimator adapts them) and the region matrices of the
        nearest scheduled design, without a bump in the voltage (:meth:`_bumpless`)."""
        j = int(self._st[K.S_REGION])
        p = float(tr.s["p"])
        held_before = tr.static_voltage(p, self.dead_zone)
        before = _FeedbackState(
            self._disturbance_gain(j), self._ll[j].copy(), self._xh[0].copy(), float(self._xi[0])
        )
        tr.rescale(ratio)
        if self.estimator is None:
            b_u, b_l = self._edges0
            dz = self.dead_zone
            self.set_dead_zone(DeadZone(b_u * ratio, b_l * ratio, dz.dzpos_deg))
        redesigned = False
        if self._scheduled:
            k = self._scheduled_design(ratio)
            redesigned = k != self._schedule_index
            self._schedule_index = k
            mats = self._scheduled[k][1]
            for name in ("phi", "gam", "co", "kk", "ll", "nx", "nu", "kkc", "phic"):
                np.copyto(getattr(self, f"_{name}"), getattr(mats, name))
        held_change = tr.static_voltage(p, self.dead_zone) - held_before
        self._bumpless(j, held_change, before, restart=redesigned)

    def _scheduled_design(self, ratio: float) -> int:
        """The scheduled design for a resistance ratio: the nearest, unless the running
        one is within a hysteresis of it (no chatter about a midpoint)."""

        def distance(i: int) -> float:
            return abs(math.log(self._scheduled[i][0] / ratio))

        best = min(range(len(self._scheduled)), key=distance)
        now = self._schedule_index
        if now is None or len(self._scheduled) < 2:
            return best
        spacing = min(math.log(b[0] / a[0]) for a, b in itertools.pairwise(self._scheduled))
        return now if distance(now) - distance(best) < SCHEDULE_HYSTERESIS * spacing else best

    def _disturbance_gain(self, j: int) -> float:
        """How much the voltage falls per volt of the disturbance estimate (its own −d̂,
        and with the torque disturbance the current it asks for, ``L_i d̂ / R``)."""
        tr = self._tracking
        if tr is None or not (self.config.torque_disturbance and self.measures_current):
            return 1.0
        return 1.0 + float(self._ll[j, 2]) / float(tr.model.p[M_R])

    def _bumpless(
        self, j: int, held_change_v: float, before: _FeedbackState, *, restart: bool
    ) -> None:
        """Keep the voltage the law applies across a change of model.

        The disturbance estimate gives back what the holding voltage gained. With a new
        design (``restart``), what the observer and the integrator had settled to at the
        hold was mostly the old model's error: the observer restarts at rest with the
        whole feedback voltage in its disturbance estimate and the integrator cleared,
        and then re-learns under the new model.
        """
        xh = self._xh
        n = xh.shape[1] - 1
        gain = self._disturbance_gain(j)
        if not restart:
            xh[0, n] = (before.gain * before.xh[n] + held_change_v) / gain
            return
        feedback_v = -before.gain * before.xh[n] - before.ll[n] * before.xi
        for q in range(n):
            feedback_v -= before.ll[q] * before.xh[q]
        xh[0, :n] = 0.0
        xh[0, n] = (held_change_v - feedback_v) / gain
        self._xi[0] = 0.0

    @property
    def resistance_ratio(self) -> float:
        """The tracked armature resistance over the commissioned one (1 without tracking)."""
        return self._tracking.resistance_ratio if self._tracking is not None else 1.0

    def set_dead_zone(self, dz: DeadZone) -> None:
        """The estimator hook: new dead-zone estimates, used from the next tick."""
        self.dead_zone = dz
        self._cfg[K.C_B_U] = dz.b_u_v
        self._cfg[K.C_B_L] = dz.b_l_v
        self._cfg[K.C_DZPOS] = dz.dzpos_deg

    @property
    def region(self) -> str:
        return "above" if self._st[K.S_REGION] == 0.0 else "below"

    @property
    def measures_current(self) -> bool:
        """Whether :meth:`update` wants the measured motor current (``current_a``)."""
        return self._tracking is not None and self.config.current_noise_a > 0

    @property
    def holding(self) -> bool:
        """True while the trajectory law holds a stuck plate's voltage, or positions it
        by knocks (see :mod:`core.control.trajectory`)."""
        return self._tracking is not None and self._tracking.holding

    @property
    def positioning(self) -> bool:
        """True while the trajectory law positions a plate static friction holds below
        the dead-zone by knocks (:func:`core.control.trajectory.position_tick`)."""
        return self._tracking is not None and self._tracking.positioning

    @property
    def knock_amplitude_v(self) -> float:
        """The positioning's learnt knock amplitude [V] (0 before the first knock)."""
        return self._tracking.knock_amplitude_v if self._tracking is not None else 0.0

    @property
    def compensation_v(self) -> float:
        return float(self._st[K.S_COMP])

    @property
    def linear_voltage_v(self) -> float:
        return float(self._st[K.S_UD])

    @property
    def disturbance_estimate_v(self) -> float:
        """The active observer's input-disturbance state [V]."""
        shared = self.config.shared_observer or self._tracking is not None
        j = 0 if shared else int(self._st[K.S_REGION])
        return float(self._xh[j, -1])

    @property
    def telemetry(self) -> tuple[float, ...]:
        """(compensated voltage, region 0 above / 1 below, b_u, b_l, dzpos): the layout
        the runtime's telemetry ring reads by position."""
        dz = self.dead_zone
        return (
            float(self._st[K.S_V]),
            float(self._st[K.S_REGION]),
            dz.b_u_v,
            dz.b_l_v,
            dz.dzpos_deg,
        )
