"""Step-response analysis and FRA against known linear systems."""

import math

import numpy as np
import pytest
from scipy.signal import freqz, lfilter

from core.identification.fra import analyse_fra
from core.identification.signals import SineSet, steps
from core.identification.transient import analyse_step

H = 1e-3


def test_step_of_first_order_plus_delay():
    gain, tau, delay = 140.0, 0.05, 0.004  # deg/V, s, s
    u = steps([1.2, 1.3], [0.3, 0.8]).array()
    k0 = 300
    t = (np.arange(u.size) - k0) * H
    theta = 30.0 + gain * 0.1 * np.clip(1 - np.exp(-(t - delay) / tau), 0, None) * (t >= delay)
    theta = theta + 0.01 * np.random.default_rng(0).standard_normal(u.size)
    r = analyse_step(u, theta, H)
    assert r.step_index == k0
    assert r.static_gain_deg_per_v == pytest.approx(gain, rel=0.01)
    assert r.rise_10_90_s == pytest.approx(tau * math.log(9), rel=0.03)
    assert r.time_constant_s == pytest.approx(delay + tau, abs=0.002)
    assert r.delay_s == pytest.approx(delay, abs=0.002)
    assert r.angle_deg == pytest.approx(30.0 + 7.0, abs=0.05)


def test_downward_step_gives_positive_gain_and_times():
    u = steps([-1.5, -1.7], [0.2, 0.6]).array()
    y = 14.0 + lfilter([0.0, 0.05], [1.0, -0.95], u + 1.5) * 20.0
    r = analyse_step(u, y, H)
    assert r.static_gain_deg_per_v == pytest.approx(20.0, rel=0.01)
    assert r.rise_10_90_s == pytest.approx(-math.log(9) * H / math.log(0.95), abs=2 * H)


def test_fra_matches_the_discrete_response():
    num = [0.0, 0.004, 0.009, -0.0036]
    den = np.real(np.poly([0.72, 0.97 * np.exp(0.08j), 0.97 * np.exp(-0.08j)]))
    sines = SineSet(
        [5.0, 20.0, 60.0, 150.0, 300.0, 600.0], amplitude_v=0.1, bias_v=1.2, settle_s=0.4
    )
    u = sines.array()
    rng = np.random.default_rng(1)
    y = lfilter(num, den, u - 1.2) + 30.0 + 0.003 * rng.standard_normal(u.size)
    fr = analyse_fra(u, y, sines.segments, H)
    _, g = freqz(num, den, worN=fr.omega_rad_s * H)
    assert np.max(np.abs(fr.gain_db - 20 * np.log10(np.abs(g)))) < 0.5
    phase_err = np.rad2deg(np.angle(fr.complex_response / g))
    assert np.max(np.abs(phase_err[:5])) < 1.0  # at 600 rad/s the output is near the noise
    assert np.max(np.abs(phase_err)) < 5.0
    assert np.all(np.diff(fr.phase_deg) < 0)  # unwrapped, falling
    assert np.all(fr.coherence[:4] > 0.99)


def test_fra_of_a_pure_gain_and_delay_is_exact():
    sines = SineSet([10.0, 100.0], amplitude_v=0.2)
    u = sines.array()
    y = 3.0 * np.r_[0.0, 0.0, u[:-2]]  # gain 3, delay 2 samples
    fr = analyse_fra(u, y, sines.segments, H)
    assert np.allclose(fr.gain, 3.0, rtol=1e-9)
    assert np.allclose(fr.phase_deg, -np.rad2deg(2 * H * fr.omega_rad_s), atol=1e-6)
