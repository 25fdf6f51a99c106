"""Describing functions of dead-zone compensation with an offset (thesis §8.3–8.4, App. B).

The loop of thesis Fig. 32: the plant P (motor voltage → plate angle) driven by the
linear controller's voltage plus a static nonlinearity, the sum of the spring
torque (as the voltage that balances it: −b_u above the true limp-home position
θp, −b_l below) and the compensation (b_u above the *estimated* position θ̂p, b_l
below). Where estimate and truth agree the two cancel; the offset
``OF = θ̂p − θp`` leaves a residue. In the describing-function form
``y = −G·NL(y)`` (eq. 8.2, G from eq. 8.3) the nonlinearity is the negated
residue, ``NL = −(spring + compensation)``, a function of ``x = θ − θ_centre``
(degrees) giving volts; N(A) is in V/°.

Conventions (thesis): ``c = b_l − b_u`` (< 0 for real edges b_l < 0 < b_u); the
sinusoid ``x = A sin φ`` is centred at the true dead-zone position θp
(``centre="true"``); N(A) = b1/A with b1 the first sine coefficient of
NL(A sin φ). NL is static and single-valued, so a1 = 0 and N is real. (The thesis
calls the offset nonlinearity "odd"; with an offset it is not: it is a one-sided
pulse with a mean value, which the describing function ignores. a1 = 0 holds
because it has no memory, not because it is odd.)

Hard compensation (thesis eq. 8.7; Appendix B §14.1)
    NL = −c·sign(OF) on the open interval between 0 and OF, 0 elsewhere, and
    ``φF = arcsin(min(1, |OF|/A))``:

    * A ≤ |OF| (the half-wave on the pulse side lies wholly inside the pulse):
      ``N = −2c/(πA)``;
    * A > |OF|: ``N = −2c/(πA)·(1 − cos φF)``.

    Both regions are ``N = −2c/(πA)·(1 − cos φF)``, continuous at A = |OF|
    (φF = π/2). Appendix B labels *both* regions "A ≥ |θ̂p − θp|"; the first
    (output −c over the whole half-period) is evidently A ≤ |OF|. N > 0 and
    decreases monotonically from ∞ to 0, so −1/N(A) runs along the negative real
    axis from 0 to −∞ as A grows (thesis Fig. 34).

    ``centre="estimate"`` centres the sinusoid at θ̂p instead (the plate
    oscillating about a reference at the estimated position): the pulse moves to
    the other side of the centre and N changes sign, ``N_estimate = −N_true``, so
    −1/N lies on the positive real axis. The thesis treats only the true centre.

Soft compensation (thesis §8.4; Appendix B §14.2)
    The compensation interpolates linearly from b_l at F_l to b_u at F_u with
    slope ``k = (b_u − b_l)/(F_u − F_l)`` V/°. With band edges relative to θp,
    ``l = F_l − θp < 0 < u = F_u − θp`` (the offset is smaller than the
    interpolation band, the case the thesis treats), the residue is a sawtooth:
    ``NL = −k(x − l)`` on (l, 0), ``NL = −k(x − u)`` on (0, u), 0 elsewhere (a
    restoring jump of ``−c`` at x = 0 and a destabilising slope −k inside the
    band). With ``φe = arcsin(min(1, e/A))`` for e ∈ {|l|, u} and
    ``a = min(|l|, u)``, ``b = max(|l|, u)``, the first Fourier coefficient gives

    * A ≤ a: ``N = −2c/(πA) − k``;
    * a < A ≤ b: ``N = −2c/(πA) − k/2 − (k/π)·φa − (k/2π)·sin 2φa``;
    * A > b: ``N = −2c/(πA) − (k/π)(φa + φb) − (k/2π)(sin 2φa + sin 2φb)``;

    one formula, ``N = −2c/(πA) − (k/π)(φa + φb) − (k/2π)(sin 2φa + sin 2φb)``,
    as φe saturates at π/2 when A ≤ e. It is continuous, symmetric in |l| and u
    (so the same for either sign of the offset, as the thesis says), positive
    (x·NL(x) ≥ 0) and → 0 like A⁻³.

    The thesis' Appendix B has slips here (verified numerically in the tests):
    in the middle region the ramp acts for −φl < φ < π + φl (written
    π − φl), and its result ``−2c/(πA) − (k/2)φl + (k/2π) sin 2φl`` is not
    continuous with the first region at A = |l|; in the outer region the printed
    N lacks the 1/A on the c-term and has the wrong signs on the φ and sin 2φ
    terms plus a spurious ``F_l·(cos φu − cos φl)`` term.

The classes subclass python-control's ``DescribingFunctionNonlinearity``:
calling an instance evaluates the static map NL(x) (so
``control.describing_function(nl, A, try_method=False)`` computes N numerically),
and ``describing_function(A)`` returns the closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "DescribingFunctionError",
    "HardCompensationOffset",
    "SoftCompensationOffset",
]


class DescribingFunctionError(ValueError):
    """Bad parameters for a describing function or a limit-cycle analysis."""


def _check_edges(b_l_v: float, b_u_v: float) -> None:
    if not (math.isfinite(b_l_v) and math.isfinite(b_u_v)):
        raise DescribingFunctionError(f"dead-zone edges must be finite, got {b_l_v!r}, {b_u_v!r}")
    if not b_l_v < b_u_v:
        raise DescribingFunctionError(
            f"the closing edge b_l_v must lie below the opening edge b_u_v, "
            f"got b_l_v={b_l_v!r}, b_u_v={b_u_v!r}"
        )


def _amplitudes(amplitude_deg: ArrayLike) -> NDArray[np.float64]:
    amp = np.asarray(amplitude_deg, dtype=float)
    if not np.all(np.isfinite(amp)) or np.any(amp <= 0):
        raise DescribingFunctionError(
            f"amplitude_deg must be positive and finite, got {np.ravel(amp)[:5]!r}"
        )
    return amp


def _phase(edge_deg: float, amp: NDArray[np.float64]) -> NDArray[np.float64]:
    """arcsin(min(1, edge/A)): the phase at which A·sin φ reaches the edge."""
    return np.arcsin(np.minimum(1.0, edge_deg / amp))


@dataclass(frozen=True, eq=True)
class HardCompensationOffset(ct.DescribingFunctionNonlinearity):  # type: ignore[misc]
    """Residue of hard dead-zone compensation with an offset (thesis eq. 8.7).

    Parameters
    ----------
    b_l_v, b_u_v : float
        Dead-zone edges, V (closing b_l < opening b_u; nominal -1.20, +1.05).
    offset_deg : float
        ``θ̂p − θp``: estimated minus true dead-zone position, degrees, nonzero.
    centre : {"true", "estimate"}
        Where the sinusoid is centred: at θp (thesis) or at θ̂p.
    """

    b_l_v: float
    b_u_v: float
    offset_deg: float
    centre: Literal["true", "estimate"] = "true"

    def __post_init__(self) -> None:
        _check_edges(self.b_l_v, self.b_u_v)
        if not math.isfinite(self.offset_deg) or self.offset_deg == 0:
            raise DescribingFunctionError(
                f"offset_deg must be finite and nonzero (zero offset leaves no "
                f"nonlinearity), got {self.offset_deg!r}"
            )
        if self.centre not in ("true", "estimate"):
            raise DescribingFunctionError(
                f"centre must be 'true' or 'estimate', got {self.centre!r}"
            )

    @property
    def c_v(self) -> float:
        """``c = b_l − b_u``, V (the thesis' constant; negative)."""
        return self.b_l_v - self.b_u_v

    @property
    def amplitude_scale_deg(self) -> float:
        """|offset|, degrees: where N(A) changes region."""
        return abs(self.offset_deg)

    def _pulse(self) -> tuple[float, float, float]:
        """(lower end, upper end, value) of the pulse in x = θ − θ_centre."""
        of = self.offset_deg
        value = -self.c_v * math.copysign(1.0, of)
        lo, hi = (0.0, of) if of > 0 else (of, 0.0)
        if self.centre == "estimate":
            lo, hi = -hi, -lo
        return lo, hi, value

    def __call__(self, x_deg: float) -> float:
        """NL(x) in V for x = θ − θ_centre in degrees (describing-function sign)."""
        lo, hi, value = self._pulse()
        return value if lo < x_deg < hi else 0.0

    def output_v(self, x_deg: ArrayLike) -> NDArray[np.float64]:
        """Vectorised NL(x), V, for an array of x in degrees."""
        x = np.asarray(x_deg, dtype=float)
        lo, hi, value = self._pulse()
        return np.where((x > lo) & (x < hi), value, 0.0)

    def gain(self, amplitude_deg: ArrayLike) -> NDArray[np.float64]:
        """Closed-form N(A), V/°, for amplitudes A > 0 in degrees (any shape)."""
        amp = _amplitudes(amplitude_deg)
        phi_f = _phase(abs(self.offset_deg), amp)
        n_true = -2.0 * self.c_v / (math.pi * amp) * (1.0 - np.cos(phi_f))
        return n_true if self.centre == "true" else -n_true

    def describing_function(self, A: float) -> complex:
        """N(A) for python-control (scalar amplitude in degrees)."""
        return complex(self.gain(A))

    def _isstatic(self) -> bool:
        return True


@dataclass(frozen=True, eq=True)
class SoftCompensationOffset(ct.DescribingFunctionNonlinearity):  # type: ignore[misc]
    """Residue of soft (interpolated) dead-zone compensation with an offset.

    Parameters
    ----------
    b_l_v, b_u_v : float
        Dead-zone edges, V (closing b_l < opening b_u).
    band_low_deg, band_high_deg : float
        The interpolation band's edges F_l, F_u relative to the *true* dead-zone
        position, degrees: ``band_low_deg < 0 < band_high_deg`` (the true
        position lies inside the band, i.e. the offset is smaller than the
        band, the case the thesis treats).
    """

    b_l_v: float
    b_u_v: float
    band_low_deg: float
    band_high_deg: float

    def __post_init__(self) -> None:
        _check_edges(self.b_l_v, self.b_u_v)
        lo, hi = self.band_low_deg, self.band_high_deg
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < 0.0 < hi):
            raise DescribingFunctionError(
                f"the true dead-zone position must lie inside the interpolation band: "
                f"need band_low_deg < 0 < band_high_deg, got {lo!r}, {hi!r}"
            )

    @classmethod
    def from_offset(
        cls, b_l_v: float, b_u_v: float, offset_deg: float, half_width_deg: float
    ) -> SoftCompensationOffset:
        """A band of half-width ``half_width_deg`` centred on the estimate.

        ``offset_deg = θ̂p − θp``; needs ``|offset_deg| < half_width_deg``.
        """
        if not (math.isfinite(half_width_deg) and half_width_deg > 0):
            raise DescribingFunctionError(
                f"half_width_deg must be positive, got {half_width_deg!r}"
            )
        if not abs(offset_deg) < half_width_deg:
            raise DescribingFunctionError(
                f"offset_deg {offset_deg!r} must be smaller than the band half-width "
                f"{half_width_deg!r} (a larger offset makes soft compensation worse than hard)"
            )
        return cls(b_l_v, b_u_v, offset_deg - half_width_deg, offset_deg + half_width_deg)

    @property
    def c_v(self) -> float:
        """``c = b_l − b_u``, V."""
        return self.b_l_v - self.b_u_v

    @property
    def slope_v_per_deg(self) -> float:
        """Interpolation slope ``k = (b_u − b_l)/(F_u − F_l)``, V/°."""
        return (self.b_u_v - self.b_l_v) / (self.band_high_deg - self.band_low_deg)

    @property
    def amplitude_scale_deg(self) -> float:
        """Half the band width, degrees."""
        return 0.5 * (self.band_high_deg - self.band_low_deg)

    def __call__(self, x_deg: float) -> float:
        """NL(x) in V for x = θ − θp in degrees (describing-function sign)."""
        k = self.slope_v_per_deg
        if self.band_low_deg < x_deg < 0.0:
            return -k * (x_deg - self.band_low_deg)
        if 0.0 < x_deg < self.band_high_deg:
            return -k * (x_deg - self.band_high_deg)
        return 0.0

    def output_v(self, x_deg: ArrayLike) -> NDArray[np.float64]:
        """Vectorised NL(x), V, for an array of x in degrees."""
        x = np.asarray(x_deg, dtype=float)
        k = self.slope_v_per_deg
        lower = (x > self.band_low_deg) & (x < 0.0)
        upper = (x > 0.0) & (x < self.band_high_deg)
        return np.where(
            lower, -k * (x - self.band_low_deg), np.where(upper, -k * (x - self.band_high_deg), 0.0)
        )

    def gain(self, amplitude_deg: ArrayLike) -> NDArray[np.float64]:
        """Closed-form N(A), V/°, for amplitudes A > 0 in degrees (any shape)."""
        amp = _amplitudes(amplitude_deg)
        k = self.slope_v_per_deg
        phi_l = _phase(-self.band_low_deg, amp)
        phi_u = _phase(self.band_high_deg, amp)
        return (
            -2.0 * self.c_v / (math.pi * amp)
            - k / math.pi * (phi_l + phi_u)
            - k / (2.0 * math.pi) * (np.sin(2.0 * phi_l) + np.sin(2.0 * phi_u))
        )

    def describing_function(self, A: float) -> complex:
        """N(A) for python-control (scalar amplitude in degrees)."""
        return complex(self.gain(A))

    def _isstatic(self) -> bool:
        return True
