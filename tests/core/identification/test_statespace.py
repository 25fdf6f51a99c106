"""Realisation and discrete balanced truncation against exact references."""

import numpy as np
import pytest
from scipy.signal import freqz

from core.identification.statespace import (
    DiscreteStateSpace,
    UnstableModelError,
    balanced_truncation,
    hankel_singular_values,
    realize,
)

H = 1e-3
W = np.linspace(1e-3, np.pi / H * 0.999, 6000)  # dense grid up to Nyquist [rad/s]


def poly(roots):
    return np.real(np.poly(roots))


def pair(r, a):
    return [r * np.exp(1j * a), r * np.exp(-1j * a)]


def twelfth_order():
    den = poly(
        [0.717, *pair(0.988, 0.12), *pair(0.5, 0.9), *pair(0.3, 2.0), 0.1, -0.2, 0.6, 0.4, -0.5]
    )
    num = np.r_[0.0, poly([-0.9, 0.3, 0.2, -0.1, 0.5, 0.4, -0.3, 0.1, 0.05])] * 1e-3
    return num, den


def test_realisation_matches_the_transfer_function():
    num, den = twelfth_order()
    ss = realize(num, den, H)
    assert ss.order == 12
    _, g = freqz(num, den, worN=W * H)
    assert np.max(np.abs(ss.frequency_response(W) - g)) < 1e-9 * np.max(np.abs(g))
    u = np.random.default_rng(0).standard_normal(500)
    from scipy.signal import lfilter

    assert np.allclose(ss.simulate(u), lfilter(num, den, u), atol=1e-12)


@pytest.mark.parametrize("order", [1, 2, 3, 5, 8])
def test_truncation_error_within_hankel_bounds(order):
    num, den = twelfth_order()
    ss = realize(num, den, H)
    res = balanced_truncation(ss, order)
    sv = res.hankel_singular_values
    assert np.all(np.diff(sv) <= 0)
    assert res.model.order == order and res.model.is_stable()
    err = np.max(np.abs(ss.frequency_response(W) - res.model.frequency_response(W)))
    # σ_{r+1} ≤ ‖G − G_r‖∞ ≤ 2 Σ_{i>r} σ_i
    assert err <= res.error_bound * (1 + 1e-9)
    assert err >= 0.9 * sv[order]
    assert res.error_bound == pytest.approx(2 * sv[order:].sum())


def test_reduced_model_is_balanced():
    num, den = twelfth_order()
    res = balanced_truncation(realize(num, den, H), 3)
    from scipy.linalg import solve_discrete_lyapunov

    m = res.model
    P = solve_discrete_lyapunov(m.A, m.B @ m.B.T)
    Q = solve_discrete_lyapunov(m.A.T, m.C.T @ m.C)
    assert np.allclose(P, Q, rtol=1e-6, atol=1e-9)
    # in discrete time the truncated part is only approximately balanced at the σ
    assert np.allclose(np.diag(P), res.hankel_singular_values[:3], rtol=1e-3)


def test_truncating_a_non_minimal_third_order_system_is_exact():
    d3 = poly([0.717, *pair(0.988, 0.12)])
    n3 = np.array([0.0, 0.002, 0.001, -0.0005])
    extra = poly([0.5, -0.3, 0.8, 0.2])  # cancelling pole-zero pairs
    ss7 = realize(np.convolve(n3, extra), np.convolve(d3, extra), H)
    assert ss7.order == 7
    res = balanced_truncation(ss7, 3)
    sv = res.hankel_singular_values
    assert sv[3] < 1e-6 * sv[0]
    _, g3 = freqz(n3, d3, worN=W * H)
    assert np.max(np.abs(res.model.frequency_response(W) - g3)) < 1e-8 * np.max(np.abs(g3))
    assert np.allclose(res.model.dc_gain(), n3.sum() / d3.sum(), rtol=1e-8)


def test_discrete_not_continuous_gramians():
    # a first-order discrete system x+ = a x + u, y = x has σ = 1/(1 − a²) exactly
    a = 0.9
    ss = DiscreteStateSpace(
        np.array([[a]]), np.array([[1.0]]), np.array([[1.0]]), np.zeros((1, 1)), H
    )
    assert hankel_singular_values(ss)[0] == pytest.approx(1 / (1 - a**2))


def test_unstable_and_bad_orders_are_refused():
    ss = realize([0.0, 1.0], [1.0, -1.2], H)
    with pytest.raises(UnstableModelError, match="pole"):
        balanced_truncation(ss, 1)
    num, den = twelfth_order()
    with pytest.raises(ValueError, match="order"):
        balanced_truncation(realize(num, den, H), 13)


def test_modal_split_is_exact_and_separates_fast_modes():
    from core.identification.statespace import modal_split

    slow_den = poly([0.717, *pair(0.988, 0.12)])
    fast_den = poly(pair(0.999, 2.0))  # a lightly damped mode at 2000 rad/s
    num = np.convolve(
        [0.0, 0.002, 0.001, -0.0005], poly([0.998 * np.exp(2.0j), 0.998 * np.exp(-2.0j)])
    )
    ss = realize(num, np.convolve(slow_den, fast_den), H)
    sp = modal_split(ss, 600.0)
    assert sp.slow.order == 3 and sp.fast is not None and sp.fast.order == 2
    total = sp.slow.frequency_response(W) + sp.fast.frequency_response(W)
    g = ss.frequency_response(W)
    assert np.max(np.abs(total - g)) < 1e-8 * np.max(np.abs(g))
    assert np.allclose(np.sort(np.abs(sp.slow.poles())), np.sort(np.abs(np.roots(slow_den))))
    assert modal_split(realize(num[:4], slow_den, H), 600.0).fast is None
