"""Parametric models by prediction-error minimisation (thesis eqs. 4.12–4.13).

The general polynomial model (Ljung's notation, all polynomials in the delay operator
q⁻¹, monic except B)::

    A(q) y(k) = B(q)/F(q) · u(k − n_k) + C(q)/D(q) · e(k)

gives ARX (A, B), ARMAX (A, B, C), output-error (B, F) and Box–Jenkins (B, F, C, D).
Orders follow Ljung/Matlab: ``na`` = degree of A, ``nb`` = number of B coefficients
(the first at lag ``nk``), ``nc``, ``nd``, ``nf`` = degrees of C, D, F.

The prediction error ``ε = D/C · (A y − B/F · u(·−n_k))`` and its exact gradient are
computed with :func:`scipy.signal.lfilter` (each gradient column is a delayed copy of
one of five filtered signals), and ``scipy.optimize.least_squares`` (Levenberg–Marquardt)
minimises ``Σ ε²``. Start values: linear least squares for ARX; Hannan–Rissanen (a long
ARX model's residuals as the noise regressor) for ARMAX; an instrumental-variable
estimate for OE; OE plus an ARMA fit of its residuals for BJ. A step that makes C or F
unstable is rejected; C, D and F of the start and the result are kept stable by
reflecting roots outside the unit circle (``r → 1/r̄``), which for C and D leaves the
noise spectrum's shape unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import cho_factor, cho_solve
from scipy.optimize import least_squares
from scipy.signal import freqz, lfilter

FloatArray = NDArray[np.float64]

STRUCTURES = ("arx", "armax", "oe", "bj")


class ModelOrderError(ValueError):
    """Model orders that cannot be estimated (negative, or too many for the data)."""


@dataclass(frozen=True, slots=True)
class Orders:
    """Orders of a polynomial model (see the module docstring)."""

    na: int = 0
    nb: int = 1
    nc: int = 0
    nd: int = 0
    nf: int = 0
    nk: int = 1

    def __post_init__(self) -> None:
        for name in ("na", "nb", "nc", "nd", "nf", "nk"):
            v = getattr(self, name)
            if not isinstance(v, int | np.integer) or v < 0:
                raise ModelOrderError(f"{name} must be a whole number >= 0, got {v!r}")
        if self.nb < 1:
            raise ModelOrderError(f"nb must be >= 1, got {self.nb}")

    @property
    def n_params(self) -> int:
        return self.na + self.nb + self.nc + self.nd + self.nf

    @property
    def max_lag(self) -> int:
        return max(self.na, self.nk + self.nb - 1, self.nc, self.nd, self.nf)


@dataclass(frozen=True, slots=True, eq=False)
class PolynomialModel:
    """An estimated polynomial model; arrays are coefficients in powers of q⁻¹.

    Attributes
    ----------
    structure : "arx", "armax", "oe" or "bj"
    A, C, D, F : monic polynomials, shapes (na+1,), (nc+1,), (nd+1,), (nf+1,)
    B : numerator, shape (nb,), its first coefficient at lag ``nk``
    nk : input delay [samples]
    h_s : sample period [s]
    loss : mean squared prediction error on the estimation data [output unit²]
    noise_variance : loss corrected for the degrees of freedom [output unit²]
    param_std : standard deviations of the free parameters, shape (n_params,)
    n_samples : estimation record length
    n_evaluations : residual evaluations the optimiser used (0 for linear LS)
    """

    structure: str
    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    F: FloatArray
    nk: int
    h_s: float
    loss: float
    noise_variance: float
    param_std: FloatArray = field(repr=False)
    n_samples: int
    n_evaluations: int

    @property
    def orders(self) -> Orders:
        return Orders(
            self.A.size - 1, self.B.size, self.C.size - 1, self.D.size - 1, self.F.size - 1, self.nk
        )

    def io_transfer(self) -> tuple[FloatArray, FloatArray]:
        """``G(q) = q^{-nk} B / (A F)`` as (num, den) in q⁻¹, both of equal length."""
        num = np.concatenate([np.zeros(self.nk), self.B])
        den = np.convolve(self.A, self.F)
        n = max(num.size, den.size)
        return np.pad(num, (0, n - num.size)), np.pad(den, (0, n - den.size))

    def noise_transfer(self) -> tuple[FloatArray, FloatArray]:
        """``H(q) = C / (A D)`` as (num, den) in q⁻¹, both of equal length."""
        den = np.convolve(self.A, self.D)
        n = max(self.C.size, den.size)
        return np.pad(self.C, (0, n - self.C.size)), np.pad(den, (0, n - den.size))

    def frequency_response(self, omega_rad_s: ArrayLike) -> NDArray[np.complex128]:
        """``G(e^{jωh})`` at the given frequencies [rad/s], shape like ``omega_rad_s``."""
        w = np.atleast_1d(np.asarray(omega_rad_s, dtype=np.float64))
        num, den = self.io_transfer()
        _, g = freqz(num, den, worN=w * self.h_s)
        return np.asarray(g).reshape(np.shape(omega_rad_s))

    def simulate(self, u: ArrayLike) -> FloatArray:
        """Noise-free simulated output for input ``u`` from zero initial state."""
        num, den = self.io_transfer()
        return np.asarray(lfilter(num, den, np.asarray(u, dtype=np.float64)))

    def residuals(self, y: ArrayLike, u: ArrayLike) -> FloatArray:
        """One-step prediction errors ε(k) on a record, shape (n,)."""
        ya, ua = _record(y, u)
        return _prediction_error(self.A, self._b_full(), self.C, self.D, self.F, ya, ua)[0]

    def predict(self, y: ArrayLike, u: ArrayLike) -> FloatArray:
        """One-step-ahead predictions ŷ(k|k−1), shape (n,)."""
        ya, _ = _record(y, u)
        return ya - self.residuals(y, u)

    def _b_full(self) -> FloatArray:
        return np.concatenate([np.zeros(self.nk), self.B])


# --- helpers -------------------------------------------------------------------------------
def _record(y: ArrayLike, u: ArrayLike) -> tuple[FloatArray, FloatArray]:
    ya = np.asarray(y, dtype=np.float64).ravel()
    ua = np.asarray(u, dtype=np.float64).ravel()
    if ya.size != ua.size:
        raise ValueError(f"y has {ya.size} samples but u has {ua.size}")
    if not (np.all(np.isfinite(ya)) and np.all(np.isfinite(ua))):
        raise ValueError("y and u must be finite")
    return ya, ua


def stabilize(poly: ArrayLike) -> FloatArray:
    """A monic polynomial in q⁻¹ with every root outside the unit circle reflected inside."""
    p = np.asarray(poly, dtype=np.float64)
    if p.size <= 1:
        return p.copy()
    roots = np.roots(p)
    outside = np.abs(roots) >= 1.0
    if not np.any(outside):
        return p.copy()
    roots = np.where(outside, 1.0 / np.conj(roots) * (1 - 1e-9), roots)
    return np.real(np.poly(roots))


def is_stable(poly: ArrayLike) -> bool:
    """True if all roots of the monic q⁻¹ polynomial lie strictly inside the unit circle."""
    p = np.asarray(poly, dtype=np.float64)
    return p.size <= 1 or bool(np.all(np.abs(np.roots(p)) < 1.0))


def _shifted(sig: FloatArray, lags: range, out: FloatArray, col0: int, sign: float) -> None:
    """Write ``sign·sig(k − lag)`` for each lag into consecutive columns of ``out``."""
    n = sig.size
    for j, lag in enumerate(lags):
        c = col0 + j
        out[:lag, c] = 0.0
        out[lag:, c] = sign * sig[: n - lag]


def _split(theta: FloatArray, o: Orders) -> tuple[FloatArray, ...]:
    i = 0
    a = theta[i : i + o.na]
    i += o.na
    b = theta[i : i + o.nb]
    i += o.nb
    c = theta[i : i + o.nc]
    i += o.nc
    d = theta[i : i + o.nd]
    i += o.nd
    f = theta[i : i + o.nf]
    one = np.ones(1)
    return (
        np.concatenate([one, a]),
        np.concatenate([np.zeros(o.nk), b]),
        np.concatenate([one, c]),
        np.concatenate([one, d]),
        np.concatenate([one, f]),
    )


def _prediction_error(
    A: FloatArray,
    Bf: FloatArray,
    C: FloatArray,
    D: FloatArray,
    F: FloatArray,
    y: FloatArray,
    u: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(ε, v, x): ε = D/C·v, v = A y − x, x = B/F u (B already delayed)."""
    x = lfilter(Bf, F, u) if F.size > 1 else np.convolve(u, Bf)[: u.size]
    v = (np.convolve(y, A)[: y.size] if A.size > 1 else y) - x
    eps = lfilter(D, C, v) if (C.size > 1 or D.size > 1) else v
    return np.asarray(eps), np.asarray(v), np.asarray(x)


def _jacobian(
    theta: FloatArray, o: Orders, y: FloatArray, u: FloatArray, out: FloatArray
) -> FloatArray:
    A, Bf, C, D, F = _split(theta, o)
    eps, v, x = _prediction_error(A, Bf, C, D, F, y, u)
    CF = np.convolve(C, F)
    col = 0
    if o.na:
        _shifted(np.asarray(lfilter(D, C, y)), range(1, o.na + 1), out, col, 1.0)
        col += o.na
    _shifted(np.asarray(lfilter(D, CF, u)), range(o.nk, o.nk + o.nb), out, col, -1.0)
    col += o.nb
    if o.nc:
        _shifted(np.asarray(lfilter([1.0], C, eps)), range(1, o.nc + 1), out, col, -1.0)
        col += o.nc
    if o.nd:
        _shifted(np.asarray(lfilter([1.0], C, v)), range(1, o.nd + 1), out, col, 1.0)
        col += o.nd
    if o.nf:
        _shifted(np.asarray(lfilter(D, CF, x)), range(1, o.nf + 1), out, col, 1.0)
    return out


def _solve_ls(phi: FloatArray, y: FloatArray) -> FloatArray:
    """Least-squares solution of ``phi θ ≈ y``.

    Column-scaled normal equations (one small Cholesky solve: much faster than an SVD
    for tall regressors), falling back to an SVD solve when they are ill-conditioned.
    """
    scale = np.sqrt(np.einsum("ij,ij->j", phi, phi))
    scale[scale == 0] = 1.0
    ps = phi / scale
    gram = ps.T @ ps
    if np.linalg.cond(gram) < 1e10:
        try:
            return np.asarray(cho_solve(cho_factor(gram), ps.T @ y) / scale)
        except np.linalg.LinAlgError:
            pass
    theta, *_ = np.linalg.lstsq(phi, y, rcond=None)
    return np.asarray(theta)


# --- linear start values ---------------------------------------------------------------------
def _lagged(columns: list[tuple[FloatArray, range, float]], n: int) -> FloatArray:
    m = sum(len(r) for _, r, _ in columns)
    phi = np.empty((n, m))
    col = 0
    for sig, lags, sign in columns:
        _shifted(sig, lags, phi, col, sign)
        col += len(lags)
    return phi


def _arx_theta(y: FloatArray, u: FloatArray, na: int, nb: int, nk: int) -> FloatArray:
    start = max(na, nk + nb - 1)
    phi = _lagged([(y, range(1, na + 1), -1.0), (u, range(nk, nk + nb), 1.0)], y.size)
    return _solve_ls(phi[start:], y[start:])


def _long_ar_residual(y: FloatArray, u: FloatArray | None, n_long: int, nk: int) -> FloatArray:
    """Residuals of a long ARX (or AR when u is None) model: an estimate of e(k)."""
    cols: list[tuple[FloatArray, range, float]] = [(y, range(1, n_long + 1), -1.0)]
    if u is not None:
        cols.append((u, range(nk, nk + n_long), 1.0))
    phi = _lagged(cols, y.size)
    start = n_long + nk
    theta = _solve_ls(phi[start:], y[start:])
    e = y - phi @ theta
    e[:start] = 0.0
    return np.asarray(e)


def _hannan_rissanen(
    y: FloatArray, u: FloatArray | None, na: int, nb: int, nc: int, nk: int, n_long: int
) -> FloatArray:
    """Linear regression on lagged y, u and estimated e: start values of (A, B, C)."""
    e = _long_ar_residual(y, u, n_long, nk)
    cols: list[tuple[FloatArray, range, float]] = [(y, range(1, na + 1), -1.0)]
    if u is not None:
        cols.append((u, range(nk, nk + nb), 1.0))
    cols.append((e, range(1, nc + 1), 1.0))
    phi = _lagged(cols, y.size)
    start = n_long + nk + max(na, nk + nb - 1, nc)
    return _solve_ls(phi[start:], y[start:])


def _iv_oe(
    y: FloatArray, u: FloatArray, nb: int, nf: int, nk: int
) -> tuple[FloatArray, FloatArray]:
    """Instrumental-variable start of an OE model: (F, B) with the ARX model's output as
    instruments."""
    th = _arx_theta(y, u, nf, nb, nk)
    F = stabilize(np.concatenate([[1.0], th[:nf]]))
    Bf = np.concatenate([np.zeros(nk), th[nf:]])
    x = np.asarray(lfilter(Bf, F, u))
    start = max(nf, nk + nb - 1)
    phi = _lagged([(y, range(1, nf + 1), -1.0), (u, range(nk, nk + nb), 1.0)], y.size)
    z = _lagged([(x, range(1, nf + 1), -1.0), (u, range(nk, nk + nb), 1.0)], y.size)
    try:
        th_iv = np.linalg.solve(z[start:].T @ phi[start:], z[start:].T @ y[start:])
    except np.linalg.LinAlgError:
        th_iv = th
    return stabilize(np.concatenate([[1.0], th_iv[:nf]])), np.asarray(th_iv[nf:], dtype=np.float64)


# --- the estimator ------------------------------------------------------------------------------
def _finish(
    structure: str,
    theta: FloatArray,
    o: Orders,
    y: FloatArray,
    u: FloatArray,
    h_s: float,
    n_eval: int,
) -> PolynomialModel:
    A, Bf, C, D, F = _split(theta, o)
    C, D, F = stabilize(C), stabilize(D), stabilize(F)
    eps, _, _ = _prediction_error(A, Bf, C, D, F, y, u)
    n = y.size
    loss = float(eps @ eps) / n
    dof = max(n - o.n_params, 1)
    noise_var = float(eps @ eps) / dof
    theta_s = np.concatenate([A[1:], Bf[o.nk :], C[1:], D[1:], F[1:]])
    jac = _jacobian(theta_s, o, y, u, np.empty((n, o.n_params)))
    try:
        cov = noise_var * np.linalg.inv(jac.T @ jac)
        std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    except np.linalg.LinAlgError:
        std = np.full(o.n_params, np.nan)
    return PolynomialModel(
        structure=structure,
        A=A,
        B=Bf[o.nk :].copy(),
        C=C,
        D=D,
        F=F,
        nk=o.nk,
        h_s=h_s,
        loss=loss,
        noise_variance=noise_var,
        param_std=std,
        n_samples=n,
        n_evaluations=n_eval,
    )


def _pem(
    structure: str,
    theta0: FloatArray,
    o: Orders,
    y: FloatArray,
    u: FloatArray,
    h_s: float,
    max_evaluations: int,
) -> PolynomialModel:
    n = y.size
    jac_buf = np.empty((n, o.n_params))
    scale = float(np.sqrt(np.mean(y**2))) + 1.0
    unstable = np.full(n, 1e6 * scale)

    def fun(theta: FloatArray) -> FloatArray:
        A, Bf, C, D, F = _split(theta, o)
        if not (is_stable(C) and is_stable(F)):
            return unstable
        eps = _prediction_error(A, Bf, C, D, F, y, u)[0]
        return eps if np.all(np.isfinite(eps)) else unstable

    def jac(theta: FloatArray) -> FloatArray:
        return _jacobian(theta, o, y, u, jac_buf)

    sol = least_squares(
        fun,
        theta0,
        jac=jac,
        method="lm",
        xtol=1e-10,
        ftol=1e-10,
        gtol=1e-10,
        max_nfev=max_evaluations,
    )
    return _finish(structure, sol.x, o, y, u, h_s, int(sol.nfev))


def _check(y: FloatArray, o: Orders) -> None:
    if y.size < 2 * o.n_params + o.max_lag + 10:
        raise ModelOrderError(
            f"{y.size} samples are too few for {o.n_params} parameters (need "
            f"{2 * o.n_params + o.max_lag + 10})"
        )


def arx(
    y: ArrayLike, u: ArrayLike, na: int, nb: int, nk: int = 1, h_s: float = 1e-3
) -> PolynomialModel:
    """ARX model ``A y = B u(·−nk) + e`` by linear least squares.

    Parameters
    ----------
    y, u : array_like, shape (n,)
        Output and input records (detrended).
    na, nb, nk : int
        Degree of A, number of B coefficients, delay [samples].
    h_s : float
        Sample period [s].
    """
    ya, ua = _record(y, u)
    o = Orders(na=na, nb=nb, nk=nk)
    _check(ya, o)
    return _finish("arx", _arx_theta(ya, ua, na, nb, nk), o, ya, ua, h_s, 0)


def armax(
    y: ArrayLike,
    u: ArrayLike,
    na: int,
    nb: int,
    nc: int,
    nk: int = 1,
    h_s: float = 1e-3,
    max_evaluations: int = 200,
) -> PolynomialModel:
    """ARMAX model ``A y = B u(·−nk) + C e`` (eq. 4.13) by prediction-error minimisation."""
    ya, ua = _record(y, u)
    o = Orders(na=na, nb=nb, nc=nc, nk=nk)
    _check(ya, o)
    n_long = min(max(20, 3 * (na + nc)), ya.size // 20)
    th = _hannan_rissanen(ya, ua, na, nb, nc, nk, n_long)
    c = stabilize(np.concatenate([[1.0], th[na + nb :]]))
    th = np.concatenate([th[: na + nb], c[1:]])
    return _pem("armax", th, o, ya, ua, h_s, max_evaluations)


def output_error(
    y: ArrayLike,
    u: ArrayLike,
    nb: int,
    nf: int,
    nk: int = 1,
    h_s: float = 1e-3,
    max_evaluations: int = 200,
) -> PolynomialModel:
    """Output-error model ``y = B/F u(·−nk) + e`` by prediction-error minimisation."""
    ya, ua = _record(y, u)
    o = Orders(nb=nb, nf=nf, nk=nk)
    _check(ya, o)
    F, B = _iv_oe(ya, ua, nb, nf, nk)
    return _pem("oe", np.concatenate([B, F[1:]]), o, ya, ua, h_s, max_evaluations)


def box_jenkins(
    y: ArrayLike,
    u: ArrayLike,
    nb: int,
    nc: int,
    nd: int,
    nf: int,
    nk: int = 1,
    h_s: float = 1e-3,
    max_evaluations: int = 300,
) -> PolynomialModel:
    """Box–Jenkins model ``y = B/F u(·−nk) + C/D e`` (eq. 4.12 with A = 1)."""
    ya, ua = _record(y, u)
    o = Orders(nb=nb, nc=nc, nd=nd, nf=nf, nk=nk)
    _check(ya, o)
    oe = output_error(ya, ua, nb, nf, nk, h_s, max_evaluations)
    w = ya - oe.simulate(ua)
    n_long = min(max(20, 3 * (nc + nd)), ya.size // 20)
    th = _hannan_rissanen(w, None, nd, 0, nc, 0, n_long) if (nc or nd) else np.zeros(0)
    D = stabilize(np.concatenate([[1.0], th[:nd]]))
    C = stabilize(np.concatenate([[1.0], th[nd:]]))
    theta0 = np.concatenate([oe.B, C[1:], D[1:], oe.F[1:]])
    return _pem("bj", theta0, o, ya, ua, h_s, max_evaluations)


def estimate(
    structure: str, y: ArrayLike, u: ArrayLike, orders: Orders, h_s: float = 1e-3
) -> PolynomialModel:
    """Estimate a model of the named structure with the orders that structure uses."""
    s = structure.lower()
    o = orders
    if s == "arx":
        return arx(y, u, o.na, o.nb, o.nk, h_s)
    if s == "armax":
        return armax(y, u, o.na, o.nb, o.nc, o.nk, h_s)
    if s == "oe":
        return output_error(y, u, o.nb, o.nf, o.nk, h_s)
    if s == "bj":
        return box_jenkins(y, u, o.nb, o.nc, o.nd, o.nf, o.nk, h_s)
    raise ValueError(f"unknown model structure {structure!r}; use one of {', '.join(STRUCTURES)}")
