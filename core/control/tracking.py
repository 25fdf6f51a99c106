"""The trajectory law's part of a :class:`~core.control.law.ControlLaw`.

:class:`TrajectoryTracking` owns what the compiled tick of :mod:`core.control.trajectory`
needs beyond the region designs: the packed inverse model, the
:class:`~core.control.trajectory_config.TrajectoryConfig` record, the state record, the
plan's matrices for the present step, the error and voltage windows, and the armature
resistance it follows: from the measured current, or else from the adapted edges.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from core.control.feedforward import spring_voltage
from core.control.inverse import M_BAND, InverseModel, PackedModel
from core.control.plan import plan_matrices, trajectory_bandwidth
from core.control.resistance import EdgeResistanceTracker, ResistanceTracker
from core.control.trajectory_config import STATE_DTYPE, TrajectoryConfig, new_state

if TYPE_CHECKING:
    from core.control.law import DeadZone, LawConfig


class TrajectoryTracking:
    """Plan, inverse model and kernel state of one trajectory law."""

    def __init__(self, law: LawConfig, inverse: InverseModel, edges_v: tuple[float, float]) -> None:
        """``edges_v``: the set's dead-zone edges (b_u, b_l) [V], at the inverse model's R."""
        self.law = law
        self.inverse = inverse
        self.config = TrajectoryConfig.from_law(law, inverse)
        self.record = self.config.record()
        self.model = self._packed(inverse)
        self.state = new_state()
        #: the error (row 0) and voltage (row 1) windows
        self.windows = np.zeros((2, law.hold_window))
        self.pair = np.zeros((2, 3))
        #: the plan's [Φ | Γ] for the step, and for what remains of it after a crossing
        self.plans = np.zeros((2, 4, 5))
        self.resistance: ResistanceTracker | None = None
        self.last_v = 0.0
        self.target_deg = math.nan
        self.edge_resistance: EdgeResistanceTracker | None = None
        if law.track_resistance and law.current_noise_a > 0:
            self.resistance = ResistanceTracker(inverse.resistance_ohm)
        elif law.track_resistance_from_edges:
            self.edge_resistance = EdgeResistanceTracker(edges_v)

    def _packed(self, inverse: InverseModel) -> PackedModel:
        """``inverse`` laid out for the kernels, the band at least the law's minimum."""
        model = inverse.pack(self.law.h_s)
        model.p[M_BAND] = max(model.p[M_BAND], self.law.feedforward_band_min_deg)
        return model

    @property
    def s(self) -> np.void:
        """The state record (fields of :data:`STATE_DTYPE`, read and written by name)."""
        return self.state[0]

    def reset(self, angle_deg: float, dzpos_deg: float, xh: np.ndarray) -> None:
        """Start from rest at ``angle_deg``: the state cleared (the learnt knock amplitude
        too), the plan at the angle."""
        xh[:] = 0.0
        self.state[:] = np.zeros(1, dtype=STATE_DTYPE)
        self.s["p"] = float(angle_deg)
        self.windows[1, :] = 0.0
        self.retarget(float(angle_deg), float(angle_deg), dzpos_deg, xh)

    def retarget(
        self, target_deg: float, from_deg: float, dzpos_deg: float, xh: np.ndarray
    ) -> None:
        """A new step: its plan (and with ``crossing_stop``, the plan of what remains
        beyond the overlap band), the modes released, the error window cleared."""
        c = self.law
        dz = dzpos_deg
        w = trajectory_bandwidth(
            target_deg - from_deg, c.trajectory_rad_s, c.trajectory_step_deg, c.trajectory_exponent
        )
        self.plans[0] = self.plans[1] = plan_matrices(w, c.h_s)
        if c.crossing_stop and (target_deg - dz) * (from_deg - dz) < 0:
            edge = dz + math.copysign(float(self.config.cross_band_deg), target_deg - dz)
            w2 = trajectory_bandwidth(
                target_deg - edge, c.trajectory_rad_s, c.trajectory_step_deg, c.trajectory_exponent
            )
            self.plans[1] = plan_matrices(w2, c.h_s)
        s = self.s
        if s["positioning"] and c.current_noise_a > 0:
            # the loop was idle while knocks positioned the plate: its observer's state is
            # stale, and its first sample kicked a plate at rest far past the target
            xh[0, :] = 0.0
        s["target"] = target_deg
        #: the state's target, for the law's check of a new reference each tick
        self.target_deg = float(target_deg)
        s["direction"] = 1.0 if target_deg >= from_deg else -1.0
        for flag in ("held", "positioning", "crossing", "crossed"):
            s[flag] = False
        s["k"] = 0
        self.windows[0, :] = 0.0

    def follow_resistance(self, angle_deg: float, current_a: float | None) -> None:
        """Give the resistance fit this sample (the voltage applied up to it)."""
        if self.resistance is not None and current_a is not None:
            self.resistance.update(angle_deg, current_a, self.last_v)

    def take_resistance(self, adapted: DeadZone | None) -> float | None:
        """At a new step: the tracked ratio when it moved since the last one taken, else
        None (the caller rescales the model with :meth:`rescale`). ``adapted``: the
        edges an estimator adapts (None without one), which measure R when the current
        does not."""
        if self.resistance is not None:
            return self.resistance.take()
        if self.edge_resistance is not None and adapted is not None:
            return self.edge_resistance.take(adapted.b_u_v, adapted.b_l_v)
        return None

    def static_voltage(self, angle_deg: float, dead_zone: DeadZone) -> float:
        """The model's holding voltage at an angle (edge plus spring rise) [V]."""
        v, _, _ = spring_voltage(
            angle_deg - dead_zone.dzpos_deg, dead_zone.b_u_v, dead_zone.b_l_v, self.model
        )
        return float(v)

    def rescale(self, ratio: float) -> None:
        """The model at ``ratio`` times the commissioned R (what scales with it:
        :meth:`InverseModel.at_resistance_ratio`), written into the kernels' arrays."""
        for now, scaled in zip(self.model, self._packed(self.inverse.at_resistance_ratio(ratio)),
                               strict=True):  # fmt: skip
            now[:] = scaled

    @property
    def resistance_ratio(self) -> float:
        tracker = self.resistance or self.edge_resistance
        return tracker.applied if tracker is not None else 1.0

    @property
    def holding(self) -> bool:
        return bool(self.s["held"] or self.s["positioning"])

    @property
    def positioning(self) -> bool:
        return bool(self.s["positioning"])

    @property
    def knock_amplitude_v(self) -> float:
        return float(self.s["knock_amp"])
