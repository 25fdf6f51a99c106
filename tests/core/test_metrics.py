"""SPEC §2 step metrics on hand-made signals whose answers are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.metrics import (
    ITEMS,
    MetricsInputError,
    spec_envelope,
    spec_limits,
    step_metrics,
)

H_S = 1e-3  # the control period
T_S = np.arange(400) * H_S  # a 400 ms window at 1 ms: 0 ... 0.399 s


def first_order(t_s, from_deg, to_deg, tau_s, dead_s=0.0):
    """Unit-gain first-order response with a dead time."""
    tt = np.clip(t_s - dead_s, 0.0, None)
    return from_deg + (to_deg - from_deg) * (1.0 - np.exp(-tt / tau_s))


def second_order(t_s, from_deg, to_deg, zeta, omega_n):
    """Underdamped second-order step response (textbook closed form)."""
    wd = omega_n * math.sqrt(1 - zeta**2)
    decay = np.exp(-zeta * omega_n * t_s)
    y = 1 - decay * (np.cos(wd * t_s) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t_s))
    return from_deg + (to_deg - from_deg) * y


@pytest.mark.parametrize(("from_deg", "to_deg"), [(20.0, 26.0), (26.0, 20.0), (30.0, 60.0)])
def test_first_order_known_times(from_deg, to_deg):
    tau = 0.010
    dead = 0.004
    m = step_metrics(T_S, first_order(T_S, from_deg, to_deg, tau, dead), from_deg, to_deg)
    # 10 % at dead + tau ln(10/9); 10 %->90 % = tau ln 9 (linear interpolation at 1 ms
    # is within a few microseconds on a curve this smooth)
    assert m.delay_ms == pytest.approx(1e3 * (dead + tau * math.log(10 / 9)), abs=0.02)
    assert m.step_time_ms == pytest.approx(1e3 * tau * math.log(9), abs=0.05)
    assert m.overshoot_pct == 0.0
    band = max(0.02 * abs(to_deg - from_deg), 0.09)
    t_settle = dead + tau * math.log(abs(to_deg - from_deg) / band)
    assert m.settling_ms == pytest.approx(1e3 * t_settle, abs=0.1)
    assert m.ss_error_pct < 1e-9
    # 6° = 6.67 %angle -> 40 ms; 30° = 33 %angle -> 60 ms: both pass with 22 ms
    assert m.passed and m.fails == ()


def test_ramp_is_exact_under_linear_interpolation():
    ramp_s = 0.050
    theta = 20.0 + 6.0 * np.clip(T_S / ramp_s, 0.0, 1.0)
    m = step_metrics(T_S, theta, 20.0, 26.0)
    assert m.delay_ms == pytest.approx(5.0, abs=1e-9)
    assert m.step_time_ms == pytest.approx(40.0, abs=1e-9)
    # leaves the 0.12° band when 6(1 - t/T) = 0.12
    assert m.settling_ms == pytest.approx(1e3 * ramp_s * (1 - 0.12 / 6.0), abs=1e-9)
    assert m.step_time_ok  # exactly at the 40 ms limit: "≤" passes


def test_slow_ramp_fails_step_time_with_figures():
    theta = 5.0 + 3.0 * np.clip(T_S / 0.1, 0.0, 1.0)  # 5 -> 8: 3.33 %angle, 40 ms limit
    m = step_metrics(T_S, theta, 5.0, 8.0)
    assert m.step_time_ms == pytest.approx(80.0, abs=1e-9)
    assert not m.step_time_ok
    assert [f.item for f in m.fails] == ["step_time_ms"]
    fail = m.fails[0]
    assert fail.value == pytest.approx(80.0) and fail.limit == 40.0 and fail.unit == "ms"
    assert "80" in str(fail) and "40" in str(fail)


@pytest.mark.parametrize(("from_deg", "to_deg"), [(14.0, 20.0), (20.0, 14.0)])
def test_second_order_overshoot_and_settling(from_deg, to_deg):
    zeta, omega_n = 0.5, 150.0
    t_fine = np.arange(0, 0.4, 1e-4)
    theta = second_order(t_fine, from_deg, to_deg, zeta, omega_n)
    m = step_metrics(t_fine, theta, from_deg, to_deg)
    expected = 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))  # 16.3 %
    assert m.overshoot_pct == pytest.approx(expected, rel=1e-3)
    assert not m.overshoot_ok
    # settling: brute force on a 1 µs grid, last time the error exceeds the band
    t_us = np.arange(0, 0.4, 1e-6)
    err = np.abs(second_order(t_us, from_deg, to_deg, zeta, omega_n) - to_deg)
    t_last_out = t_us[np.flatnonzero(err > 0.12)[-1]]
    assert m.settling_ms == pytest.approx(1e3 * t_last_out, abs=0.01)
    # 10 %/90 %: first crossings, brute force
    progress = (second_order(t_us, from_deg, to_deg, zeta, omega_n) - from_deg) / (
        to_deg - from_deg
    )
    t10 = t_us[np.argmax(progress >= 0.1)]
    t90 = t_us[np.argmax(progress >= 0.9)]
    assert m.delay_ms == pytest.approx(1e3 * t10, abs=0.01)
    assert m.step_time_ms == pytest.approx(1e3 * (t90 - t10), abs=0.01)
    assert [f.item for f in m.fails] == ["overshoot_pct"]


def test_sustained_oscillation_never_settles():
    amp = 0.3
    wave = amp * np.sin(2 * np.pi * 60 * T_S)
    # ends inside the band (last sample near a zero of the sine): last exit near the end
    m = step_metrics(T_S, first_order(T_S, 20.0, 26.0, 0.005) + wave, 20.0, 26.0)
    assert m.settling_ms is not None and m.settling_ms > 395.0 and not m.settling_ok
    # ends outside the band: never settled
    wave = amp * np.cos(2 * np.pi * 60 * T_S)
    m = step_metrics(T_S, first_order(T_S, 20.0, 26.0, 0.005) + wave, 20.0, 26.0)
    assert abs(wave[-1]) > 0.12
    assert m.settling_ms is None and not m.settling_ok
    # mean |A sin| over whole periods = 2A/pi (last 100 ms = 6 periods at 60 Hz)
    assert m.ss_error_pct == pytest.approx(2 * amp / math.pi / 0.9, rel=0.02)
    assert {"settling_ms", "ss_error_pct"} <= {f.item for f in m.fails}
    fail = next(f for f in m.fails if f.item == "settling_ms")
    assert fail.value is None and "never settled" in str(fail)


def test_never_reaching_ninety_percent():
    theta = 20.0 + 6.0 * 0.85 * (1 - np.exp(-T_S / 0.01))
    m = step_metrics(T_S, theta, 20.0, 26.0)
    assert m.delay_ms is not None and m.step_time_ms is None
    assert not m.step_time_ok
    assert m.ss_error_pct == pytest.approx(0.15 * 6.0 / 0.9, rel=1e-6)
    d = m.to_dict()
    assert d["step_time_ms"] is None and d["pass"] is False
    assert {f["item"] for f in d["fails"]} == {"step_time_ms", "settling_ms", "ss_error_pct"}


def test_never_moving_fails_everything_but_overshoot():
    m = step_metrics(T_S, np.full(400, 20.0), 20.0, 22.0)
    assert m.delay_ms is None and m.step_time_ms is None and m.settling_ms is None
    assert [f.item for f in m.fails] == ["delay_ms", "step_time_ms", "settling_ms", "ss_error_pct"]


def test_first_crossing_counts_when_noise_recrosses():
    theta = first_order(T_S, 20.0, 26.0, 0.01, dead_s=0.030)
    theta[5] = 20.0 + 0.15 * 6.0  # a spike through the 10 % level at 5 ms
    m = step_metrics(T_S, theta, 20.0, 26.0)
    # linear interpolation between (4 ms, 0 %) and (5 ms, 15 %): 10 % at 4.667 ms
    assert m.delay_ms == pytest.approx(4.0 + 10 / 15, abs=1e-9)


@pytest.mark.parametrize(
    ("from_deg", "to_deg", "band_deg"),
    [(10.0, 11.5, 0.09), (11.5, 10.0, 0.09), (40.0, 42.0, 0.09), (20.0, 26.0, 0.12), (30, 60, 0.6)],
)
def test_band_rule_has_the_tenth_percent_angle_floor(from_deg, to_deg, band_deg):
    assert spec_limits(from_deg, to_deg).settling_band_deg == pytest.approx(band_deg)
    tau = 0.01
    m = step_metrics(T_S, first_order(T_S, from_deg, to_deg, tau), from_deg, to_deg)
    expected = tau * math.log(abs(to_deg - from_deg) / band_deg)
    assert m.settling_ms == pytest.approx(1e3 * expected, abs=0.1)


@pytest.mark.parametrize(
    ("step_deg", "limit_ms"),
    [(1.5, 20.0), (2.69, 20.0), (2.7, 40.0), (6.0, 40.0), (9.0, 40.0), (9.01, 60.0), (30, 60)],
)
def test_step_time_limit_by_step_size(step_deg, limit_ms):
    assert spec_limits(20.0, 20.0 + step_deg).step_time_ms == limit_ms
    assert spec_limits(20.0 + step_deg, 20.0).step_time_ms == limit_ms


def test_steady_state_error_is_the_mean_over_the_last_100_samples():
    theta = np.full(400, 26.0)
    theta[:10] = 20.0
    theta[-50:] = 26.0 + 0.09  # 0.1 %angle in the last 50 ms only
    m = step_metrics(T_S, theta, 20.0, 26.0)
    assert m.ss_error_pct == pytest.approx(0.05, rel=1e-9)
    assert m.ss_error_ok
    theta[-100:] = 26.0 + 0.09  # a full 100 ms at 0.1 %angle: not < 0.10
    m = step_metrics(T_S, theta, 20.0, 26.0)
    assert m.ss_error_pct == pytest.approx(0.10, rel=1e-9) and not m.ss_error_ok


def test_pre_command_samples_and_window_are_respected():
    t = np.arange(-50, 600) * H_S
    theta = first_order(t, 20.0, 26.0, 0.01)
    theta[t > 0.4 + 1e-9] = 30.0  # beyond the window: must be ignored
    m = step_metrics(t, theta, 20.0, 26.0)
    assert m.overshoot_pct == 0.0 and m.passed
    with pytest.raises(MetricsInputError, match="window"):
        step_metrics(T_S[:300], first_order(T_S[:300], 20, 26, 0.01), 20.0, 26.0)


def test_with_noise_and_quantisation():
    rng = np.random.default_rng(7)
    lsb = 90.0 / 4096 * 1.1  # about 12 bits over a sensor range a little wider than travel
    tau = 0.010
    clean = first_order(T_S, 20.0, 26.0, tau, dead_s=0.003)
    noisy = np.round((clean + rng.uniform(-0.05, 0.05, clean.size)) / lsb) * lsb
    m = step_metrics(T_S, noisy, 20.0, 26.0)
    assert m.delay_ms == pytest.approx(1e3 * (0.003 + tau * math.log(10 / 9)), abs=0.5)
    assert m.step_time_ms == pytest.approx(1e3 * tau * math.log(9), abs=1.0)
    # noise reaches past the target by at most noise + half an LSB
    assert m.overshoot_pct <= 100 * (0.05 + lsb / 2) / 6.0
    # band 0.12°, noise 0.05°: the last exit lies where 6 e^{-t/tau} is 0.12 ± 0.06
    lo = 0.003 + tau * math.log(6.0 / 0.18)
    hi = 0.003 + tau * math.log(6.0 / 0.06)
    assert 1e3 * lo <= m.settling_ms <= 1e3 * hi
    # mean |noise| for uniform ±0.05° is 0.025° (0.028 %angle), plus quantisation
    assert 0.015 < m.ss_error_pct < 0.045
    assert m.passed


def test_bad_input_is_refused_with_the_name():
    with pytest.raises(MetricsInputError, match="from_deg"):
        step_metrics(T_S, np.zeros(400), 20.0, 20.0)
    with pytest.raises(MetricsInputError, match="shape"):
        step_metrics(T_S, np.zeros(399), 20.0, 22.0)
    with pytest.raises(MetricsInputError, match="increasing"):
        step_metrics(T_S[::-1], np.zeros(400), 20.0, 22.0)
    with pytest.raises(MetricsInputError, match="window_s"):
        step_metrics(T_S, np.zeros(400), 20.0, 22.0, window_s=-1)
    with pytest.raises(MetricsInputError, match="to_deg"):
        step_metrics(T_S, np.zeros(400), 20.0, float("nan"))
    assert issubclass(MetricsInputError, ValueError)


def test_to_dict_carries_limits_for_a_table():
    m = step_metrics(T_S, first_order(T_S, 10.0, 11.5, 0.01), 10.0, 11.5)
    d = m.to_dict()
    assert set(ITEMS) <= set(d) and set(d["limits"]) == set(ITEMS)
    assert d["limits"]["step_time_ms"] == 20.0  # 1.5° = 1.67 %angle
    assert not m.step_time_ok  # tau ln 9 = 22 ms > 20 ms


def test_envelope_up_and_down():
    up = spec_envelope(20.0, 26.0)
    assert up.t_s[0] == 0.0 and up.t_s[-1] == pytest.approx(0.4)
    assert np.all(np.diff(up.t_s) >= 0)
    before = up.t_s < 0.2
    after = up.t_s > 0.2
    assert np.allclose(up.upper_deg[before], 26.3)  # target + 5 % of 6°
    assert np.allclose(up.upper_deg[after], 26.12)  # band 2 % of 6°
    assert np.allclose(up.lower_deg[after], 25.88)
    # 10 % at the 20 ms delay limit, 90 % at 20 + 40 ms
    assert 20.6 in np.round(up.lower_deg, 9) and 25.4 in np.round(up.lower_deg, 9)
    assert np.any(np.isclose(up.t_s, 0.06))
    down = spec_envelope(26.0, 20.0)
    assert np.allclose(down.lower_deg[down.t_s < 0.2], 19.7)
    assert np.allclose(down.upper_deg[down.t_s > 0.2], 20.12)
    small = spec_envelope(10.0, 11.5)
    # band floor 0.09° is wider than 5 % of 1.5° (0.075°): overshoot bound still holds
    assert np.allclose(small.upper_deg[small.t_s > 0.2], 11.575)
    assert np.allclose(small.lower_deg[small.t_s > 0.2], 11.41)
    assert np.all(up.upper_deg >= up.lower_deg) and np.all(down.upper_deg >= down.lower_deg)
