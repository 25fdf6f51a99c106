"""Data preparation for estimation: detrending and the estimation/validation split."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True, eq=False)
class Detrended:
    """A detrended record and the trend that was removed (``x = values + trend``)."""

    values: FloatArray
    trend: FloatArray
    offset: float
    slope_per_sample: float


def detrend(x: ArrayLike, kind: str = "constant") -> Detrended:
    """Remove the mean (``kind="constant"``) or the least-squares line (``"linear"``)."""
    a = np.asarray(x, dtype=np.float64).ravel()
    if a.size == 0:
        raise ValueError("cannot detrend an empty record")
    if kind == "constant":
        off, slope = float(a.mean()), 0.0
    elif kind == "linear":
        if a.size < 2:
            raise ValueError("linear detrending needs at least two samples")
        slope, off = (float(c) for c in np.polyfit(np.arange(a.size), a, 1))
    else:
        raise ValueError(f"kind must be 'constant' or 'linear', got {kind!r}")
    trend = off + slope * np.arange(a.size, dtype=np.float64)
    return Detrended(a - trend, trend, off, slope)


@dataclass(frozen=True, slots=True, eq=False)
class Split:
    """Estimation and validation parts of one (y, u) record."""

    y_est: FloatArray
    u_est: FloatArray
    y_val: FloatArray
    u_val: FloatArray


def split(y: ArrayLike, u: ArrayLike, estimation_fraction: float = 0.5) -> Split:
    """First ``estimation_fraction`` of the record for estimation, the rest for validation."""
    ya = np.asarray(y, dtype=np.float64).ravel()
    ua = np.asarray(u, dtype=np.float64).ravel()
    if ya.size != ua.size:
        raise ValueError(f"y has {ya.size} samples but u has {ua.size}")
    if not 0 < estimation_fraction < 1:
        raise ValueError(f"estimation_fraction must be in (0, 1), got {estimation_fraction}")
    k = round(ya.size * estimation_fraction)
    if k < 1 or k >= ya.size:
        raise ValueError(f"a record of {ya.size} samples is too short to split")
    return Split(ya[:k], ua[:k], ya[k:], ua[k:])


def notch(x: ArrayLike, frequency_hz: float, h_s: float = 1e-3, quality: float = 5.0) -> FloatArray:
    """Remove one frequency with a causal second-order IIR notch (scipy ``iirnotch``).

    Applied to both the input and the output of a record it leaves their linear relation
    unchanged while removing a sinusoidal disturbance (e.g. engine vibration) from the
    output. The record's first value is subtracted before filtering and added back, so
    the start transient is small.
    """
    from scipy.signal import iirnotch, lfilter

    a = np.asarray(x, dtype=np.float64).ravel()
    nyquist_hz = 0.5 / h_s
    if not 0 < frequency_hz < nyquist_hz:
        raise ValueError(f"frequency_hz={frequency_hz} must lie in (0, {nyquist_hz}) Hz")
    if not quality > 0:
        raise ValueError(f"quality must be positive, got {quality}")
    b, den = iirnotch(frequency_hz, quality, fs=1.0 / h_s)
    return np.asarray(lfilter(b, den, a - a[0]) + a[0])
