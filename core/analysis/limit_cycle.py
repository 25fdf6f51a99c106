"""Limit cycles predicted by describing functions: G(iω) = −1/N(A) (thesis §8.2–8.3).

``G = P/(1 + P·C)`` (eq. 8.3) is the linear part seen by the dead-zone residue:
P the plant (motor voltage → plate angle, °/V), C the feedback controller in the
negative-feedback convention ``u = −C·θ`` (V/°; a controller written as
``u = K·θ`` enters as ``C = −K``). Each of P and C may be a python-control SISO
system (continuous: evaluated at s = iω; discrete with sample time h: at
z = e^{iωh}) or a callable mapping ω in rad/s (array) to complex values.

A periodic solution needs ``G(iω)·N(A) = −1`` (eq. 8.2). N is real, so ω is a
frequency where ``Im G(iω) = 0`` (found by sign changes on a frequency grid and
refined by Brent's method; for a discrete loop the Nyquist frequency π/h, where
G is real, counts too), and A solves ``N(A) = −1/Re G(iω)`` (sign changes on an
amplitude grid, refined; several A per ω when N is not monotonic).

Stability (thesis §8.2, for a stable G): an amplitude grows while −1/N(A) is
encircled by the Nyquist curve of G and shrinks otherwise. A predicted limit
cycle at A0 is therefore *stable* when −1/N(A) is encircled just below A0 and not
encircled just above it (as A increases, −1/N leaves the encircled region), and
*unstable* otherwise (tangent, "semi-stable", cases count as not stable).
"Encircled" means a nonzero winding number of the closed curve G(iω),
ω ∈ (−ω_max, ω_max) (the mirror image for negative ω), evaluated on the
frequency grid with the refined crossings inserted and at
A0·(1 ± 10⁻³).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from core.analysis.describing import DescribingFunctionError

__all__ = [
    "ClosedLoopGain",
    "LimitCycle",
    "LimitCycleAnalysis",
    "closed_loop_gain",
    "find_limit_cycles",
    "frequency_response",
]

ComplexArray = NDArray[np.complex128]
_STABILITY_STEP = 1e-3


def _is_lti(system: Any) -> bool:
    return isinstance(system, ct.LTI)


def _sample_time(system: Any) -> float | None:
    """Sample time of a discrete LTI system, None for continuous or callables."""
    if not _is_lti(system) or not ct.isdtime(system, strict=True):
        return None
    dt = system.dt
    if dt is True or not dt or dt <= 0:
        raise DescribingFunctionError(f"a discrete system needs a numeric sample time, got {dt!r}")
    return float(dt)


def _lti_stable(system: Any) -> bool:
    poles = np.asarray(system.poles())
    if _sample_time(system) is not None:
        return bool(np.all(np.abs(poles) < 1.0))
    return bool(np.all(poles.real < 0.0))


def frequency_response(system: Any, omega_rad_s: ArrayLike) -> ComplexArray:
    """Complex frequency response of a SISO system or callable.

    Parameters
    ----------
    system : control.LTI, callable or number
        SISO python-control system (continuous or discrete), a function of
        ω (rad/s, array) returning complex values of the same shape, or a
        constant gain.
    omega_rad_s : array_like, shape (n,)
        Angular frequencies, rad/s.

    Returns
    -------
    ndarray of complex, shape (n,)
    """
    omega = np.asarray(omega_rad_s, dtype=float)
    if isinstance(system, int | float | complex) and not isinstance(system, bool):
        return np.full(omega.shape, complex(system))
    if _is_lti(system):
        if system.ninputs != 1 or system.noutputs != 1:
            raise DescribingFunctionError(
                f"only SISO systems are supported, got {system.noutputs}x{system.ninputs}"
            )
        dt = _sample_time(system)
        point = np.exp(1j * omega * dt) if dt is not None else 1j * omega
        values = np.asarray(system(point), dtype=complex)
    elif callable(system):
        values = np.asarray(system(omega), dtype=complex)
    else:
        raise DescribingFunctionError(
            f"system must be a python-control LTI system or a callable, got {type(system)!r}"
        )
    return np.array(np.broadcast_to(values, omega.shape), dtype=complex)


@dataclass(frozen=True, eq=False)
class ClosedLoopGain:
    """``G = P/(1 + P·C)`` as a frequency-response callable (thesis eq. 8.3).

    Attributes
    ----------
    plant : control.LTI or callable
        P, motor voltage → plate angle, °/V.
    controller : control.LTI or callable
        C with ``u = −C·θ``, V/°.
    """

    plant: Any
    controller: Any

    def __call__(self, omega_rad_s: ArrayLike) -> ComplexArray:
        """G(iω) for ω in rad/s (array)."""
        p = frequency_response(self.plant, omega_rad_s)
        c = frequency_response(self.controller, omega_rad_s)
        return p / (1.0 + p * c)

    @property
    def nyquist_rad_s(self) -> float | None:
        """π/h for the shortest sample time among discrete parts, else None."""
        dts = [dt for dt in (_sample_time(self.plant), _sample_time(self.controller)) if dt]
        return math.pi / min(dts) if dts else None

    @property
    def system(self) -> Any:
        """G as one python-control system when P and C share a time base, else None."""
        if not (_is_lti(self.plant) and _is_lti(self.controller)):
            return None
        if _sample_time(self.plant) != _sample_time(self.controller):
            return None
        return ct.feedback(self.plant, self.controller)

    @property
    def is_stable(self) -> bool | None:
        """Whether G is stable (the encirclement rule assumes it); None if unknown."""
        sys = self.system
        return None if sys is None else _lti_stable(sys)


def closed_loop_gain(plant: Any, controller: Any) -> ClosedLoopGain:
    """The linear part ``G = P/(1 + P·C)`` seen by the dead-zone residue.

    Parameters
    ----------
    plant : control.LTI or callable
        P (°/V), SISO.
    controller : control.LTI or callable
        C (V/°) in the convention ``u = −C·θ``, SISO.

    Returns
    -------
    ClosedLoopGain
    """
    return ClosedLoopGain(plant=plant, controller=controller)


@dataclass(frozen=True)
class LimitCycle:
    """One predicted periodic solution.

    Attributes
    ----------
    amplitude_deg : float
        Amplitude A of the oscillation at the nonlinearity's input, degrees.
    frequency_rad_s : float
        Angular frequency ω, rad/s.
    stable : bool
        True for a stable limit cycle by the encirclement rule.
    loop_gain : float
        Re G(iω) at the crossing, °/V (= −1/N(A)).
    describing_gain : float
        N(A), V/°.
    """

    amplitude_deg: float
    frequency_rad_s: float
    stable: bool
    loop_gain: float
    describing_gain: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "amplitude_deg": self.amplitude_deg,
            "frequency_rad_s": self.frequency_rad_s,
            "stable": self.stable,
        }


def _finite_or_none(values: NDArray[np.float64]) -> list[float | None]:
    return [float(v) if math.isfinite(v) else None for v in values]


@dataclass(frozen=True, eq=False)
class LimitCycleAnalysis:
    """Predicted limit cycles with the curves for a Nyquist plot.

    Attributes
    ----------
    cycles : tuple of LimitCycle
        Sorted by frequency, then amplitude.
    omega_rad_s : ndarray, shape (n,)
        Frequency grid, rad/s (with the crossings inserted).
    nyquist : ndarray of complex, shape (n,)
        G(iω) on ``omega_rad_s``.
    amplitude_deg : ndarray, shape (m,)
        Amplitude grid, degrees.
    minus_inverse_n : ndarray, shape (m,)
        −1/N(A) on ``amplitude_deg`` (real; ±inf where N = 0).
    loop_stable : bool or None
        Whether G is stable (None when it cannot be told from callables).
    """

    cycles: tuple[LimitCycle, ...]
    omega_rad_s: NDArray[np.float64]
    nyquist: ComplexArray
    amplitude_deg: NDArray[np.float64]
    minus_inverse_n: NDArray[np.float64]
    loop_stable: bool | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: predictions plus plot data (non-finite values → null)."""
        return {
            "predicted": [c.to_dict() for c in self.cycles],
            "loop_stable": self.loop_stable,
            "nyquist": {
                "omega_rad_s": self.omega_rad_s.tolist(),
                "re": self.nyquist.real.tolist(),
                "im": self.nyquist.imag.tolist(),
            },
            "describing": {
                "amplitude_deg": self.amplitude_deg.tolist(),
                "minus_inverse_n": _finite_or_none(self.minus_inverse_n),
            },
        }


def _describing_gain(nonlinearity: Any) -> Callable[[NDArray[np.float64]], NDArray[np.float64]]:
    """A vectorised real N(A) from one of the accepted nonlinearity forms."""
    if hasattr(nonlinearity, "gain"):
        raw: Callable[[NDArray[np.float64]], Any] = nonlinearity.gain
    elif hasattr(nonlinearity, "describing_function"):

        def raw(amp: NDArray[np.float64]) -> Any:
            return ct.describing_function(nonlinearity, amp)

    elif callable(nonlinearity):
        raw = nonlinearity
    else:
        raise DescribingFunctionError(
            f"nonlinearity must have gain(A), describing_function(A) or be a callable N(A), "
            f"got {type(nonlinearity)!r}"
        )

    def gain(amp: NDArray[np.float64]) -> NDArray[np.float64]:
        values = np.asarray(raw(np.asarray(amp, dtype=float)), dtype=complex)
        values = np.broadcast_to(values, np.shape(amp))
        if np.any(np.abs(values.imag) > 1e-9 * np.maximum(1.0, np.abs(values.real))):
            raise DescribingFunctionError(
                "only real describing functions (static, single-valued nonlinearities) "
                "are supported"
            )
        return np.asarray(values.real, dtype=float)

    return gain


def _default_omega(loop_gain: Any) -> NDArray[np.float64]:
    nyquist = loop_gain.nyquist_rad_s if isinstance(loop_gain, ClosedLoopGain) else None
    if nyquist is None and _is_lti(loop_gain):
        dt = _sample_time(loop_gain)
        nyquist = math.pi / dt if dt else None
    if nyquist is not None:
        return np.logspace(math.log10(nyquist) - 5.0, math.log10(nyquist), 6000)
    system = loop_gain.system if isinstance(loop_gain, ClosedLoopGain) else loop_gain
    if not _is_lti(system):
        raise DescribingFunctionError(
            "omega_rad_s is needed when the loop is given as callables only"
        )
    roots = np.concatenate([np.asarray(system.poles()), np.asarray(system.zeros())])
    mags = np.abs(roots[np.abs(roots) > 1e-12])
    lo, hi = (float(mags.min()), float(mags.max())) if mags.size else (1.0, 1.0)
    return np.logspace(math.log10(lo) - 2.0, math.log10(hi) + 2.0, 6000)


def _winding_number(half_curve: ComplexArray, point: float) -> int:
    """Winding number around a real point of the curve closed by its mirror image."""
    closed = np.concatenate([np.conj(half_curve[::-1]), half_curve])
    angle = np.angle(closed - point)
    step = np.diff(np.concatenate([angle, angle[:1]]))
    step = (step + np.pi) % (2.0 * np.pi) - np.pi
    return round(float(np.sum(step)) / (2.0 * np.pi))


def _amplitude_roots(
    gain: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    amplitudes: NDArray[np.float64],
    target: float,
) -> list[float]:
    residual = gain(amplitudes) - target
    roots = [float(a) for a, r in zip(amplitudes, residual, strict=True) if r == 0.0]

    def f(a: float) -> float:
        return float(gain(np.array([a]))[0] - target)

    for i in np.flatnonzero(np.sign(residual[:-1]) * np.sign(residual[1:]) < 0):
        roots.append(float(brentq(f, amplitudes[i], amplitudes[i + 1], xtol=1e-14, rtol=1e-12)))
    return sorted(roots)


def find_limit_cycles(
    loop_gain: Any,
    nonlinearity: Any,
    *,
    omega_rad_s: ArrayLike | None = None,
    amplitude_deg: ArrayLike | None = None,
) -> LimitCycleAnalysis:
    """Intersections of G(iω) with −1/N(A), with amplitude, frequency, stability.

    Parameters
    ----------
    loop_gain : ClosedLoopGain, control.LTI or callable
        G (°/V); a callable maps ω (rad/s, array) to complex values.
    nonlinearity : object
        Something with a vectorised ``gain(A)`` (the classes of
        :mod:`core.analysis.describing`), a python-control
        ``DescribingFunctionNonlinearity``, or a callable N(A) (array → array).
        N must be real.
    omega_rad_s : array_like, optional
        Increasing frequency grid, rad/s. Default: 6000 log-spaced points over
        five decades up to π/h for a discrete loop, or two decades beyond the
        poles and zeros of a continuous one.
    amplitude_deg : array_like, optional
        Increasing amplitude grid, degrees, where A is searched. Default: 3001
        log-spaced points over three decades either side of the nonlinearity's
        ``amplitude_scale_deg`` (1° if it has none).

    Returns
    -------
    LimitCycleAnalysis
    """
    gain = _describing_gain(nonlinearity)
    omega = _default_omega(loop_gain) if omega_rad_s is None else np.asarray(omega_rad_s, float)
    if omega.ndim != 1 or omega.size < 3 or np.any(np.diff(omega) <= 0) or omega[0] <= 0:
        raise DescribingFunctionError("omega_rad_s must be ≥ 3 increasing positive frequencies")
    if amplitude_deg is None:
        scale = float(getattr(nonlinearity, "amplitude_scale_deg", 1.0))
        amps = np.logspace(math.log10(scale) - 3.0, math.log10(scale) + 3.0, 3001)
    else:
        amps = np.asarray(amplitude_deg, dtype=float)
        if amps.ndim != 1 or amps.size < 2 or np.any(np.diff(amps) <= 0) or amps[0] <= 0:
            raise DescribingFunctionError("amplitude_deg must be ≥ 2 increasing positive values")

    def response(w: NDArray[np.float64]) -> ComplexArray:
        if isinstance(loop_gain, ClosedLoopGain):
            return loop_gain(w)
        return frequency_response(loop_gain, w)

    g = response(omega)
    nyquist = loop_gain.nyquist_rad_s if isinstance(loop_gain, ClosedLoopGain) else None
    if nyquist is None and _is_lti(loop_gain) and _sample_time(loop_gain):
        nyquist = math.pi / float(_sample_time(loop_gain))  # type: ignore[arg-type]

    def imag_at(w: float) -> float:
        return float(response(np.array([w]))[0].imag)

    crossings: list[float] = []
    im = g.imag
    for i in np.flatnonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0):
        w = float(brentq(imag_at, omega[i], omega[i + 1], xtol=1e-12, rtol=1e-13))
        value = response(np.array([w]))[0]
        # a sign change through a pole (|G| jumps) is no crossing
        if abs(value.imag) <= 1e-6 * max(abs(value), 1e-300):
            crossings.append(w)
    if nyquist is not None and math.isclose(omega[-1], nyquist, rel_tol=1e-9):
        crossings.append(float(omega[-1]))

    grid = np.unique(np.concatenate([omega, crossings]))
    curve = response(grid)
    cycles: list[LimitCycle] = []
    for w in crossings:
        re_g = float(response(np.array([w]))[0].real)
        if re_g == 0.0:
            continue
        for amp in _amplitude_roots(gain, amps, -1.0 / re_g):
            below, above = gain(
                np.array([amp * (1 - _STABILITY_STEP), amp * (1 + _STABILITY_STEP)])
            )
            enc_below = _winding_number(curve, -1.0 / below) != 0 if below != 0 else False
            enc_above = _winding_number(curve, -1.0 / above) != 0 if above != 0 else False
            cycles.append(
                LimitCycle(
                    amplitude_deg=amp,
                    frequency_rad_s=w,
                    stable=bool(enc_below and not enc_above),
                    loop_gain=re_g,
                    describing_gain=float(gain(np.array([amp]))[0]),
                )
            )
    cycles.sort(key=lambda c: (c.frequency_rad_s, c.amplitude_deg))
    n_values = gain(amps)
    with np.errstate(divide="ignore"):
        minus_inverse = np.where(
            n_values != 0, -1.0 / np.where(n_values != 0, n_values, 1.0), -np.inf
        )
    loop_stable = loop_gain.is_stable if isinstance(loop_gain, ClosedLoopGain) else None
    if loop_stable is None and _is_lti(loop_gain):
        loop_stable = _lti_stable(loop_gain)
    return LimitCycleAnalysis(
        cycles=tuple(cycles),
        omega_rad_s=grid,
        nyquist=curve,
        amplitude_deg=amps,
        minus_inverse_n=np.asarray(minus_inverse, dtype=float),
        loop_stable=loop_stable,
    )
