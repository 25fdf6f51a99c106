"""Dead-zone and friction analyses against a quasi-static plate with known parameters."""

import numpy as np
import pytest

from core.identification.deadzone import (
    ExperimentDataError,
    analyse_dead_zone,
    analyse_friction,
    limp_home_from_rest,
)
from core.identification.signals import triangle, up_down_sweep

from .quasistatic import QuasiStaticPlate


def test_dead_zone_edges_gains_and_hysteresis():
    plate = QuasiStaticPlate(
        theta0=16.8, b_u=1.12, b_l=-1.05, k_u=90.0, k_l=15.0, f_s=0.04, f_k=0.04
    )
    u = up_down_sweep(-1.5, 1.25, rate_v_per_s=0.1, hold_s=0.5).array()
    theta = plate.run(u, noise_deg=0.03, seed=1)
    rest = 16.8 + 0.03 * np.random.default_rng(2).standard_normal(500)
    theta0 = limp_home_from_rest(rest)
    assert theta0 == pytest.approx(16.8, abs=0.01)
    r = analyse_dead_zone(u, theta, theta0)
    assert r.b_u_v == pytest.approx(1.12, rel=0.01)
    assert r.b_l_v == pytest.approx(-1.05, rel=0.01)
    assert r.gain_above_deg_per_v == pytest.approx(90.0, rel=0.02)
    assert r.gain_below_deg_per_v == pytest.approx(15.0, rel=0.02)
    # friction shifts the crossings by ±f: the hysteresis is 2 f at each edge
    assert r.hysteresis_upper_v == pytest.approx(0.08, abs=0.01)
    assert r.hysteresis_lower_v == pytest.approx(0.08, abs=0.01)
    # the crossings sit band/K beyond the edges
    assert r.b_u_crossing_v == pytest.approx(1.12 + 0.5 / 90.0, abs=0.005)
    assert r.b_l_crossing_v == pytest.approx(-1.05 - 0.5 / 15.0, abs=0.01)
    assert r.b_u_up_v > r.b_u_down_v and r.b_l_up_v > r.b_l_down_v


def test_transient_during_the_first_hold_is_ignored():
    # the plate starts at limp-home and falls to its starting angle during the first hold
    plate = QuasiStaticPlate(f_s=0.05, f_k=0.05)
    u = up_down_sweep(-2.0, 1.3, rate_v_per_s=0.1, hold_s=0.5).array()
    theta = plate.run(u)
    theta[:30] = np.linspace(17.5, theta[30], 30)
    r = analyse_dead_zone(u, theta, 17.5)
    assert r.b_l_v == pytest.approx(-1.2, rel=0.01) and r.b_u_v == pytest.approx(1.05, rel=0.01)
    assert r.hysteresis_lower_v == pytest.approx(0.1, abs=0.01)


def test_sweep_that_misses_an_edge_is_refused():
    plate = QuasiStaticPlate()
    u = up_down_sweep(-0.5, 1.4, rate_v_per_s=0.2).array()  # never below b_l
    with pytest.raises(ExperimentDataError, match="b_l"):
        analyse_dead_zone(u, plate.run(u), 17.5)


@pytest.mark.parametrize(
    ("center", "amp", "k", "f_s", "f_k"),
    [(1.4, 0.12, 95.0, 0.046, 0.034), (-1.9, 0.5, 14.0, 0.31, 0.22)],
)
def test_friction_breakaway_and_stop(center, amp, k, f_s, f_k):
    plate = QuasiStaticPlate(k_u=k, k_l=k, f_s=f_s, f_k=f_k)
    u = triangle(center, amp, period_s=8.0, n_periods=3).array()
    theta = plate.run(u, noise_deg=0.03, seed=3)
    r = analyse_friction(u, theta)
    assert r.n_reversals >= 5
    assert r.stop_v == pytest.approx(f_k, rel=0.05)
    assert r.breakaway_v == pytest.approx(f_s, rel=0.08)
    assert 1 / r.slope_v_per_deg == pytest.approx(k, rel=0.03)


def test_friction_without_motion_is_refused():
    plate = QuasiStaticPlate(f_s=0.3, f_k=0.2)
    u = triangle(1.5, 0.1, period_s=2.0, n_periods=2).array()  # swing below 2·f_s
    with pytest.raises(ExperimentDataError, match="did not move"):
        analyse_friction(u, plate.run(u))


def test_friction_lag_correction_removes_a_ramp_lag():
    # the plate follows the command delayed by 0.2 s: without the correction the gap
    # widens by 2·rate·lag
    plate = QuasiStaticPlate(k_u=95.0, k_l=95.0, f_s=0.046, f_k=0.034)
    u = triangle(1.4, 0.12, period_s=8.0, n_periods=3).array()
    lag = 200
    theta = plate.run(np.r_[np.full(lag, u[0]), u[:-lag]], noise_deg=0.02, seed=4)
    rate = 4 * 0.12 / 8.0
    plain = analyse_friction(u, theta)
    assert plain.stop_v == pytest.approx(0.034 + rate * 0.2, rel=0.05)
    r = analyse_friction(u, theta, lag_s=0.2)
    assert r.stop_v == pytest.approx(0.034, rel=0.05)
    assert r.breakaway_v == pytest.approx(0.046, rel=0.08)
