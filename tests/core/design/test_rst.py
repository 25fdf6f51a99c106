"""RST pole placement (thesis §6.2) and the LQG → RST conversion (thesis Table 7)."""

from __future__ import annotations

import numpy as np
import pytest

from core.design import DesignError, design_lqg, preset, simulate_loop
from core.design.rst import (
    RstController,
    design_rst,
    lqg_to_rst,
    model_polynomials,
    notch_polynomial,
    poles_from_continuous,
    simulate_rst_loop,
    solve_diophantine,
)

MODELS, WEIGHTS = preset("thesis")
H = 1e-3
# the thesis' §6.2 choice: A_m at 27 and 100±60j rad/s, A_o at 70 and 730±210j rad/s
AM = poles_from_continuous([-27, -100 + 60j, -100 - 60j], H)
AO = poles_from_continuous([-70, -730 + 210j, -730 - 210j], H)


def _sorted_roots(p):
    r = np.roots(p)
    return r[np.lexsort((r.imag, r.real))]


def test_diophantine_textbook_example():
    # Åström & Wittenmark style: A = (z − 1)(z − 0.5), B = z + 0.7, A_cl = z³ (deadbeat)
    a = np.polymul([1, -1], [1, -0.5])
    b = [1.0, 0.7]
    r, s = solve_diophantine(a, b, [1, 0, 0, 0])
    lhs = np.polyadd(np.polymul(a, r), np.polymul(b, s))
    np.testing.assert_allclose(lhs, [1, 0, 0, 0], atol=1e-12)
    assert r.size == 2 and s.size == 2


@pytest.mark.parametrize("region", ["above", "below"])
def test_rst_places_requested_poles_with_integrator(region):
    model = MODELS[region]
    c = design_rst(model, AO, AM, integrator=True)
    a, b = model_polynomials(model)
    a_cl = np.polyadd(np.polymul(a, c.R), np.polymul(b, c.S))
    np.testing.assert_allclose(_sorted_roots(a_cl), _sorted_roots(np.polymul(AO, AM)), atol=1e-7)
    assert np.polyval(c.R, 1.0) == pytest.approx(0.0, abs=1e-12)  # integrator in R
    assert c.degree == 3  # as the thesis' Table 5
    # unit static gain and zero steady-state error, also under an input disturbance
    r = np.ones(3000)
    dist = np.where(np.arange(3000) > 1500, 0.2, 0.0)
    sim = simulate_rst_loop(model, c, r, dist)
    assert abs(sim.y[1500] - 1.0) < 1e-6
    assert abs(sim.y[-1] - 1.0) < 1e-6


def test_rst_with_notch_in_s():
    model = MODELS["above"]
    notch = notch_polynomial(300.0, H)
    extra = poles_from_continuous([-400, -500], H)
    c = design_rst(model, np.polymul(AO, extra), AM, integrator=True, s_factor=notch)
    a, b = model_polynomials(model)
    a_cl = np.polyadd(np.polymul(a, c.R), np.polymul(b, c.S))
    target = np.polymul(np.polymul(AO, extra), AM)
    np.testing.assert_allclose(_sorted_roots(a_cl), _sorted_roots(target), atol=1e-6)
    # S vanishes at the notch frequency: no feedback of y at 300 rad/s
    assert abs(np.polyval(c.S, np.exp(1j * 300.0 * H))) < 1e-9 * np.max(np.abs(c.S))


def test_rst_not_enough_poles_is_named():
    with pytest.raises(DesignError, match=r"causal|poles"):
        design_rst(MODELS["above"], [1.0], AM, integrator=True)


@pytest.mark.parametrize("region", ["above", "below"])
def test_lqg_as_rst_gives_same_closed_loop(region):
    d = design_lqg(MODELS[region], WEIGHTS[region])
    rst = lqg_to_rst(d.controller)
    assert rst.degree == d.model.n_states + 2  # plant + disturbance + integrator states
    assert np.polyval(rst.R, 1.0) == pytest.approx(0.0, abs=1e-12)
    r = np.concatenate([np.zeros(20), np.full(600, 2.0), np.full(400, -1.0)])
    dist = np.where(np.arange(r.size) > 800, 0.3, 0.0)
    ss = simulate_loop(d.model, d.controller, r, dist)
    poly = simulate_rst_loop(d.model, rst, r, dist)
    np.testing.assert_allclose(poly.y, ss.y, atol=1e-9)
    np.testing.assert_allclose(poly.u, ss.u, atol=1e-9)
    # the canonical realisation of the polynomials is the same controller again
    again = simulate_loop(d.model, rst.to_controller_ss(), r, dist)
    np.testing.assert_allclose(again.y, ss.y, atol=1e-9)


def test_rst_rejects_non_causal():
    with pytest.raises(DesignError, match="causal"):
        RstController(R=np.array([1.0, 0.5]), S=np.array([1.0, 2.0, 3.0]), T=np.array([1.0]), h_s=H)
