"""The trajectory law's settings and its per-tick state, as named records.

:class:`TrajectoryConfig` is frozen: the law's options that concern the trajectory
(taken from :class:`~core.control.law.LawConfig` by :meth:`TrajectoryConfig.from_law`,
with no defaults of their own) and the kernel's own tuning (thresholds of the modes,
the knock amplitude's learning steps) with their defaults. :meth:`TrajectoryConfig.record`
packs it into a one-element numpy structured array whose fields carry the same names,
which is what the compiled kernels of :mod:`core.control.trajectory` read
(``c.knock_band_deg``).

:data:`STATE_DTYPE` is the kernel's state: the plan's present point, the target, the
mode flags and each mode's own variables (see the field comments). A law holds it as a
one-element structured array (:func:`new_state`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from core.control.inverse import InverseModel
    from core.control.law import LawConfig

#: samples of each half of the window that tells a stopped plate (positioning)
KNOCK_STILL = 8


@dataclass(frozen=True)
class TrajectoryConfig:
    """Settings of the trajectory law's kernel.

    From the law's options (see :class:`~core.control.law.LawConfig` for their meaning):
    ``voltage_limit_v``, ``h_s``, ``hold_band_deg``, ``hold_release_deg``,
    ``hold_below_only``, ``discrete_feedforward``, ``measured_current`` (the law's
    ``current_noise_a > 0``), ``observe_raw_feedforward`` (only with the current
    measured), ``dither_band_deg``, ``knock_band_deg``, ``knock_width``, ``knock_wait``,
    ``knock_gain``, ``knock_short_band_deg``, ``torque_disturbance`` and
    ``cross_band_deg`` (the overlap band's half-width with ``crossing_stop``, else 0: no
    crossing stop).

    The kernel's tuning:

    arrived_deg, arrived_deg_s : the plan has arrived when this close to the target
        and this slow
    below_margin_deg : "below the dead-zone" for the hold and the dither: a target this
        far under the dead-zone position
    hold_spread : a hold needs the window's errors within this many hold bands
    cross_done_a : a crossing ends when the armature current is this close to the far
        side's holding value [A] …
    cross_max : … or after this many samples
    cross_short_deg, cross_ramp_a_ms : a crossing to a target this close beyond the
        overlap band's far edge [deg] flips the current along a ramp [A/ms]
    static_per_kinetic : a stuck plate moves when the motor's current exceeds this many
        times the kinetic friction (the static friction; thesis Table 1)
    knock_no_motion_deg : a knock's result below this counts as no motion
    knock_settle : samples after a knock before the plate's rest position is averaged
    knock_near_deg, knock_near_deg_s : positioning starts once the plan is this close
        to the target …
    knock_still, knock_still_deg, knock_still_spread_deg : … and the means of the last
        two sets of ``knock_still`` samples differ by less than ``knock_still_deg``, the
        errors spread over less than ``knock_still_spread_deg``
    knock_dz_margin_deg : positioning works below this distance under the dead-zone
        position (outside the overlap band, where one spring alone holds the plate)
    knock_release_deg : positioning leaves for the loop when the plate is further than
        this from the target
    knock_grow : the amplitude's factor after a knock that did not move the plate
    knock_back, knock_back_far, knock_far_ratio : the factors after a knock past the
        target (``knock_back_far`` when it moved more than ``knock_far_ratio`` times the
        error it started from)
    knock_short_grow : the factor after a knock that left the plate short, off the band
    """

    # the law's options (no defaults here: the law's are theirs)
    voltage_limit_v: float
    h_s: float
    hold_band_deg: float
    hold_release_deg: float
    hold_below_only: bool
    discrete_feedforward: bool
    measured_current: bool
    observe_raw_feedforward: bool
    dither_band_deg: float
    knock_band_deg: float
    knock_width: int
    knock_wait: int
    knock_gain: float
    knock_short_band_deg: float
    torque_disturbance: bool
    cross_band_deg: float
    # the kernel's tuning
    arrived_deg: float = 1e-3
    arrived_deg_s: float = 0.5
    below_margin_deg: float = 1.0
    hold_spread: float = 3.0
    cross_done_a: float = 0.03
    cross_max: int = 40
    cross_short_deg: float = 0.2
    cross_ramp_a_ms: float = 0.06
    static_per_kinetic: float = 1.4
    knock_no_motion_deg: float = 0.004
    knock_settle: int = 3
    knock_near_deg: float = 0.05
    knock_near_deg_s: float = 5.0
    knock_still: int = KNOCK_STILL
    knock_still_deg: float = 0.012
    knock_still_spread_deg: float = 0.12
    knock_dz_margin_deg: float = 0.6
    knock_release_deg: float = 0.3
    knock_grow: float = 1.2
    knock_back: float = 0.9
    knock_back_far: float = 0.8
    knock_far_ratio: float = 2.0
    knock_short_grow: float = 1.05

    @staticmethod
    def from_law(config: LawConfig, inverse: InverseModel) -> TrajectoryConfig:
        """The kernel's settings for a law's options (the tuning at its defaults)."""
        current = config.current_noise_a > 0
        return TrajectoryConfig(
            voltage_limit_v=config.voltage_limit_v,
            h_s=config.h_s,
            hold_band_deg=config.hold_band_deg,
            hold_release_deg=config.hold_release_deg,
            hold_below_only=config.hold_below_only,
            discrete_feedforward=config.discrete_feedforward,
            measured_current=current,
            observe_raw_feedforward=current and config.observe_raw_feedforward,
            dither_band_deg=config.dither_band_deg,
            knock_band_deg=config.knock_band_deg,
            knock_width=config.knock_width,
            knock_wait=config.knock_wait,
            knock_gain=config.knock_gain,
            knock_short_band_deg=config.knock_short_band_deg,
            torque_disturbance=config.torque_disturbance,
            cross_band_deg=inverse.overlap_half_deg if config.crossing_stop else 0.0,
        )

    def record(self) -> np.ndarray:
        """The settings as a one-element structured array (fields named as here)."""
        out = np.zeros(1, dtype=CONFIG_DTYPE)
        for f in dataclasses.fields(self):
            out[0][f.name] = getattr(self, f.name)
        return out


_KINDS = {"float": np.float64, "int": np.int64, "bool": np.bool_}
CONFIG_DTYPE = np.dtype(
    [(f.name, _KINDS[str(f.type)]) for f in dataclasses.fields(TrajectoryConfig)], align=True
)

STATE_DTYPE = np.dtype(
    [
        # the plan's present point [deg, deg/s, deg/s², deg/s³], its target and the
        # step's direction (+1 up, -1 down)
        ("p", np.float64),
        ("v", np.float64),
        ("a", np.float64),
        ("j", np.float64),
        ("target", np.float64),
        ("direction", np.float64),
        # ticks since the step began (the error window's write index)
        ("k", np.int64),
        # the modes beside tracking: hold, positioning, crossing (and a crossing done)
        ("held", np.bool_),
        ("positioning", np.bool_),
        ("crossing", np.bool_),
        ("crossed", np.bool_),
        # hold: the window's mean voltage
        ("v_hold", np.float64),
        # tracking: the dead-zone compensation the voltage holds and the feed-forward [V]
        ("comp", np.float64),
        ("ff", np.float64),
        # positioning: samples left of the knock, samples since it, its sign, the
        # holding voltage, the learnt amplitude, the error before the knock (NaN: none
        # to learn from) and the sum of errors since the plate stopped
        ("knock_left", np.int64),
        ("knock_count", np.int64),
        ("knock_sign", np.float64),
        ("knock_base", np.float64),
        ("knock_amp", np.float64),
        ("knock_e0", np.float64),
        ("knock_sum", np.float64),
        # crossing: samples in it, the far side's holding current, the ramp's present
        # current (NaN: no ramp) [A]
        ("cross_count", np.int64),
        ("cross_i_far", np.float64),
        ("cross_ramp", np.float64),
        # the armature's model current [A] (when it is not measured)
        ("i_model", np.float64),
    ],
    align=True,
)


def new_state() -> np.ndarray:
    """A zeroed kernel state (one-element structured array of :data:`STATE_DTYPE`)."""
    return np.zeros(1, dtype=STATE_DTYPE)
