"""Sensor scaling (thesis §5.2): volts→degrees from the stop readings, limp-home at start.

The plate rests at limp-home when the experiment starts: the first sample is the
limp-home reading (averaged over ``rest_samples`` against the sensor noise). The motor
then drives the plate to the lower stop (−0.5°) and to the upper stop (90°) and
holds each for ``hold_samples``; the readings held there fix the factor and offset of
both potentiometers (the redundant one has the opposite slope).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.calibration.experiment import Observation, Schedule, Trace

LOWER_STOP_DEG = -0.5
UPPER_STOP_DEG = 90.0


class CalibrationError(ValueError):
    """An experiment's record cannot give the estimate (the message says why)."""


@dataclass(frozen=True)
class SensorScaling:
    """Scaling of both potentiometers and the limp-home reading.

    Attributes
    ----------
    scale_deg_per_v : primary sensor factor [deg/V]
    lower_v, upper_v : primary readings at the lower (−0.5°) and upper (90°) stop [V]
    limp_home_v : primary reading at start-up [V]
    redundant_scale_deg_per_v : redundant sensor factor [deg/V] (negative)
    redundant_lower_v, redundant_upper_v : redundant readings at the stops [V]
    """

    scale_deg_per_v: float
    lower_v: float
    upper_v: float
    limp_home_v: float
    redundant_scale_deg_per_v: float
    redundant_lower_v: float
    redundant_upper_v: float

    def angle_deg(self, sensor1_v: float | np.ndarray) -> float | np.ndarray:
        """Primary reading → angle [deg]."""
        return LOWER_STOP_DEG + self.scale_deg_per_v * (np.asarray(sensor1_v) - self.lower_v)

    def redundant_angle_deg(self, sensor2_v: float | np.ndarray) -> float | np.ndarray:
        """Redundant reading → angle [deg]."""
        return LOWER_STOP_DEG + self.redundant_scale_deg_per_v * (
            np.asarray(sensor2_v) - self.redundant_lower_v
        )

    @property
    def limp_home_deg(self) -> float:
        return float(self.angle_deg(self.limp_home_v))


@dataclass(frozen=True)
class ScalingPlan:
    """Timing of the scaling experiment [samples] and the stop voltage [V]."""

    rest_samples: int = 5
    travel_samples: int = 40
    hold_samples: int = 5
    stop_voltage_v: float = 12.0

    def experiment(self) -> Schedule:
        """Rest, drive to the upper stop, then to the lower stop (braking first)."""
        n = self.travel_samples + self.hold_samples
        v = self.stop_voltage_v
        return Schedule([(0.0, self.rest_samples), (v, n), (-v, n + 10)])


def analyse_scaling(trace: Trace, plan: ScalingPlan) -> SensorScaling:
    """Scaling from a record of :meth:`ScalingPlan.experiment`."""
    r, t, hd = plan.rest_samples, plan.travel_samples, plan.hold_samples
    n = t + hd
    if trace.sensor1_v.shape[0] < r + 2 * n + 10:
        raise CalibrationError(f"scaling record has {trace.sensor1_v.shape[0]} samples, too few")
    hi = slice(r + t, r + n)
    lo = slice(r + n + t + 10, r + 2 * n + 10)
    s1, s2 = trace.sensor1_v, trace.sensor2_v
    lower, upper = float(np.mean(s1[lo])), float(np.mean(s1[hi]))
    lower2, upper2 = float(np.mean(s2[lo])), float(np.mean(s2[hi]))
    span = UPPER_STOP_DEG - LOWER_STOP_DEG
    if abs(upper - lower) < 1e-6 or abs(upper2 - lower2) < 1e-6:
        raise CalibrationError("the stop readings are equal: the plate did not reach the stops")
    return SensorScaling(
        scale_deg_per_v=span / (upper - lower),
        lower_v=lower,
        upper_v=upper,
        limp_home_v=float(np.mean(s1[:r])),
        redundant_scale_deg_per_v=span / (upper2 - lower2),
        redundant_lower_v=lower2,
        redundant_upper_v=upper2,
    )


def observe(
    sensor1_v: float,
    sensor2_v: float,
    current_a: float,
    scaling: SensorScaling | None,
    fallback_deg: float,
) -> Observation:
    """An :class:`Observation` with the angle from ``scaling`` (or the driver's angle)."""
    angle = fallback_deg if scaling is None else float(scaling.angle_deg(sensor1_v))
    return Observation(angle, sensor1_v, sensor2_v, current_a)
