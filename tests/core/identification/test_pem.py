"""Parametric estimation against synthetic data from known systems."""

import numpy as np
import pytest
from scipy.signal import lfilter

from core.identification import pem
from core.identification.signals import Prbs


def poly(roots):
    return np.real(np.poly(roots))


def pairs(radii, angles):
    out = []
    for r, a in zip(radii, angles, strict=True):
        out += [r * np.exp(1j * a), r * np.exp(-1j * a)]
    return out


def rel(est, true):
    return float(np.linalg.norm(np.asarray(est) - true) / np.linalg.norm(true))


# third order, poles like the throttle's (electrical pole + slow spring pair), h = 1 ms
A3 = poly([0.72, *pairs([0.97], [0.08])])
B3 = np.array([0.004, 0.009, -0.0036])
C3 = poly([0.5, *pairs([0.6], [0.9])])

# tenth order
A10 = poly(pairs([0.9, 0.85, 0.8, 0.75, 0.7], [0.15, 0.6, 1.2, 1.9, 2.6]))
B10 = poly([*pairs([0.5] * 4, [0.5, 1.2, 2.0, 2.8]), -0.3])
B10 = B10 * np.polyval(A10, 1) / np.polyval(B10, 1)
C10 = poly(pairs([0.4] * 5, [0.3, 0.9, 1.5, 2.1, 2.7]))


def armax_data(A, B, C, n, noise, seed, clock=1):
    rng = np.random.default_rng(seed)
    u = (
        Prbs(1.0, n, clock_samples=clock, seed=seed).array()
        if clock > 1
        else rng.standard_normal(n)
    )
    e = noise * rng.standard_normal(n)
    y = lfilter(np.r_[0.0, B], A, u) + lfilter(C, A, e)
    return y, u, e


def test_armax_third_order_recovers_polynomials_within_2_percent():
    y, u, e = armax_data(A3, B3, C3, 40000, noise=2e-4, seed=1, clock=3)
    m = pem.armax(y, u, na=3, nb=3, nc=3, nk=1)
    assert rel(m.A, A3) < 0.02
    assert rel(m.B, B3) < 0.02
    assert rel(m.C, C3) < 0.02
    # the prediction errors are the innovations: their variance is the noise variance
    assert m.noise_variance == pytest.approx(float(np.var(e)), rel=0.05)


def test_armax_tenth_order_recovers_polynomials_within_2_percent():
    y, u, _ = armax_data(A10, B10, C10, 40000, noise=1e-4, seed=2)
    m = pem.armax(y, u, na=10, nb=10, nc=10, nk=1)
    assert m.orders == pem.Orders(na=10, nb=10, nc=10, nk=1)
    assert rel(m.A, A10) < 0.02
    assert rel(m.B, B10) < 0.02
    assert rel(m.C, C10) < 0.02


def test_arx_is_exact_on_noise_free_arx_data():
    rng = np.random.default_rng(3)
    u = rng.standard_normal(2000)
    y = lfilter(np.r_[0.0, 0.0, B3], A3, u)  # delay 2
    m = pem.arx(y, u, na=3, nb=3, nk=2)
    assert np.allclose(m.A, A3, atol=1e-9) and np.allclose(m.B, B3, atol=1e-9)
    assert m.loss < 1e-20


def test_output_error_is_unbiased_with_coloured_output_noise():
    rng = np.random.default_rng(4)
    n = 20000
    u = Prbs(1.0, n, clock_samples=4, seed=4).array()
    noise = lfilter([1.0], [1.0, -0.9], 1e-3 * rng.standard_normal(n))  # coloured, not ARX
    y = lfilter(np.r_[0.0, B3], A3, u) + noise
    m = pem.output_error(y, u, nb=3, nf=3, nk=1)
    assert rel(m.F, A3) < 0.01 and rel(m.B, B3) < 0.02
    g_true = np.sum(B3) / np.sum(A3)
    assert m.frequency_response(0.0) == pytest.approx(g_true, rel=0.01)


def test_box_jenkins_recovers_plant_and_noise_model():
    rng = np.random.default_rng(5)
    n = 40000
    u = Prbs(1.0, n, clock_samples=3, seed=5).array()
    Cn, Dn = np.array([1.0, 0.5]), np.array([1.0, -0.8])
    e = 1e-3 * rng.standard_normal(n)
    y = lfilter(np.r_[0.0, B3], A3, u) + lfilter(Cn, Dn, e)
    m = pem.box_jenkins(y, u, nb=3, nc=1, nd=1, nf=3, nk=1)
    assert rel(m.F, A3) < 0.02 and rel(m.B, B3) < 0.02
    assert rel(m.C, Cn) < 0.05 and rel(m.D, Dn) < 0.05
    assert m.noise_variance == pytest.approx(float(np.var(e)), rel=0.05)


def test_predictions_and_simulation_are_consistent():
    y, u, _e = armax_data(A3, B3, C3, 5000, noise=1e-3, seed=6, clock=3)
    m = pem.armax(y, u, 3, 3, 3)
    assert np.allclose(m.predict(y, u), y - m.residuals(y, u))
    num, den = m.io_transfer()
    assert num.size == den.size and den[0] == 1.0
    sim = m.simulate(u)
    assert np.allclose(sim, lfilter(np.r_[0.0, m.B], m.A, u))


def test_stabilize_reflects_roots_and_keeps_stable_ones():
    p = poly([2.0, 0.5])
    s = pem.stabilize(p)
    assert np.allclose(np.sort(np.abs(np.roots(s))), [0.5, 0.5], atol=1e-6)
    assert np.array_equal(pem.stabilize(poly([0.3, -0.2])), poly([0.3, -0.2]))
    assert pem.is_stable(s) and not pem.is_stable(p)


def test_bad_orders_and_records_are_refused():
    with pytest.raises(pem.ModelOrderError, match="nb"):
        pem.Orders(nb=0)
    with pytest.raises(pem.ModelOrderError, match="na"):
        pem.arx(np.zeros(100), np.zeros(100), na=-1, nb=1)
    with pytest.raises(pem.ModelOrderError, match="too few"):
        pem.armax(np.ones(40), np.ones(40), 10, 10, 10)
    with pytest.raises(ValueError, match="samples"):
        pem.arx(np.zeros(100), np.zeros(99), 1, 1)
    with pytest.raises(ValueError, match="structure"):
        pem.estimate("nn", np.zeros(100), np.zeros(100), pem.Orders())
