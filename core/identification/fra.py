"""Frequency response analysis by sine correlation (thesis eq. 4.11).

For each sine of a :class:`~core.identification.signals.SineSet`, the output over the
measurement window (whole periods after the settling time) is correlated with a sine
and a cosine at the input frequency:
``s = h Σ y sin ωt``, ``c = h Σ y cos ωt`` and ``|G| = 2 √(s² + c²) / (T u₁)``,
``arg G = atan2(c, s)`` (the quadrant-correct form of the thesis' ``arctan(s/c)``
for ``y = |G| u₁ sin(ωt + φ)``). The input is correlated the same way and the ratio is
taken, so an input that is not exactly the commanded sine (saturation, a late sample)
is accounted for; for an exact sine the ratio equals eq. 4.11. Because the window holds
whole periods in whole samples, a constant offset and the other harmonics do not leak.

The estimate is the discrete-time response ``G(e^{jωh})`` from the sampled command to
the sampled angle.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from core.identification.deadzone import ExperimentDataError, _pair
from core.identification.signals import SineSegment

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True, eq=False)
class FrequencyResponse:
    """Measured frequency response points.

    Attributes
    ----------
    omega_rad_s : frequencies, shape (n,) [rad/s]
    gain : |G|, shape (n,) [output unit per V]
    phase_deg : arg G, unwrapped over frequency, shape (n,) [deg]
    coherence : 1 − (residual power / output power) in each window, shape (n,): how much
        of the output is the first harmonic (1 for a clean linear response)
    """

    omega_rad_s: FloatArray
    gain: FloatArray
    phase_deg: FloatArray
    coherence: FloatArray

    @property
    def gain_db(self) -> FloatArray:
        return np.asarray(20.0 * np.log10(self.gain))

    @property
    def complex_response(self) -> NDArray[np.complex128]:
        return np.asarray(self.gain * np.exp(1j * np.deg2rad(self.phase_deg)))


def correlate_sine(
    u: FloatArray, y: FloatArray, omega_rad_s: float, h_s: float, k0: int
) -> tuple[complex, complex, float]:
    """First-harmonic correlations of input and output; sample ``k0`` is phase zero.

    Returns ``(U, Y, coherence)`` with ``U = s_u + j c_u`` and ``Y = s_y + j c_y``
    (the eq. 4.11 sums, times h).
    """
    k = np.arange(u.size) + k0
    wt = omega_rad_s * h_s * k
    sin, cos = np.sin(wt), np.cos(wt)
    uc, yc = u - u.mean(), y - y.mean()
    U = complex(h_s * (uc @ sin), h_s * (uc @ cos))
    Y = complex(h_s * (yc @ sin), h_s * (yc @ cos))
    T = u.size * h_s
    # y's first harmonic rebuilt: (2/T)(s sin + c cos)
    y1 = (2.0 / T) * (Y.real * sin + Y.imag * cos)
    power = float(yc @ yc)
    coherence = 1.0 - float((yc - y1) @ (yc - y1)) / power if power > 0 else 0.0
    return U, Y, coherence


def analyse_fra(
    voltage_v: ArrayLike,
    output: ArrayLike,
    segments: Sequence[SineSegment],
    h_s: float = 1e-3,
) -> FrequencyResponse:
    """Gain and phase at each sine of a sine set.

    Parameters
    ----------
    voltage_v, output : array_like, shape (n,)
        The applied sine set and the measured output, aligned sample by sample with the
        signal (sample 0 is the signal's first sample).
    segments : sequence of SineSegment
        ``SineSet.segments`` of the signal that was applied.
    h_s : float
        Sample period [s].
    """
    u, y = _pair(voltage_v, output, ("voltage_v", "output"))
    if not segments:
        raise ExperimentDataError("no sine segments given")
    omegas, G, coh = [], [], []
    for seg in segments:
        sl = seg.measure_slice
        if sl.stop > u.size:
            raise ExperimentDataError(
                f"the record ({u.size} samples) ends before the {seg.omega_rad_s:.1f} rad/s "
                f"window (sample {sl.stop})"
            )
        U, Y, c = correlate_sine(u[sl], y[sl], seg.omega_rad_s, h_s, sl.start - seg.start)
        if abs(U) == 0:
            raise ExperimentDataError(f"no input at {seg.omega_rad_s:.1f} rad/s")
        omegas.append(seg.omega_rad_s)
        G.append(Y / U)
        coh.append(c)
    Garr = np.array(G)
    return FrequencyResponse(
        omega_rad_s=np.array(omegas),
        gain=np.abs(Garr),
        phase_deg=np.rad2deg(np.unwrap(np.angle(Garr))),
        coherence=np.array(coh),
    )
