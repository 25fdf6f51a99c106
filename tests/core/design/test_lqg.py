"""LQG design against textbook properties (Åström & Wittenmark; thesis §6.3, §9.4)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from core.design import (
    ControllerWeights,
    DesignError,
    LqgWeights,
    ObserverWeights,
    design_lqg,
    disturbance_extended,
    integrator_extended,
    lqr_gain,
    make_model,
    preset,
    simulate_loop,
)

MODELS, WEIGHTS = preset("thesis")
REGIONS = ("above", "below")


@pytest.fixture(scope="module")
def designs():
    return {r: design_lqg(MODELS[r], WEIGHTS[r]) for r in REGIONS}


@pytest.mark.parametrize("region", REGIONS)
def test_poles_inside_unit_circle_and_separation(designs, region):
    d = designs[region]
    assert np.all(np.abs(d.closed_loop_poles) < 1.0)
    assert np.all(np.abs(d.observer_poles) < 1.0)
    # separation principle: the loop of plant (n states) and controller (n + 2 states)
    # has exactly the n + 1 state-feedback poles and the n + 1 observer poles
    m, c = d.model, d.controller
    n = m.n_states
    a_cl = np.block([[m.A, m.B @ c.C], [c.B[:, 1:2] @ m.C, c.A]])
    loop_poles = np.linalg.eigvals(a_cl)
    expected = np.concatenate([d.closed_loop_poles, d.observer_poles])
    assert loop_poles.size == expected.size == 2 * n + 2
    assert np.max(_match(loop_poles, expected)) < 1e-6
    assert np.max(_match(expected, loop_poles)) < 1e-6


@pytest.mark.parametrize("region", REGIONS)
def test_gain_solves_riccati_equation(designs, region):
    d = designs[region]
    phi, gam, _ = integrator_extended(d.model)
    w = d.weights.controller
    s = scipy.linalg.solve_discrete_are(phi, gam, w.total_Q1, w.Q2)
    gain = np.linalg.solve(w.Q2 + gam.T @ s @ gam, gam.T @ s @ phi)
    np.testing.assert_allclose(d.L, gain, rtol=1e-8)
    # thesis eq. 6.13 row: the integrator integrates r − y
    n = d.model.n_states
    np.testing.assert_allclose(phi[n, :n], -d.model.h_s * d.model.C[0])


@pytest.mark.parametrize("region", REGIONS)
def test_observer_gain_is_predictor_gain(designs, region):
    d = designs[region]
    phi_o, _, c_o = disturbance_extended(d.model)
    w = d.weights.observer
    p = scipy.linalg.solve_discrete_are(phi_o.T, c_o.T, w.total_R1, w.R2)
    innov = c_o @ p @ c_o.T + w.R2
    np.testing.assert_allclose(d.K, phi_o @ p @ c_o.T / innov, rtol=1e-8)
    np.testing.assert_allclose(d.K_filter, p @ c_o.T / innov, rtol=1e-8)
    np.testing.assert_allclose(d.K, phi_o @ d.K_filter, rtol=1e-8)


@pytest.mark.parametrize("region", REGIONS)
def test_integral_action_zero_steady_state_error(designs, region):
    d = designs[region]
    n_samples = 3000
    r = np.full(n_samples, 2.0)  # a 2° step
    dist = np.zeros(n_samples)
    dist[1500:] = 0.3  # 0.3 V input disturbance (spring-torque error)
    sim = simulate_loop(d.model, d.controller, r, dist)
    assert abs(sim.y[1400] - 2.0) < 1e-6
    assert abs(sim.y[-1] - 2.0) < 1e-6
    # the disturbance is rejected by the controller: u settles 0.3 V lower
    assert sim.u[-1] - sim.u[1400] == pytest.approx(-0.3, abs=1e-6)


@pytest.mark.parametrize("region", REGIONS)
def test_observer_tracks_constant_input_disturbance(designs, region):
    d = designs[region]
    m = d.model
    n = m.n_states
    phi_o, gam_o, c_o = disturbance_extended(m)
    rng = np.random.default_rng(3)
    u = rng.normal(0.0, 0.5, 2000)
    disturbance_v = -0.8
    x = np.zeros(n)
    xh = np.zeros(n + 1)
    for k in range(u.size):
        y = float(m.C[0] @ x)
        xh = phi_o @ xh + gam_o[:, 0] * u[k] + d.K[:, 0] * (y - float(c_o[0] @ xh))
        x = m.A @ x + m.B[:, 0] * (u[k] + disturbance_v)
    assert xh[n] == pytest.approx(disturbance_v, abs=1e-6)
    np.testing.assert_allclose(xh[:n], x, atol=1e-6)


def _match(a, b):
    """Distance of each pole of b to the nearest of a, ordered like b."""
    return np.array([np.min(np.abs(a - p)) for p in b])


def test_orthogonal_direction_moves_targeted_pole():
    m = MODELS["above"]
    w = WEIGHTS["above"].controller
    base = ControllerWeights.make(w.Q1, w.Q2, w.Q12, w.q, 0.0)
    _, p0 = lqr_gain(m, base)
    _, p1 = lqr_gain(m, w)
    # without the term the integrator pole sits almost on z = 1
    slow0 = p0[np.argmax(np.abs(p0))]
    assert abs(slow0) > 0.999
    # with it, that pole moves by much more than any of the others
    moved = _match(p1, p0)
    i_slow = int(np.argmax(np.abs(p0)))
    assert moved[i_slow] > 0.03
    others = np.delete(moved, i_slow)
    assert np.all(others < 0.1 * moved[i_slow])


def test_gain_margin_is_a_real_stability_limit(designs):
    d = designs["above"]
    m, c = d.model, d.controller
    k_gm = 10 ** (d.gain_margin_db / 20)

    def radius(k):
        a_cl = np.block([[m.A, k * m.B @ c.C], [c.B[:, 1:2] @ m.C, c.A]])
        return np.max(np.abs(np.linalg.eigvals(a_cl)))

    assert radius(0.99 * k_gm) < 1.0
    assert radius(1.01 * k_gm) > 1.0


def test_generic_order_model_design():
    # a 2nd-order discretised motor (Φ, Γ, C) works as well as the thesis' 3rd order
    h = 1e-3
    model = make_model([[1.0, h], [0.0, 0.95]], [0.0, 0.05], [1.0, 0.0], 0.0, h)
    w = LqgWeights(
        ControllerWeights.make([1.0, 1.0, 1e4], 1.0),
        ObserverWeights.make([1.0, 1.0, 0.1], 0.01),
    )
    d = design_lqg(model, w)
    assert d.L.shape == (1, 3) and d.K.shape == (3, 1)
    sim = simulate_loop(model, d.controller, np.ones(4000))
    assert abs(sim.y[-1] - 1.0) < 1e-6
    assert np.isfinite(d.gain_margin_db) and d.phase_margin_deg > 0


def test_bad_weights_named():
    with pytest.raises(DesignError, match="Q1"):
        design_lqg(
            MODELS["above"],
            LqgWeights(ControllerWeights.make(np.eye(3), 1.0), WEIGHTS["above"].observer),
        )
    with pytest.raises(DesignError, match="Q2"):
        ControllerWeights.make(np.eye(4), -1.0)
    with pytest.raises(DesignError, match="square"):
        make_model([[1.0, 0.0]], [1.0], [1.0])
