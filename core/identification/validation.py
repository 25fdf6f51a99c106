"""Model validation (thesis §4.9): simulation fit, residual tests, Bode against FRA, orders.

* :func:`simulation_fit` — the NRMSE fit of Matlab's ``compare``:
  ``100 (1 − ‖y − ŷ‖ / ‖y − mean y‖)`` with ``ŷ`` the model simulated on fresh data
  (optionally from the least-squares initial state).
* :func:`residual_tests` — normalised residual autocorrelation (lags 1..M) and
  input–residual cross-correlation (lags −M..M) against the 99 % bound ``±2.58/√N``.
  A test passes when no more lags than ``max_outside`` lie outside (at 99 %, about one
  in a hundred lags of a white residual does).
* :func:`compare_to_fra` — largest gain [dB] and phase [deg] deviation of a model from
  measured frequency response points in a frequency range.
* :func:`order_comparison` — estimation and validation loss against model order.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from core.identification.fra import FrequencyResponse
from core.identification.pem import PolynomialModel
from core.identification.statespace import DiscreteStateSpace

FloatArray = NDArray[np.float64]

#: two-sided 99 % quantile of the standard normal distribution
Z99 = 2.576


@dataclass(frozen=True, slots=True)
class FitResult:
    """Simulation fit of a model on a record.

    Attributes
    ----------
    fit_pct : NRMSE fit [%] (100 is perfect; can be negative)
    rms_error : RMS simulation error [output unit]
    """

    fit_pct: float
    rms_error: float


def nrmse_fit(y: ArrayLike, y_model: ArrayLike) -> float:
    """``100 (1 − ‖y − ŷ‖ / ‖y − mean y‖)`` [%]."""
    ya = np.asarray(y, dtype=np.float64).ravel()
    ym = np.asarray(y_model, dtype=np.float64).ravel()
    if ya.size != ym.size:
        raise ValueError(f"y has {ya.size} samples but y_model has {ym.size}")
    spread = float(np.linalg.norm(ya - ya.mean()))
    if spread == 0:
        raise ValueError("y is constant: the fit is undefined")
    return 100.0 * (1.0 - float(np.linalg.norm(ya - ym)) / spread)


def simulate_model(
    model: DiscreteStateSpace | PolynomialModel,
    u: ArrayLike,
    y: ArrayLike | None = None,
    estimate_initial_state: bool = True,
) -> FloatArray:
    """Simulated output; with ``y`` given, from the initial state that best fits ``y``."""
    ss = _as_ss(model)
    ua = np.asarray(u, dtype=np.float64).ravel()
    y0 = ss.simulate(ua)
    if y is None or not estimate_initial_state:
        return np.asarray(y0)
    ya = np.asarray(y, dtype=np.float64).ravel()
    obs = ss.free_response(ua.size)
    x0, *_ = np.linalg.lstsq(obs, ya - y0, rcond=None)
    return np.asarray(y0 + obs @ x0)


def simulation_fit(
    model: DiscreteStateSpace | PolynomialModel,
    y: ArrayLike,
    u: ArrayLike,
    estimate_initial_state: bool = True,
) -> FitResult:
    """Fit of the model's simulated output to ``y`` on (fresh, detrended) data."""
    ya = np.asarray(y, dtype=np.float64).ravel()
    ym = simulate_model(model, u, ya, estimate_initial_state)
    return FitResult(nrmse_fit(ya, ym), float(np.sqrt(np.mean((ya - ym) ** 2))))


def _as_ss(model: DiscreteStateSpace | PolynomialModel) -> DiscreteStateSpace:
    if isinstance(model, DiscreteStateSpace):
        return model
    from core.identification.statespace import from_polynomial

    return from_polynomial(model)


# --- residual analysis ------------------------------------------------------------------
@dataclass(frozen=True, slots=True, eq=False)
class ResidualTests:
    """Residual auto- and cross-correlation with their 99 % bound.

    Attributes
    ----------
    lags_acf : 1..M, shape (M,)
    acf : normalised residual autocorrelation at those lags, shape (M,)
    lags_ccf : −M..M, shape (2M+1,)
    ccf : normalised correlation of u(k) with ε(k+τ), shape (2M+1,)
    bound : 2.58/√N
    acf_outside, ccf_outside : number of lags outside the bound
    acf_ok, ccf_ok : at most ``max_outside`` lags outside
    """

    lags_acf: NDArray[np.int64]
    acf: FloatArray
    lags_ccf: NDArray[np.int64]
    ccf: FloatArray
    bound: float
    acf_outside: int
    ccf_outside: int
    acf_ok: bool
    ccf_ok: bool


def _xcorr(a: FloatArray, b: FloatArray, lags: NDArray[np.int64]) -> FloatArray:
    """Σ a(k) b(k+τ) / sqrt(Σa² Σb²) for each lag τ."""
    n = a.size
    norm = float(np.sqrt((a @ a) * (b @ b)))
    out = np.empty(lags.size)
    for i, tau in enumerate(lags):
        t = int(tau)
        out[i] = (a[: n - t] @ b[t:]) if t >= 0 else (a[-t:] @ b[: n + t])
    return out / norm if norm > 0 else out * 0.0


def residual_tests(
    residuals: ArrayLike, u: ArrayLike, max_lag: int = 25, max_outside: int = 1
) -> ResidualTests:
    """Whiteness of the residuals and their independence of the input (99 % bounds).

    Parameters
    ----------
    residuals, u : array_like, shape (N,)
        Prediction errors of the model on (validation) data and the input.
    max_lag : int
        M, the largest lag tested.
    max_outside : int
        Lags allowed outside the bound for a test to pass.
    """
    e = np.asarray(residuals, dtype=np.float64).ravel()
    ua = np.asarray(u, dtype=np.float64).ravel()
    if e.size != ua.size:
        raise ValueError(f"residuals have {e.size} samples but u has {ua.size}")
    if not 1 <= max_lag < e.size // 2:
        raise ValueError(f"max_lag must be in 1..{e.size // 2 - 1}, got {max_lag}")
    e = e - e.mean()
    uc = ua - ua.mean()
    lags_a = np.arange(1, max_lag + 1)
    lags_c = np.arange(-max_lag, max_lag + 1)
    acf = _xcorr(e, e, lags_a)
    ccf = _xcorr(uc, e, lags_c)
    bound = Z99 / float(np.sqrt(e.size))
    na, nc = int(np.sum(np.abs(acf) > bound)), int(np.sum(np.abs(ccf) > bound))
    return ResidualTests(
        lags_acf=lags_a,
        acf=acf,
        lags_ccf=lags_c,
        ccf=ccf,
        bound=bound,
        acf_outside=na,
        ccf_outside=nc,
        acf_ok=na <= max_outside,
        ccf_ok=nc <= max_outside,
    )


# --- frequency-domain comparison -----------------------------------------------------------
@dataclass(frozen=True, slots=True)
class FrequencyDeviation:
    """Largest deviation of a model from reference points in a frequency range.

    Attributes
    ----------
    max_db : max |20 log10 |G_model / G_ref|| [dB]
    max_deg : max |arg(G_model / G_ref)| (wrapped to ±180) [deg]
    omega_lo_rad_s, omega_hi_rad_s : the range compared [rad/s]
    n_points : reference points inside the range
    """

    max_db: float
    max_deg: float
    omega_lo_rad_s: float
    omega_hi_rad_s: float
    n_points: int


def frequency_deviation(
    g_model: ArrayLike,
    g_ref: ArrayLike,
    omega_rad_s: ArrayLike,
    omega_lo_rad_s: float = 0.0,
    omega_hi_rad_s: float = np.inf,
) -> FrequencyDeviation:
    """Largest dB and degree deviation of complex responses ``g_model`` from ``g_ref``."""
    w = np.asarray(omega_rad_s, dtype=np.float64).ravel()
    gm = np.asarray(g_model, dtype=np.complex128).ravel()
    gr = np.asarray(g_ref, dtype=np.complex128).ravel()
    if not gm.size == gr.size == w.size:
        raise ValueError("g_model, g_ref and omega_rad_s must have the same length")
    sel = (w >= omega_lo_rad_s) & (w <= omega_hi_rad_s)
    if not np.any(sel):
        raise ValueError(f"no frequency in [{omega_lo_rad_s}, {omega_hi_rad_s}] rad/s")
    ratio = gm[sel] / gr[sel]
    return FrequencyDeviation(
        max_db=float(np.max(np.abs(20 * np.log10(np.abs(ratio))))),
        max_deg=float(np.max(np.abs(np.rad2deg(np.angle(ratio))))),
        omega_lo_rad_s=float(w[sel].min()),
        omega_hi_rad_s=float(w[sel].max()),
        n_points=int(np.count_nonzero(sel)),
    )


def compare_to_fra(
    model: DiscreteStateSpace | PolynomialModel,
    fra: FrequencyResponse,
    omega_lo_rad_s: float = 0.0,
    omega_hi_rad_s: float = np.inf,
) -> FrequencyDeviation:
    """Bode of a model against FRA points: largest deviation in the range."""
    g = model.frequency_response(fra.omega_rad_s)
    return frequency_deviation(
        g, fra.complex_response, fra.omega_rad_s, omega_lo_rad_s, omega_hi_rad_s
    )


# --- model-order comparison ---------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class OrderComparison:
    """Loss against model order.

    Attributes
    ----------
    orders : the orders tried
    loss_estimation : mean squared prediction error on the estimation data
    loss_validation : the same on the validation data
    fit_validation_pct : simulation fit on the validation data [%]
    suggested_order : the lowest order whose validation loss is within
        ``tolerance`` of the best
    """

    orders: tuple[int, ...]
    loss_estimation: tuple[float, ...]
    loss_validation: tuple[float, ...]
    fit_validation_pct: tuple[float, ...]
    suggested_order: int


def order_comparison(
    fit: Callable[[FloatArray, FloatArray, int], PolynomialModel],
    y_est: ArrayLike,
    u_est: ArrayLike,
    y_val: ArrayLike,
    u_val: ArrayLike,
    orders: Sequence[int],
    tolerance: float = 0.05,
) -> OrderComparison:
    """Estimate one model per order with ``fit(y, u, order)`` and compare their losses.

    ``tolerance`` is relative: an order is good enough when its validation loss is at
    most ``(1 + tolerance)`` times the smallest.
    """
    if not orders:
        raise ValueError("orders must not be empty")
    ye, ue = np.asarray(y_est, dtype=np.float64), np.asarray(u_est, dtype=np.float64)
    yv, uv = np.asarray(y_val, dtype=np.float64), np.asarray(u_val, dtype=np.float64)
    le, lv, fv = [], [], []
    for n in orders:
        m = fit(ye, ue, int(n))
        e = m.residuals(yv, uv)
        le.append(m.loss)
        lv.append(float(np.mean(e**2)))
        fv.append(simulation_fit(m, yv, uv).fit_pct)
    best = min(lv)
    suggested = next(int(n) for n, v in zip(orders, lv, strict=True) if v <= best * (1 + tolerance))
    return OrderComparison(
        tuple(int(n) for n in orders), tuple(le), tuple(lv), tuple(fv), suggested
    )
