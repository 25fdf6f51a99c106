"""Transient (step-response) analysis at an operating point (thesis §4.6).

From one voltage step: the static gain (change of the settled angle over the change of
voltage), the 10–90 % rise time, the time to 63 % (the dominating time constant of a
first-order approximation), and the delay: the time from the step until the angle first
leaves the pre-step noise band in the step's direction.

Units: voltages in V, angles in degrees, times in s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from core.identification.deadzone import ExperimentDataError, _pair

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class StepResponse:
    """The main properties of one step at an operating point.

    Attributes
    ----------
    step_index : sample of the voltage step
    voltage_before_v, voltage_after_v : command before / after the step [V]
    angle_before_deg, angle_after_deg : settled angle before / after [deg]
    angle_deg : operating point (mean of the two settled angles) [deg]
    static_gain_deg_per_v : Δθ / Δu [deg/V]
    rise_10_90_s : time from 10 % to 90 % of Δθ [s]
    time_constant_s : time from the step to 63 % of Δθ [s]
    delay_s : time from the step until the angle leaves the pre-step noise band [s]
    """

    step_index: int
    voltage_before_v: float
    voltage_after_v: float
    angle_before_deg: float
    angle_after_deg: float
    angle_deg: float
    static_gain_deg_per_v: float
    rise_10_90_s: float
    time_constant_s: float
    delay_s: float


def _crossing_time(x: FloatArray, level: float, h_s: float) -> float:
    """First time (interpolated, from sample 0) that x rises through level."""
    hit = np.flatnonzero(x >= level)
    if hit.size == 0:
        return float("nan")
    k = int(hit[0])
    if k == 0:
        return 0.0
    frac = (level - x[k - 1]) / (x[k] - x[k - 1])
    return (k - 1 + float(frac)) * h_s


def analyse_step(
    voltage_v: ArrayLike,
    angle_deg: ArrayLike,
    h_s: float = 1e-3,
    step_index: int | None = None,
    settle_fraction: float = 0.25,
    noise_sigmas: float = 4.0,
) -> StepResponse:
    """Analyse one open-loop voltage step.

    Parameters
    ----------
    voltage_v, angle_deg : array_like, shape (n,)
        Command and measured angle: settled before the step, settled again at the end.
    h_s : float
        Sample period [s].
    step_index : int, optional
        Sample where the new voltage is first applied; by default the largest jump of
        ``voltage_v``.
    settle_fraction : float
        Fraction of the post-step record (at its end) averaged for the settled angle,
        and of the pre-step record (at its end) for the initial angle.
    noise_sigmas : float
        The delay ends when the angle leaves ``before ± noise_sigmas·σ`` (σ of the
        pre-step angle, at least 0.005 deg).
    """
    u, y = _pair(voltage_v, angle_deg, ("voltage_v", "angle_deg"))
    if not 0 < settle_fraction <= 1:
        raise ValueError(f"settle_fraction must be in (0, 1], got {settle_fraction}")
    if step_index is None:
        step_index = int(np.argmax(np.abs(np.diff(u)))) + 1
    k0 = int(step_index)
    if not 5 <= k0 <= u.size - 10:
        raise ExperimentDataError(f"step_index={k0} leaves too little data before or after it")
    pre_n = max(3, int((k0) * settle_fraction))
    post_n = max(3, int((u.size - k0) * settle_fraction))
    u0, u1 = float(np.mean(u[k0 - pre_n : k0])), float(np.mean(u[-post_n:]))
    y0, y1 = float(np.mean(y[k0 - pre_n : k0])), float(np.mean(y[-post_n:]))
    if u1 == u0:
        raise ExperimentDataError("the voltage does not change: no step")
    dy = y1 - y0
    sigma = max(float(np.std(y[k0 - pre_n : k0])), 0.005)
    if abs(dy) <= noise_sigmas * sigma:
        raise ExperimentDataError(
            f"the angle changed by {dy:.3f} deg, within the noise ({sigma:.3f} deg): "
            "the step is too small or the plate is stuck"
        )
    # normalised response after the step, rising from 0 to 1
    x = (y[k0:] - y0) / dy
    t10 = _crossing_time(x, 0.1, h_s)
    t90 = _crossing_time(x, 0.9, h_s)
    t63 = _crossing_time(x, 1.0 - np.exp(-1.0), h_s)
    left = np.flatnonzero(x * abs(dy) > noise_sigmas * sigma)
    delay = float(left[0]) * h_s if left.size else float("nan")
    return StepResponse(
        step_index=k0,
        voltage_before_v=u0,
        voltage_after_v=u1,
        angle_before_deg=y0,
        angle_after_deg=y1,
        angle_deg=0.5 * (y0 + y1),
        static_gain_deg_per_v=dy / (u1 - u0),
        rise_10_90_s=t90 - t10,
        time_constant_s=t63,
        delay_s=delay,
    )
