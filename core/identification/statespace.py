"""Discrete state-space models: realisation and balanced truncation (thesis eq. 4.14, §4.8).

:func:`realize` turns a transfer function in q⁻¹ into the observable canonical form.
:func:`balanced_truncation` reduces a stable discrete model by the square-root method:
the controllability and observability gramians solve the *discrete* Lyapunov equations
``P = A P Aᵀ + B Bᵀ`` and ``Q = Aᵀ Q A + Cᵀ C``; with ``P = Lc Lcᵀ`` and ``Q = Lo Loᵀ``
and the SVD ``Loᵀ Lc = U Σ Vᵀ``, the balancing transformation is ``T = Lc V Σ^{-1/2}``,
``T⁻¹ = Σ^{-1/2} Uᵀ Loᵀ``, and the states of the smallest Hankel singular values σ are
dropped. The reduced model is stable, and ``‖G − G_r‖∞ ≤ 2 Σ_{i>r} σ_i``. (python-control's
``balred`` treats discrete systems with the continuous-time equations; do not use it
here.)
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import eigh, schur, solve_discrete_lyapunov, solve_sylvester, svd
from scipy.signal import BadCoefficients, dlsim, tf2ss

from core.identification.pem import PolynomialModel

FloatArray = NDArray[np.float64]


class UnstableModelError(ValueError):
    """Balanced truncation was asked of a model with poles on or outside the unit circle."""


@dataclass(frozen=True, slots=True, eq=False)
class DiscreteStateSpace:
    """``x(k+1) = A x(k) + B u(k)``, ``y(k) = C x(k) + D u(k)`` at sample period ``h_s``.

    Shapes: A (n, n), B (n, m), C (p, n), D (p, m).
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    h_s: float

    def __post_init__(self) -> None:
        n = self.A.shape[0]
        if self.A.shape != (n, n) or self.B.shape[0] != n or self.C.shape[1] != n:
            raise ValueError(f"inconsistent shapes A{self.A.shape} B{self.B.shape} C{self.C.shape}")
        if self.D.shape != (self.C.shape[0], self.B.shape[1]):
            raise ValueError(
                f"D has shape {self.D.shape}, expected {(self.C.shape[0], self.B.shape[1])}"
            )

    @property
    def order(self) -> int:
        return int(self.A.shape[0])

    def poles(self) -> NDArray[np.complex128]:
        return np.asarray(np.linalg.eigvals(self.A))

    def is_stable(self) -> bool:
        return bool(np.all(np.abs(self.poles()) < 1.0))

    def frequency_response(self, omega_rad_s: ArrayLike) -> NDArray[np.complex128]:
        """``C (zI − A)⁻¹ B + D`` at ``z = e^{jωh}``: shape (n_freq,) for SISO, else
        (n_freq, p, m)."""
        w = np.atleast_1d(np.asarray(omega_rad_s, dtype=np.float64))
        z = np.exp(1j * w * self.h_s)
        eye = np.eye(self.order)
        out = np.empty((w.size, self.C.shape[0], self.B.shape[1]), dtype=np.complex128)
        for i0 in range(0, w.size, 512):  # batched solves, bounded memory
            zi = z[i0 : i0 + 512, None, None]
            x = np.linalg.solve(
                zi * eye - self.A, np.broadcast_to(self.B, (zi.shape[0], *self.B.shape))
            )
            out[i0 : i0 + 512] = self.C @ x + self.D
        if out.shape[1:] == (1, 1):
            return out[:, 0, 0]
        return out

    def dc_gain(self) -> FloatArray:
        """Static gain ``C (I − A)⁻¹ B + D``, shape (p, m)."""
        return np.asarray(self.C @ np.linalg.solve(np.eye(self.order) - self.A, self.B) + self.D)

    def simulate(self, u: ArrayLike, x0: ArrayLike | None = None) -> FloatArray:
        """Output for the input ``u`` (shape (N,) or (N, m)); shape (N,) for one output."""
        ua = np.asarray(u, dtype=np.float64)
        if ua.ndim == 1:
            ua = ua[:, None]
        x0a = np.zeros(self.order) if x0 is None else np.asarray(x0, dtype=np.float64)
        _, y, _ = dlsim((self.A, self.B, self.C, self.D, self.h_s), ua, x0=x0a)
        y = np.asarray(y)
        return y[:, 0] if y.shape[1] == 1 else y

    def free_response(self, n_samples: int) -> FloatArray:
        """Output rows ``C A^k`` for k < n_samples (single output), shape (n_samples, n)."""
        if self.C.shape[0] != 1:
            raise ValueError("free_response() needs a single-output model")
        rows = np.empty((n_samples, self.order))
        r = self.C[0].copy()
        for k in range(n_samples):
            rows[k] = r
            r = r @ self.A
        return rows


def realize(num: ArrayLike, den: ArrayLike, h_s: float) -> DiscreteStateSpace:
    """Observable canonical realisation of ``num(q⁻¹) / den(q⁻¹)`` (den monic after scaling).

    Parameters
    ----------
    num, den : array_like
        Coefficients in powers of q⁻¹ (``den[0] != 0``).
    h_s : float
        Sample period [s].
    """
    b = np.atleast_1d(np.asarray(num, dtype=np.float64))
    a = np.atleast_1d(np.asarray(den, dtype=np.float64))
    if a[0] == 0:
        raise ValueError("den[0] must be non-zero")
    n = max(a.size, b.size)
    a = np.pad(a, (0, n - a.size))
    b = np.pad(b, (0, n - b.size))
    # with equal lengths, the q⁻¹ coefficients are those of polynomials in z of degree n-1
    with warnings.catch_warnings():
        # tf2ss warns about the leading zeros a delay puts in the numerator
        warnings.simplefilter("ignore", BadCoefficients)
        Ac, Bc, Cc, Dc = tf2ss(b, a)
    # controllable form → observable form by duality (transpose)
    return DiscreteStateSpace(
        np.asarray(Ac.T, dtype=np.float64),
        np.asarray(Cc.T, dtype=np.float64),
        np.asarray(Bc.T, dtype=np.float64),
        np.asarray(Dc, dtype=np.float64),
        float(h_s),
    )


@dataclass(frozen=True, slots=True, eq=False)
class ReductionResult:
    """A balanced truncation.

    Attributes
    ----------
    model : the reduced (balanced) model
    hankel_singular_values : σ of the full model, descending, shape (n_full,)
    order_full : order before reduction
    error_bound : ``2 Σ`` of the discarded σ (bounds ‖G − G_r‖∞)
    """

    model: DiscreteStateSpace
    hankel_singular_values: FloatArray
    order_full: int
    error_bound: float


def _psd_factor(m: FloatArray) -> FloatArray:
    """L with L Lᵀ = m for a symmetric positive semi-definite m (eigen-factor)."""
    w, v = eigh(0.5 * (m + m.T))
    return np.asarray(v * np.sqrt(np.clip(w, 0.0, None)))


def gramians(ss: DiscreteStateSpace) -> tuple[FloatArray, FloatArray]:
    """Discrete controllability and observability gramians (P, Q)."""
    if not ss.is_stable():
        raise UnstableModelError(
            f"gramians need a stable model; largest pole magnitude {np.abs(ss.poles()).max():.4f}"
        )
    P = solve_discrete_lyapunov(ss.A, ss.B @ ss.B.T)
    Q = solve_discrete_lyapunov(ss.A.T, ss.C.T @ ss.C)
    return np.asarray(P), np.asarray(Q)


def hankel_singular_values(ss: DiscreteStateSpace) -> FloatArray:
    """Hankel singular values of a stable discrete model, descending."""
    P, Q = gramians(ss)
    s = svd(_psd_factor(Q).T @ _psd_factor(P), compute_uv=False)
    return np.asarray(s)


def balanced_truncation(ss: DiscreteStateSpace, order: int) -> ReductionResult:
    """Reduce a stable discrete model to ``order`` states by balanced truncation.

    Parameters
    ----------
    ss : DiscreteStateSpace
        Stable model.
    order : int
        States to keep, ``1 <= order <= ss.order``; it must not exceed the number of
        non-zero Hankel singular values (the minimal order).

    Raises
    ------
    UnstableModelError
        If ``ss`` has a pole on or outside the unit circle.
    """
    if not 1 <= order <= ss.order:
        raise ValueError(f"order must be in 1..{ss.order}, got {order}")
    P, Q = gramians(ss)
    Lc, Lo = _psd_factor(P), _psd_factor(Q)
    U, s, Vt = svd(Lo.T @ Lc)
    tiny = s[0] * 1e-14 if s.size else 0.0
    if s[order - 1] <= tiny:
        minimal = int(np.count_nonzero(s > tiny))
        raise ValueError(f"order={order} exceeds the model's minimal order {minimal}")
    r = order
    s_r = s[:r] ** -0.5
    T = Lc @ Vt[:r].T * s_r  # (n, r)
    Ti = (s_r[:, None]) * (U[:, :r].T @ Lo.T)  # (r, n)
    reduced = DiscreteStateSpace(Ti @ ss.A @ T, Ti @ ss.B, ss.C @ T, ss.D.copy(), ss.h_s)
    return ReductionResult(
        model=reduced,
        hankel_singular_values=s,
        order_full=ss.order,
        error_bound=float(2.0 * np.sum(s[r:])),
    )


def from_polynomial(model: PolynomialModel) -> DiscreteStateSpace:
    """State-space realisation (observable form) of a polynomial model's ``G = q^{-nk} B/(A F)``."""
    num, den = model.io_transfer()
    return realize(num, den, model.h_s)


@dataclass(frozen=True, slots=True, eq=False)
class ModalSplit:
    """A model split into the modes inside a frequency range and those above it.

    ``G = slow + fast``; both parts share the model's D in ``slow`` (``fast.D`` is 0).
    """

    slow: DiscreteStateSpace
    fast: DiscreteStateSpace | None
    omega_max_rad_s: float


def modal_split(ss: DiscreteStateSpace, omega_max_rad_s: float) -> ModalSplit:
    """Separate the modes whose frequency ``|arg p| / h`` exceeds ``omega_max_rad_s``.

    Real Schur form ordered with the slow modes first, then block-diagonalised with a
    Sylvester equation, so ``slow + fast`` equals the model exactly. Used to drop
    out-of-band, lightly damped modes (e.g. vibration harmonics that an ARMAX model's
    shared denominator picked up from the noise) before balanced truncation, where their
    near-unit-circle poles would otherwise earn large Hankel singular values.
    """
    if not omega_max_rad_s > 0:
        raise ValueError(f"omega_max_rad_s must be positive, got {omega_max_rad_s}")
    limit = omega_max_rad_s * ss.h_s

    def is_slow(re: float, im: float) -> bool:
        return bool(abs(np.arctan2(im, re)) <= limit)

    T, Z, k = schur(ss.A, output="real", sort=is_slow)
    n = ss.order
    if k == n:
        return ModalSplit(ss, None, float(omega_max_rad_s))
    if k == 0:
        raise ValueError(f"every mode of the model lies above {omega_max_rad_s} rad/s")
    T11, T12, T22 = T[:k, :k], T[:k, k:], T[k:, k:]
    X = solve_sylvester(T11, -T22, -T12)
    S = np.eye(n)
    S[:k, k:] = X
    Si = np.eye(n)
    Si[:k, k:] = -X
    Bw = Si @ Z.T @ ss.B
    Cw = ss.C @ Z @ S
    slow = DiscreteStateSpace(T11.copy(), Bw[:k], Cw[:, :k], ss.D.copy(), ss.h_s)
    fast = DiscreteStateSpace(T22.copy(), Bw[k:], Cw[:, k:], np.zeros_like(ss.D), ss.h_s)
    return ModalSplit(slow, fast, float(omega_max_rad_s))
