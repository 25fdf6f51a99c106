"""Validation tools against cases with known answers."""

import numpy as np
import pytest
from scipy.signal import lfilter

from core.identification import pem
from core.identification.fra import FrequencyResponse
from core.identification.preprocess import detrend, notch, split
from core.identification.statespace import from_polynomial
from core.identification.validation import (
    compare_to_fra,
    frequency_deviation,
    nrmse_fit,
    order_comparison,
    residual_tests,
    simulation_fit,
)

A3 = np.real(np.poly([0.72, 0.97 * np.exp(0.08j), 0.97 * np.exp(-0.08j)]))
B3 = np.array([0.004, 0.009, -0.0036])


def data(n, noise, seed):
    rng = np.random.default_rng(seed)
    u = np.repeat(np.sign(rng.standard_normal(n // 4 + 1)), 4)[:n]
    e = noise * rng.standard_normal(n)
    y0 = lfilter(np.r_[0.0, B3], A3, u)
    return u, y0, y0 + e, e


def test_nrmse_fit_known_values():
    y = np.sin(np.linspace(0, 20, 1000))
    assert nrmse_fit(y, y) == pytest.approx(100.0)
    assert nrmse_fit(y, np.full_like(y, y.mean())) == pytest.approx(0.0)
    assert nrmse_fit(y, 0.9 * y + 0.1 * y.mean()) == pytest.approx(90.0)
    with pytest.raises(ValueError, match="constant"):
        nrmse_fit(np.ones(10), np.ones(10))


def test_simulation_fit_of_the_true_model_is_set_by_the_noise():
    u, _y0, y, e = data(8000, 0.05, 1)
    s = split(y, u)
    m = pem.output_error(s.y_est, s.u_est, 3, 3, 1)
    fit = simulation_fit(m, s.y_val, s.u_val)
    expected = 100 * (1 - np.linalg.norm(e[4000:]) / np.linalg.norm(s.y_val - s.y_val.mean()))
    assert fit.fit_pct == pytest.approx(expected, abs=0.5)
    # the state-space realisation simulates the same
    assert simulation_fit(from_polynomial(m), s.y_val, s.u_val).fit_pct == pytest.approx(
        fit.fit_pct, abs=1e-6
    )


def test_initial_state_estimation_removes_the_start_transient():
    u, y0, _, _ = data(3000, 0.0, 2)
    m = pem.arx(y0, u, 3, 3, 1)
    # validation segment that starts mid-motion: zero initial state would be wrong
    seg_u, seg_y = u[1500:], y0[1500:]
    assert simulation_fit(m, seg_y, seg_u).fit_pct > 99.99
    assert simulation_fit(m, seg_y, seg_u, estimate_initial_state=False).fit_pct < 99.9


def test_residual_tests_pass_white_and_fail_coloured_or_input_correlated():
    rng = np.random.default_rng(3)
    n = 20000
    u = rng.standard_normal(n)
    white = rng.standard_normal(n)
    r = residual_tests(white, u)
    assert r.bound == pytest.approx(2.576 / np.sqrt(n))
    assert r.acf_ok and r.ccf_ok
    coloured = lfilter([1.0], [1.0, -0.3], white)
    r = residual_tests(coloured, u)
    assert not r.acf_ok and r.acf[0] == pytest.approx(0.3, abs=0.02)
    # input still in the residual, at lags 2 and 5
    leaky = white + 0.2 * np.r_[0.0, 0.0, u[:-2]] + 0.1 * np.r_[np.zeros(5), u[:-5]]
    r = residual_tests(leaky, u)
    assert not r.ccf_ok
    assert r.lags_ccf[np.argmax(np.abs(r.ccf))] == 2


def test_frequency_deviation_reads_db_and_degrees():
    w = np.array([5.0, 50.0, 500.0])
    g = np.array([1 + 1j, 2.0, -0.5j])
    off = g * 10 ** (1.5 / 20) * np.exp(1j * np.deg2rad([0.0, -12.0, 3.0]))
    d = frequency_deviation(off, g, w, 5.0, 300.0)
    assert d.max_db == pytest.approx(1.5) and d.max_deg == pytest.approx(12.0)
    assert d.n_points == 2 and d.omega_hi_rad_s == 50.0


def test_compare_to_fra_of_exact_points_is_zero():
    u, y0, _, _ = data(2000, 0.0, 4)
    m = pem.arx(y0, u, 3, 3, 1)
    w = np.array([5.0, 30.0, 100.0, 300.0])
    g = m.frequency_response(w)
    fra = FrequencyResponse(w, np.abs(g), np.rad2deg(np.unwrap(np.angle(g))), np.ones(4))
    d = compare_to_fra(m, fra, 5.0, 300.0)
    assert d.max_db < 1e-9 and d.max_deg < 1e-7


def test_order_comparison_suggests_the_true_order():
    u, _, y, _ = data(8000, 0.002, 5)
    s = split(y, u)

    def fit(yy, uu, n):
        return pem.output_error(yy, uu, nb=n, nf=n, nk=1)

    oc = order_comparison(fit, s.y_est, s.u_est, s.y_val, s.u_val, [1, 2, 3, 4, 5])
    assert oc.suggested_order == 3
    assert oc.loss_validation[2] < oc.loss_validation[1] < oc.loss_validation[0]
    assert oc.fit_validation_pct[2] > 95


def test_detrend_and_split():
    x = 3.0 + 0.01 * np.arange(100) + np.sin(np.arange(100))
    d = detrend(x, "linear")
    assert np.allclose(d.values + d.trend, x)
    assert abs(np.polyfit(np.arange(100), d.values, 1)[0]) < 1e-12
    c = detrend(x)
    assert abs(c.values.mean()) < 1e-12 and c.offset == pytest.approx(x.mean())
    s = split(x, -x, 0.7)
    assert s.y_est.size == 70 and np.array_equal(s.u_val, -x[70:])
    with pytest.raises(ValueError, match="kind"):
        detrend(x, "quadratic")


def test_notch_removes_a_sinusoid_and_keeps_the_io_relation():
    t = np.arange(20000) * 1e-3
    x = 0.3 * np.sin(2 * np.pi * 150.0 * t)
    assert np.std(notch(x, 150.0)[2000:]) < 0.01 * 0.3
    slow = np.sin(2 * np.pi * 2.0 * t)
    assert np.max(np.abs(notch(slow, 150.0)[2000:] - slow[2000:])) < 0.02
    # filtering u and y with the same filter leaves y = G u intact
    u, y0, _, _ = data(20000, 0.0, 6)
    m = pem.arx(notch(y0, 150.0), notch(u, 150.0), 3, 3, 1)
    assert np.allclose(m.A, A3, atol=1e-4) and np.allclose(m.B, B3, atol=1e-5)
