"""The supervisor's state machine against hand-made sample streams with known timing."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.safety import SafetyConfigError, SafetyFault, Supervisor, SupervisorConfig

H = 1e-3


def _feed(sup: Supervisor, s1, s2, ref=math.nan, volts=0.0, closed=False, bus=None):  # type: ignore[no-untyped-def]
    """Run the samples; returns (first tick each bit was confirmed, assumed bits per tick)."""
    first: dict[SafetyFault, int] = {}
    assumed = []
    n = len(s1)
    refs = np.broadcast_to(ref, (n,))
    bus = np.zeros(n, dtype=bool) if bus is None else bus
    for k in range(n):
        new = sup.check(float(s1[k]), float(s2[k]), float(refs[k]), volts, closed, bool(bus[k]))
        assumed.append(sup.assumed)
        for f in SafetyFault:
            if f and new & f and f not in first:
                first[f] = k
    return first, assumed


def test_healthy_noisy_sensors_never_fault() -> None:
    rng = np.random.default_rng(1)
    theta = np.concatenate([np.linspace(-0.5, 90.0, 3000), np.linspace(90.0, -0.5, 3000)])
    s1 = theta + rng.normal(0, 0.05 / 3, theta.size)
    s2 = theta + rng.normal(0, 0.05 / 3, theta.size)
    sup = Supervisor()
    first, assumed = _feed(sup, s1, s2)
    assert first == {} and not any(assumed) and sup.confirmed == 0


def test_open_sensor_is_assumed_at_once_and_confirmed_after_5_ms() -> None:
    s1 = np.full(50, 20.0)
    s2 = np.full(50, 20.0)
    # sensor 1 open: its wiper reads the ADC's lower rail, -10 V; with the nominal
    # scaling (offset -8.8984 V, 1/4.92 V/deg) that is (-10 + 8.8984) * 4.92 deg
    s1[10:] = (-10.0 + 8.8984) * 4.92
    sup = Supervisor()
    first, assumed = _feed(sup, s1, s2)
    both = SafetyFault.SENSOR_RANGE | SafetyFault.PLAUSIBILITY
    assert assumed[10] == both  # assumed on the first faulty sample
    assert all(a == both for a in assumed[10:15])
    assert first == {SafetyFault.SENSOR_RANGE: 15, SafetyFault.PLAUSIBILITY: 15}
    assert (15 - 10) * H == pytest.approx(5e-3)  # confirmed 5 ms after the onset
    assert sup.first_confirmed_tick == 15
    assert "s1=-5.42" in sup.describe(sup.confirmed)


def test_a_glitch_shorter_than_the_debounce_is_not_a_fault() -> None:
    s1 = np.full(40, 30.0)
    s2 = np.full(40, 30.0)
    s2[10:15] = 50.0  # five samples of disagreement: assumed, never confirmed
    s2[20:26] = 50.0  # six samples: confirmed on the sixth
    first, assumed = _feed(Supervisor(), s1, s2)
    assert assumed[10] == SafetyFault.PLAUSIBILITY and assumed[16] == 0
    assert first == {SafetyFault.PLAUSIBILITY: 25}


def test_drift_is_confirmed_when_the_disagreement_passes_5_percent_of_range() -> None:
    # sensor 2 drifts at 0.5 V/s; its slope is 1/4.92 V/deg, so 2.46 deg/s
    n = 3000
    t = np.arange(n) * H
    s1 = np.full(n, 25.0)
    s2 = 25.0 + 0.5 * 4.92 * t
    first, _ = _feed(Supervisor(), s1, s2)
    limit_deg = 0.05 * (90.0 + 0.5)  # 5 % of the range -0.5..90 deg
    onset = int(np.floor(limit_deg / (0.5 * 4.92) / H)) + 1  # first sample beyond it
    assert first == {SafetyFault.PLAUSIBILITY: onset + 5}


def test_jam_needs_closed_loop_and_more_than_one_second_of_error() -> None:
    n = 2500
    s = np.full(n, 17.5)
    ref = np.full(n, 40.0)  # error 22.5 deg > 10 %angle = 9 deg
    first, _ = _feed(Supervisor(), s, s, ref=ref, volts=5.0, closed=False)
    assert first == {}  # open loop: no jam
    ref[:500] = 20.0  # small error first
    sup = Supervisor()
    first, _ = _feed(sup, s, s, ref=ref, volts=5.0, closed=True)
    assert first == {SafetyFault.JAM: 500 + 1000}  # 1001 samples span 1 s
    assert "jam: |r - theta| = 22.50 deg > 9 deg" in sup.describe(SafetyFault.JAM)


def test_an_error_just_below_10_percent_angle_is_not_a_jam() -> None:
    s = np.full(3000, 20.0)
    first, _ = _feed(Supervisor(), s, s, ref=20.0 + 8.99, closed=True)
    assert first == {}


def test_bus_and_limits_are_confirmed_at_once_and_latch() -> None:
    s = np.full(20, 30.0)
    bus = np.zeros(20, dtype=bool)
    bus[7] = True
    sup = Supervisor()
    first, _ = _feed(sup, s, s, bus=bus)
    assert first == {SafetyFault.BUS: 7}
    assert sup.confirmed == SafetyFault.BUS  # latched after the bus recovered
    sup2 = Supervisor()
    assert sup2.check(30.0, 30.0, 95.0, 1.0, True, False) == SafetyFault.REFERENCE_LIMIT
    assert sup2.check(30.0, 30.0, 30.0, 12.5, True, False) == SafetyFault.VOLTAGE_LIMIT
    assert sup2.check(30.0, 30.0, 30.0, math.nan, True, False) == 0  # already latched
    assert "voltage_v=12.5" in sup2.describe(SafetyFault.VOLTAGE_LIMIT)
    sup2.reset()
    assert sup2.confirmed == 0 and sup2.check(30.0, 30.0, 30.0, 12.0, True, False) == 0


def test_overruns_more_than_three_in_a_row() -> None:
    sup = Supervisor()
    assert sup.report_overruns(3) == 0
    assert sup.report_overruns(4) == SafetyFault.OVERRUN
    assert sup.report_overruns(9) == 0  # latched, reported once
    assert "4 consecutive missed deadlines (> 3)" in sup.describe(SafetyFault.OVERRUN)


def test_nan_sensor_counts_as_out_of_range() -> None:
    s1 = np.full(10, math.nan)
    first, _ = _feed(Supervisor(), s1, np.full(10, 20.0))
    assert first[SafetyFault.SENSOR_RANGE] == 5


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("period_s", 0.0),
        ("debounce_s", -1.0),
        ("range_min_deg", 100.0),
        ("jam_error_deg", math.nan),
    ],
)
def test_bad_config_names_the_field(field: str, value: float) -> None:
    with pytest.raises(SafetyConfigError, match=field):
        SupervisorConfig(**{field: value})  # type: ignore[arg-type]


def test_derived_limits() -> None:
    cfg = SupervisorConfig()
    assert cfg.debounce_ticks == 5 and cfg.jam_ticks == 1000
    assert cfg.jam_error_deg == pytest.approx(9.0)
    assert cfg.disagreement_limit_deg == pytest.approx(4.525)
