"""Describing-function prediction for one region of the runtime law, and trace measurement.

The pieces that set a limit-cycle prediction beside a closed-loop simulation (thesis §8
against §11, Fig. 51):

* :class:`CompensationResidue` — the dead-zone residue left by the runtime law's
  compensation (hard, or soft over a band, both about the *estimated* position) against
  ideal springs (an edge jump at the *true* position), as a static nonlinearity of
  ``x = θ − θ_centre`` with a numerically computed describing function. Unlike the
  closed forms of :mod:`core.analysis.describing` it takes any centre and any offset
  (also offsets larger than the soft band); at ``centre = estimate`` and hard
  compensation it equals ``HardCompensationOffset(..., centre="estimate")``.
* :func:`region_loop` — ``G = P/(1 + P·C)`` for one region's LQG design as the
  runtime kernel runs it (observer extended with the input-disturbance state, integral
  action, optional feedback of the disturbance estimate).
* :func:`measure_oscillation` — amplitude and frequency of the oscillation in a trace.

Why the centre is the reference: every controller here has integral action, so in a
periodic steady state the mean of θ equals the reference; the oscillation is centred at
r. For the thesis' case the reference is the estimated position (21° → 18° with θ̂p =
18°, θp = 17.5°), where the residue is a one-sided pulse *below* the centre: N < 0
and −1/N lies on the positive real axis (the centre="estimate" case of
:mod:`core.analysis.describing`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from core.analysis.describing import DescribingFunctionError
from core.analysis.limit_cycle import ClosedLoopGain, closed_loop_gain
from core.design.lqg import LqgDesign
from core.design.model import evaluate_ss

__all__ = [
    "CompensationResidue",
    "OscillationMeasurement",
    "controller_feedback",
    "discrete_omega",
    "measure_oscillation",
    "region_loop",
]

_PHASES = 16384


@dataclass(frozen=True)
class CompensationResidue:
    """Residue of the runtime compensation against ideal springs, ``NL = −(spring + comp)``.

    Parameters
    ----------
    b_l_v, b_u_v : float
        Dead-zone edges, V (closing b_l < 0 < b_u); used both for the springs and the
        compensation (edge estimates exact, only the position is wrong).
    true_deg : float
        True dead-zone (limp-home) position θp, degrees.
    estimate_deg : float
        Estimated position θ̂p the compensation switches at, degrees.
    centre_deg : float
        Centre of the sinusoid, degrees (the reference for a loop with integral action).
    compensation : {"hard", "soft"}
        Hard: b_u above θ̂p, b_l below. Soft: linear from b_l at θ̂p − w to b_u at
        θ̂p + w (the runtime kernel's interpolation).
    soft_band_deg : float
        Half-width w of the soft band, degrees.
    """

    b_l_v: float
    b_u_v: float
    true_deg: float
    estimate_deg: float
    centre_deg: float
    compensation: Literal["hard", "soft"] = "hard"
    soft_band_deg: float = 0.5

    def __post_init__(self) -> None:
        if not self.b_l_v < 0.0 < self.b_u_v:
            raise DescribingFunctionError(
                f"need b_l_v < 0 < b_u_v, got b_l_v={self.b_l_v!r}, b_u_v={self.b_u_v!r}"
            )
        if self.compensation not in ("hard", "soft"):
            raise DescribingFunctionError(
                f"compensation must be 'hard' or 'soft', got {self.compensation!r}"
            )
        if not self.soft_band_deg > 0:
            raise DescribingFunctionError(
                f"soft_band_deg must be positive, got {self.soft_band_deg!r}"
            )

    @property
    def offset_deg(self) -> float:
        """``θ̂p − θp``, degrees."""
        return self.estimate_deg - self.true_deg

    @property
    def amplitude_scale_deg(self) -> float:
        """Where the describing function changes shape, degrees."""
        scale = abs(self.offset_deg)
        if self.compensation == "soft":
            scale = max(scale, self.soft_band_deg)
        return max(scale, 1e-3)

    def output_v(self, x_deg: ArrayLike) -> NDArray[np.float64]:
        """NL(x), V, for x = θ − θ_centre in degrees (any shape)."""
        theta = np.asarray(x_deg, dtype=float) + self.centre_deg
        spring = np.where(theta >= self.true_deg, -self.b_u_v, -self.b_l_v)
        rel = theta - self.estimate_deg
        if self.compensation == "hard":
            comp = np.where(rel >= 0.0, self.b_u_v, self.b_l_v)
        else:
            w = self.soft_band_deg
            frac = np.clip((rel + w) / (2.0 * w), 0.0, 1.0)
            comp = self.b_l_v + (self.b_u_v - self.b_l_v) * frac
        return np.asarray(-(spring + comp), dtype=float)

    def __call__(self, x_deg: float) -> float:
        """Scalar NL(x), V (python-control's nonlinearity protocol)."""
        return float(self.output_v(x_deg))

    def gain(self, amplitude_deg: ArrayLike) -> NDArray[np.float64]:
        """N(A) = b1/A, V/°, by a midpoint rule over one period (16384 phases).

        Parameters
        ----------
        amplitude_deg : array_like, any shape
            Amplitudes A > 0, degrees.
        """
        amp = np.asarray(amplitude_deg, dtype=float)
        if not np.all(np.isfinite(amp)) or np.any(amp <= 0):
            raise DescribingFunctionError("amplitude_deg must be positive and finite")
        phi = (np.arange(_PHASES) + 0.5) * (2.0 * math.pi / _PHASES)
        s = np.sin(phi)
        flat = amp.reshape(-1)
        out = np.empty(flat.shape)
        for start in range(0, flat.size, 64):
            block = flat[start : start + 64, None]
            y = self.output_v(block * s[None, :])
            out[start : start + 64] = (y @ s) * (2.0 / _PHASES) / block[:, 0]
        return out.reshape(amp.shape)

    def describing_function(self, A: float) -> complex:
        """N(A) for python-control, scalar amplitude in degrees."""
        return complex(self.gain(A))


def controller_feedback(
    design: LqgDesign, *, disturbance_feedback: bool = False
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float]:
    """State space (A, B, C, h) of the feedback part, ``u = −C_y·y``, as the kernel runs it.

    Controller state ξ = [x̂ (n), x̂_e (1), x_i (1)]; u = −L_x x̂ − L_i x_i
    (− x̂_e with disturbance feedback); x̂⁺ = Φo x̂ + Γo u + K (y − Co x̂);
    x_i⁺ = x_i − h y. Returns the system from y to u (so C_y is its negative).

    Returns
    -------
    A : ndarray, shape (n+2, n+2)
    B : ndarray, shape (n+2, 1)
    C : ndarray, shape (1, n+2)
    h_s : float
    """
    model = design.model
    n, h = model.n_states, model.h_s
    L = np.asarray(design.L, dtype=float).reshape(1, n + 1)
    Kp = np.asarray(design.K, dtype=float).reshape(n + 1, 1)
    phi_o = np.zeros((n + 1, n + 1))
    phi_o[:n, :n] = model.A
    phi_o[:n, n] = np.asarray(model.B).ravel()
    phi_o[n, n] = 1.0
    gam_o = np.zeros((n + 1, 1))
    gam_o[:n, 0] = np.asarray(model.B).ravel()
    c_o = np.zeros((1, n + 1))
    c_o[0, :n] = np.asarray(model.C).ravel()
    F = np.zeros((1, n + 2))
    F[0, :n] = -L[0, :n]
    F[0, n] = -1.0 if disturbance_feedback else 0.0
    F[0, n + 1] = -L[0, n]
    A = np.zeros((n + 2, n + 2))
    A[: n + 1, : n + 1] = phi_o - Kp @ c_o
    A[n + 1, n + 1] = 1.0
    A[: n + 1, :] += gam_o @ F
    B = np.zeros((n + 2, 1))
    B[: n + 1, 0:1] = Kp
    B[n + 1, 0] = -h
    return A, B, F, h


def discrete_omega(h_s: float, points: int = 6000) -> NDArray[np.float64]:
    """Log-spaced frequencies over five decades up to the Nyquist frequency π/h, rad/s."""
    if not h_s > 0:
        raise ValueError(f"h_s must be positive, got {h_s!r}")
    top = math.log10(math.pi / h_s)
    return np.asarray(np.logspace(top - 5.0, top, points), dtype=float)


def region_loop(design: LqgDesign, *, disturbance_feedback: bool = False) -> ClosedLoopGain:
    """``G = P/(1 + P·C)`` with P = the region's design model and C its LQG feedback.

    Parameters
    ----------
    design : LqgDesign
        One region's design (model and gains) as the runtime law uses it.
    disturbance_feedback : bool
        Whether the law subtracts the observer's disturbance estimate (the tuned law).

    Returns
    -------
    ClosedLoopGain
        Callables of ω (rad/s) for P (°/V) and C (V/°).
    """
    model = design.model
    a_c, b_c, c_c, h = controller_feedback(design, disturbance_feedback=disturbance_feedback)
    d_c = np.zeros((1, 1))

    def plant(omega: NDArray[np.float64]) -> NDArray[np.complex128]:
        return np.asarray(
            evaluate_ss(model.A, model.B, model.C, model.D, model.h_s, omega), dtype=complex
        )

    def controller(omega: NDArray[np.float64]) -> NDArray[np.complex128]:
        return -np.asarray(evaluate_ss(a_c, b_c, c_c, d_c, h, omega), dtype=complex)

    return closed_loop_gain(plant, controller)


@dataclass(frozen=True)
class OscillationMeasurement:
    """The oscillation in a recorded angle.

    Attributes
    ----------
    amplitude_deg : float
        Amplitude of the fundamental (the FFT peak), degrees.
    half_peak_to_peak_deg : float
        Half the 1st–99th percentile spread of the detrended angle, degrees (robust to
        single noise spikes).
    frequency_rad_s : float
        Frequency of the FFT peak (parabolic interpolation), rad/s.
    mean_deg : float
        Mean angle over the window, degrees.
    rms_deg : float
        RMS of the detrended angle, degrees.
    """

    amplitude_deg: float
    half_peak_to_peak_deg: float
    frequency_rad_s: float
    mean_deg: float
    rms_deg: float

    def to_dict(self) -> dict[str, float]:
        """JSON-ready form."""
        return {
            "amplitude_deg": self.amplitude_deg,
            "half_peak_to_peak_deg": self.half_peak_to_peak_deg,
            "frequency_rad_s": self.frequency_rad_s,
            "mean_deg": self.mean_deg,
            "rms_deg": self.rms_deg,
        }


def measure_oscillation(
    angle_deg: ArrayLike, period_s: float, *, min_frequency_rad_s: float = 10.0
) -> OscillationMeasurement:
    """Amplitude and frequency of the dominant oscillation in an angle record.

    Parameters
    ----------
    angle_deg : array_like, shape (n,)
        Angle samples after the transients, degrees (n ≥ 64).
    period_s : float
        Sample period, s.
    min_frequency_rad_s : float
        Peaks below this frequency (drift) are ignored, rad/s.

    Returns
    -------
    OscillationMeasurement
    """
    y = np.asarray(angle_deg, dtype=float)
    if y.ndim != 1 or y.size < 64 or not np.all(np.isfinite(y)):
        raise ValueError(f"angle_deg must be ≥ 64 finite samples, got shape {y.shape}")
    if not period_s > 0:
        raise ValueError(f"period_s must be positive, got {period_s!r}")
    n = y.size
    t = np.arange(n)
    mean = float(np.mean(y))
    detrended = y - np.polyval(np.polyfit(t, y, 1), t)
    window = np.hanning(n)
    spectrum = np.fft.rfft(detrended * window)
    mags = np.abs(spectrum)
    omega = 2.0 * math.pi * np.fft.rfftfreq(n, period_s)
    valid = omega >= min_frequency_rad_s
    valid[-1] = False
    if not np.any(valid):
        raise ValueError("the record is too short for the frequency range")
    k = int(np.flatnonzero(valid)[np.argmax(mags[valid])])
    # parabolic interpolation on the log magnitude (Hann window)
    delta = 0.0
    if 0 < k < mags.size - 1 and mags[k - 1] > 0 and mags[k + 1] > 0:
        lm, l0, lp = np.log(mags[k - 1]), np.log(mags[k]), np.log(mags[k + 1])
        den = lm - 2.0 * l0 + lp
        if den != 0:
            delta = float(np.clip(0.5 * (lm - lp) / den, -0.5, 0.5))
    frequency = (k + delta) * 2.0 * math.pi / (n * period_s)
    # amplitude of the fundamental: sum the peak's energy over its main lobe (±2 bins)
    lo, hi = max(k - 2, 1), min(k + 3, mags.size)
    energy = float(np.sum(mags[lo:hi] ** 2))
    amplitude = 2.0 * math.sqrt(energy / (n * float(np.sum(window**2))))
    p1, p99 = np.percentile(detrended, [1.0, 99.0])
    return OscillationMeasurement(
        amplitude_deg=amplitude,
        half_peak_to_peak_deg=float(p99 - p1) / 2.0,
        frequency_rad_s=float(frequency),
        mean_deg=mean,
        rms_deg=float(np.sqrt(np.mean(detrended**2))),
    )
