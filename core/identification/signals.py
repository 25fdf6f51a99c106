"""Excitation signals for identification experiments, one sample at a time.

Every signal is a :class:`Signal`: it knows its length ``n_samples``, returns the
value of sample ``k`` with ``signal(k)`` and the next sample with ``signal.next()``
(so it can run in lockstep with any driver, or inside the real-time loop), starts over
with ``reset()``, and gives the whole record at once with ``array()``. The samples are
computed once when the signal is built, so ``next()`` allocates nothing. Everything is
deterministic; the PRBS and random dither take a seed.

After its last sample a signal holds its final value (``done`` turns true), so a
driver is never left without a command.

Units: voltages in V, times in s, frequencies in rad/s; ``h_s`` is the sample period.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: taps (1-based bit positions) of maximum-length Fibonacci LFSRs, by register length
LFSR_TAPS: dict[int, tuple[int, ...]] = {
    2: (2, 1),
    3: (3, 2),
    4: (4, 3),
    5: (5, 3),
    6: (6, 5),
    7: (7, 6),
    8: (8, 6, 5, 4),
    9: (9, 5),
    10: (10, 7),
    11: (11, 9),
    12: (12, 11, 10, 4),
    13: (13, 12, 11, 8),
    14: (14, 13, 12, 2),
    15: (15, 14),
    16: (16, 15, 13, 4),
    17: (17, 14),
    18: (18, 11),
    19: (19, 18, 17, 14),
    20: (20, 17),
}

#: the -3 dB bandwidth of a PRBS's spectrum sinc²(ωT/2) is about 2.78 / T [rad/s]
PRBS_BANDWIDTH_FACTOR = 2.78


class SignalError(ValueError):
    """A signal parameter that cannot make a signal; the message names it."""


def _samples(duration_s: float, h_s: float, name: str) -> int:
    if not duration_s >= 0 or not math.isfinite(duration_s):
        raise SignalError(f"{name} must be a finite duration >= 0 s, got {duration_s}")
    return round(duration_s / h_s)


def _check_h(h_s: float) -> None:
    if not h_s > 0 or not math.isfinite(h_s):
        raise SignalError(f"h_s must be a positive sample period, got {h_s}")


class Signal:
    """A finite, precomputed excitation signal with a sample-by-sample interface.

    Parameters
    ----------
    values_v : array_like, shape (n,)
        The samples [V]; must not be empty.
    h_s : float
        Sample period [s].
    """

    def __init__(self, values_v: FloatArray | Sequence[float], h_s: float = 1e-3) -> None:
        _check_h(h_s)
        values = np.array(values_v, dtype=np.float64).ravel()
        if values.size == 0:
            raise SignalError("a signal needs at least one sample")
        if not np.all(np.isfinite(values)):
            raise SignalError("signal samples must be finite")
        values.setflags(write=False)
        self._values = values
        self.h_s = float(h_s)
        self._k = 0

    # -- the sample-by-sample interface -------------------------------------------------
    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self._values.size)

    @property
    def duration_s(self) -> float:
        """Length of the signal [s]."""
        return self.n_samples * self.h_s

    @property
    def index(self) -> int:
        """Index of the sample the next call to :meth:`next` returns."""
        return self._k

    @property
    def done(self) -> bool:
        """True once every sample has been returned by :meth:`next`."""
        return self._k >= self.n_samples

    def next(self) -> float:
        """The next sample [V]; after the end, the final value again."""
        k = self._k
        if k < self._values.size:
            self._k = k + 1
            return float(self._values[k])
        return float(self._values[-1])

    def __call__(self, k: int) -> float:
        """Sample ``k`` [V] (clamped to the first and last sample)."""
        k = min(max(int(k), 0), self._values.size - 1)
        return float(self._values[k])

    def reset(self) -> None:
        """Start again from sample 0."""
        self._k = 0

    def array(self) -> FloatArray:
        """All samples, shape (n_samples,) [V] (read-only)."""
        return self._values

    def t_s(self) -> FloatArray:
        """Sample times from 0, shape (n_samples,) [s]."""
        return np.arange(self.n_samples, dtype=np.float64) * self.h_s

    # -- composition ---------------------------------------------------------------------
    def __add__(self, other: Signal) -> Signal:
        """Sample-wise sum; the shorter signal holds its final value."""
        if not isinstance(other, Signal):
            return NotImplemented
        return add(self, other)

    def then(self, *others: Signal) -> Signal:
        """This signal followed by ``others``."""
        return concatenate([self, *others])


def add(*signals: Signal) -> Signal:
    """Sample-wise sum of signals; shorter ones hold their final value."""
    if not signals:
        raise SignalError("add() needs at least one signal")
    h = signals[0].h_s
    n = max(s.n_samples for s in signals)
    total = np.zeros(n)
    for s in signals:
        if not math.isclose(s.h_s, h):
            raise SignalError(f"sample periods differ: {s.h_s} s and {h} s")
        a = s.array()
        total[: a.size] += a
        total[a.size :] += a[-1]
    return Signal(total, h)


def concatenate(signals: Sequence[Signal]) -> Signal:
    """Signals one after another (they must share the sample period)."""
    if not signals:
        raise SignalError("concatenate() needs at least one signal")
    h = signals[0].h_s
    for s in signals:
        if not math.isclose(s.h_s, h):
            raise SignalError(f"sample periods differ: {s.h_s} s and {h} s")
    return Signal(np.concatenate([s.array() for s in signals]), h)


def constant(level_v: float, duration_s: float, h_s: float = 1e-3) -> Signal:
    """A constant level held for ``duration_s`` (at least one sample)."""
    _check_h(h_s)
    n = max(1, _samples(duration_s, h_s, "duration_s"))
    return Signal(np.full(n, float(level_v)), h_s)


def ramp(start_v: float, stop_v: float, duration_s: float, h_s: float = 1e-3) -> Signal:
    """A straight ramp from ``start_v`` to ``stop_v`` (both included) over ``duration_s``."""
    _check_h(h_s)
    n = _samples(duration_s, h_s, "duration_s")
    if n < 2:
        raise SignalError(f"duration_s={duration_s} gives fewer than two samples")
    return Signal(np.linspace(start_v, stop_v, n), h_s)


def up_down_sweep(
    low_v: float,
    high_v: float,
    rate_v_per_s: float,
    hold_s: float = 0.0,
    h_s: float = 1e-3,
) -> Signal:
    """Hold ``low_v``, ramp up to ``high_v``, hold, ramp back down to ``low_v``, hold.

    Parameters
    ----------
    low_v, high_v : float
        Turning levels [V], ``low_v < high_v``.
    rate_v_per_s : float
        Ramp slope magnitude [V/s].
    hold_s : float
        Hold time at the start, at the top and at the end [s].
    """
    if not high_v > low_v:
        raise SignalError(f"high_v={high_v} must exceed low_v={low_v}")
    if not rate_v_per_s > 0:
        raise SignalError(f"rate_v_per_s must be positive, got {rate_v_per_s}")
    _check_h(h_s)
    ramp_s = (high_v - low_v) / rate_v_per_s
    parts = []
    if hold_s > 0:
        parts.append(constant(low_v, hold_s, h_s))
    parts.append(ramp(low_v, high_v, ramp_s, h_s))
    if hold_s > 0:
        parts.append(constant(high_v, hold_s, h_s))
    parts.append(ramp(high_v, low_v, ramp_s, h_s))
    if hold_s > 0:
        parts.append(constant(low_v, hold_s, h_s))
    return concatenate(parts)


def triangle(
    center_v: float,
    amplitude_v: float,
    period_s: float,
    n_periods: int,
    h_s: float = 1e-3,
) -> Signal:
    """A triangle wave ``center ± amplitude`` starting at the centre, rising first.

    It ends back at the centre after ``n_periods`` whole periods.
    """
    if not amplitude_v > 0:
        raise SignalError(f"amplitude_v must be positive, got {amplitude_v}")
    if n_periods < 1:
        raise SignalError(f"n_periods must be >= 1, got {n_periods}")
    _check_h(h_s)
    n_period = _samples(period_s, h_s, "period_s")
    if n_period < 4:
        raise SignalError(f"period_s={period_s} is shorter than four samples")
    phase = (np.arange(n_period * n_periods + 1) / n_period) % 1.0  # cycles
    # 0→¼: up from the centre, ¼→¾: down, ¾→1: up to the centre
    wave = np.where(phase < 0.25, 4 * phase, np.where(phase < 0.75, 2 - 4 * phase, 4 * phase - 4))
    return Signal(center_v + amplitude_v * wave, h_s)


def steps(levels_v: Sequence[float], hold_s: float | Sequence[float], h_s: float = 1e-3) -> Signal:
    """A staircase: each level held for its hold time (one time for all, or one each)."""
    levels = [float(v) for v in levels_v]
    if not levels:
        raise SignalError("steps() needs at least one level")
    if isinstance(hold_s, int | float):
        holds = [float(hold_s)] * len(levels)
    else:
        holds = [float(x) for x in hold_s]
    if len(holds) != len(levels):
        raise SignalError(f"{len(holds)} hold times given for {len(levels)} levels")
    return concatenate([constant(v, t, h_s) for v, t in zip(levels, holds, strict=True)])


# --- sine sets for frequency response analysis ------------------------------------------
@dataclass(frozen=True, slots=True)
class SineSegment:
    """Where one frequency of a :class:`SineSet` lies in the record.

    Attributes
    ----------
    omega_rad_s : the frequency actually used (snapped so that ``n_periods`` whole
        periods fill exactly ``n_measure`` samples) [rad/s]
    start : index of the segment's first sample (the sine's phase origin)
    n_settle : samples before the measurement window (transients die out)
    n_measure : samples of the measurement window (whole periods)
    n_periods : whole periods in the measurement window
    amplitude_v : sine amplitude [V]
    """

    omega_rad_s: float
    start: int
    n_settle: int
    n_measure: int
    n_periods: int
    amplitude_v: float

    @property
    def measure_slice(self) -> slice:
        return slice(self.start + self.n_settle, self.start + self.n_settle + self.n_measure)


class SineSet(Signal):
    """Sines one frequency after another, with a settling time and whole periods each.

    For each requested frequency the number of measured periods is the smallest whole
    number ``>= min_periods`` that lasts at least ``min_measure_s``; the frequency is
    then snapped to ``2π·n_periods / (n_measure·h)`` so the window holds exactly whole
    periods in whole samples (the correlation of eq. 4.11 is then exact). The settling
    time is ``max(settle_s, settle_periods / f)``. Each segment starts at phase zero.

    Parameters
    ----------
    omegas_rad_s : sequence of float
        Requested frequencies [rad/s], each below the Nyquist frequency π/h.
    amplitude_v, bias_v : float or sequence of float
        Sine amplitude and offset [V] (one for all or one per frequency).
    settle_s, settle_periods : float
        Settling time before each measurement [s] / in periods (the larger wins).
    min_periods : int
        Least number of measured periods.
    min_measure_s : float
        Least measurement time per frequency [s].
    """

    def __init__(
        self,
        omegas_rad_s: Sequence[float],
        amplitude_v: float | Sequence[float],
        bias_v: float | Sequence[float] = 0.0,
        settle_s: float = 0.3,
        settle_periods: float = 2.0,
        min_periods: int = 3,
        min_measure_s: float = 0.5,
        h_s: float = 1e-3,
    ) -> None:
        _check_h(h_s)
        omegas = [float(w) for w in omegas_rad_s]
        if not omegas:
            raise SignalError("a sine set needs at least one frequency")
        amps = _per_item(amplitude_v, len(omegas), "amplitude_v")
        biases = _per_item(bias_v, len(omegas), "bias_v")
        if min_periods < 1:
            raise SignalError(f"min_periods must be >= 1, got {min_periods}")
        nyquist = math.pi / h_s
        segments: list[SineSegment] = []
        chunks: list[FloatArray] = []
        start = 0
        for w, a, b in zip(omegas, amps, biases, strict=True):
            if not 0 < w < nyquist:
                raise SignalError(f"frequency {w} rad/s is outside (0, {nyquist:.1f}) rad/s")
            if not a > 0:
                raise SignalError(f"amplitude_v must be positive, got {a}")
            period_s = 2 * math.pi / w
            n_periods = max(min_periods, math.ceil(min_measure_s / period_s))
            n_measure = max(1, round(n_periods * period_s / h_s))
            w_used = 2 * math.pi * n_periods / (n_measure * h_s)
            n_settle = math.ceil(max(settle_s, settle_periods * 2 * math.pi / w_used) / h_s)
            k = np.arange(n_settle + n_measure)
            chunks.append(b + a * np.sin(w_used * h_s * k))
            segments.append(SineSegment(w_used, start, n_settle, n_measure, n_periods, a))
            start += k.size
        super().__init__(np.concatenate(chunks), h_s)
        self.segments: tuple[SineSegment, ...] = tuple(segments)

    @property
    def omegas_rad_s(self) -> FloatArray:
        """The frequencies actually used [rad/s], shape (n_freq,)."""
        return np.array([s.omega_rad_s for s in self.segments])


def _per_item(value: float | Sequence[float], n: int, name: str) -> list[float]:
    if np.isscalar(value):
        return [float(value)] * n  # type: ignore[arg-type]
    items = [float(v) for v in value]  # type: ignore[union-attr]
    if len(items) != n:
        raise SignalError(f"{name} has {len(items)} entries for {n} frequencies")
    return items


# --- PRBS -----------------------------------------------------------------------------------
def mls(order: int, seed: int = 1) -> NDArray[np.int8]:
    """One period (2**order - 1 bits, values 0/1) of a maximum-length LFSR sequence.

    The seed picks the non-zero start state, so different seeds give shifted copies.
    """
    if order not in LFSR_TAPS:
        raise SignalError(f"LFSR order {order} not in {min(LFSR_TAPS)}..{max(LFSR_TAPS)}")
    n = (1 << order) - 1
    state = int(seed) % n + 1  # 1..n, never zero
    taps = LFSR_TAPS[order]
    out = np.empty(n, dtype=np.int8)
    for i in range(n):
        out[i] = state & 1
        fb = 0
        for t in taps:
            fb ^= (state >> (order - t)) & 1
        state = (state >> 1) | (fb << (order - 1))
    return out


def prbs_clock_samples(bandwidth_rad_s: float, h_s: float = 1e-3) -> int:
    """Clock period (in samples) of a PRBS whose -3 dB bandwidth is ``bandwidth_rad_s``.

    The PRBS spectrum with clock period T is ∝ sinc²(ωT/2), down 3 dB at ω ≈ 2.78/T; the
    clock is the longest whole number of samples that still reaches the bandwidth.
    """
    _check_h(h_s)
    if not bandwidth_rad_s > 0:
        raise SignalError(f"bandwidth_rad_s must be positive, got {bandwidth_rad_s}")
    return max(1, math.floor(PRBS_BANDWIDTH_FACTOR / (bandwidth_rad_s * h_s)))


class Prbs(Signal):
    """A band-limited pseudo-random binary signal ``bias ± amplitude``.

    A maximum-length LFSR sequence, each bit held for ``clock_samples`` samples (chosen
    from ``bandwidth_rad_s`` when not given, see :func:`prbs_clock_samples`), repeated
    to ``n_samples``. The register length is the smallest that makes one period cover
    the record (at most 20 bits), so the signal is not periodic within the record.

    Parameters
    ----------
    amplitude_v, bias_v : float
        Level ``bias ± amplitude`` [V].
    n_samples : int
        Length of the record.
    bandwidth_rad_s : float, optional
        -3 dB excitation bandwidth [rad/s]; ignored when ``clock_samples`` is given.
    clock_samples : int, optional
        Bit length in samples.
    seed : int
        Picks the LFSR start state.
    order : int, optional
        LFSR length in bits (2..20); chosen from the record length when omitted.
    """

    def __init__(
        self,
        amplitude_v: float,
        n_samples: int,
        bias_v: float = 0.0,
        bandwidth_rad_s: float | None = None,
        clock_samples: int | None = None,
        seed: int = 1,
        order: int | None = None,
        h_s: float = 1e-3,
    ) -> None:
        _check_h(h_s)
        if not amplitude_v > 0:
            raise SignalError(f"amplitude_v must be positive, got {amplitude_v}")
        if n_samples < 1:
            raise SignalError(f"n_samples must be >= 1, got {n_samples}")
        if clock_samples is None:
            if bandwidth_rad_s is None:
                raise SignalError("give bandwidth_rad_s or clock_samples")
            clock_samples = prbs_clock_samples(bandwidth_rad_s, h_s)
        if clock_samples < 1:
            raise SignalError(f"clock_samples must be >= 1, got {clock_samples}")
        n_bits = math.ceil(n_samples / clock_samples)
        if order is None:
            order = min(max(LFSR_TAPS), max(min(LFSR_TAPS), math.ceil(math.log2(n_bits + 1))))
        bits = mls(order, seed)
        reps = math.ceil(n_bits / bits.size)
        seq = np.tile(bits, reps)[:n_bits]
        chips = np.repeat(seq, clock_samples)[:n_samples].astype(np.float64)
        values = bias_v + amplitude_v * (2.0 * chips - 1.0)
        super().__init__(values, h_s)
        self.clock_samples = int(clock_samples)
        self.order = int(order)
        self.amplitude_v = float(amplitude_v)
        self.bias_v = float(bias_v)


# --- dither ------------------------------------------------------------------------------
def dither(
    amplitude_v: float,
    n_samples: int,
    frequency_hz: float | None = 100.0,
    seed: int = 0,
    h_s: float = 1e-3,
) -> Signal:
    """A zero-mean dither: a square wave at ``frequency_hz``, or uniform random noise.

    With ``frequency_hz=None`` the dither is seeded uniform noise in ±amplitude.
    """
    _check_h(h_s)
    if not amplitude_v >= 0:
        raise SignalError(f"amplitude_v must be >= 0, got {amplitude_v}")
    if n_samples < 1:
        raise SignalError(f"n_samples must be >= 1, got {n_samples}")
    if frequency_hz is None:
        rng = np.random.default_rng(seed)
        return Signal(rng.uniform(-amplitude_v, amplitude_v, n_samples), h_s)
    if not 0 < frequency_hz <= 0.5 / h_s:
        raise SignalError(f"frequency_hz={frequency_hz} must lie in (0, {0.5 / h_s}] Hz")
    t = np.arange(n_samples) * h_s
    return Signal(
        amplitude_v * np.where(np.sin(2 * np.pi * frequency_hz * t + 1e-9) >= 0, 1.0, -1.0), h_s
    )


def with_dither(
    signal: Signal,
    amplitude_v: float,
    frequency_hz: float | None = 100.0,
    seed: int = 0,
) -> Signal:
    """``signal`` with a dither of ``amplitude_v`` added to every sample."""
    return add(signal, dither(amplitude_v, signal.n_samples, frequency_hz, seed, signal.h_s))
