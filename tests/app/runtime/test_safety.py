"""The level-2 supervisor in the loop: every SPEC §6 fault injected in lockstep.

Each case asserts the detection time in samples (onset taken from the data or the
injection tick), that the motor is off from the detection on, that it stays off until
an operator reset, and that the reset works once the cause is gone. The realtime
watchdog and overrun reaction to a stopped worker is
``test_supervision.py::test_realtime_idle_lateness_and_the_watchdog_on_sigstop``.
"""

from __future__ import annotations

import pytest

from app.runtime import DriverSpec, RuntimeConfig, RuntimeStartError, UnitRuntime
from app.runtime import layout as L
from tests.reliability.faults import SCENARIOS

from .conftest import lockstep_config


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_injected_fault_is_detected_in_time_and_latches_motor_off(name: str) -> None:
    outcome = SCENARIOS[name]()
    n = outcome.detection_samples
    assert n is not None, f"{name}: {outcome.expected} never latched ({outcome.message})"
    assert outcome.min_samples <= n <= outcome.limit_samples, (name, n, outcome)
    assert outcome.detected_tick is not None and outcome.detected_tick <= outcome.kind_tick  # type: ignore[operator]
    assert outcome.motor_off_after, f"{name}: the motor was not off after the detection"
    assert outcome.stays_off, f"{name}: not off until reset, or the reset did not work"
    assert outcome.ok


def test_assumed_bits_and_first_tick_are_published() -> None:
    with UnitRuntime(lockstep_config()) as rt:
        rt.run_ticks(50)
        rt.request("inject", method="inject_sensor_fault", args=[2, "open"])
        rt.run_ticks(3)  # inside the debounce: assumed, not confirmed
        h = rt.segment.header
        assert int(h[L.H_SAFETY_ASSUMED]) != 0 and int(h[L.H_SAFETY_FIRST_TICK]) == -1
        st = rt.status()
        assert "SENSOR_RANGE" in st["assumed_faults"] and st["faults"] == 0
        rt.run_ticks(10)
        assert int(h[L.H_SAFETY_FIRST_TICK]) == 55  # onset tick 50 + 5 ms
        assert "SENSOR_RANGE" in rt.status()["fault_names"]
        rt.request("inject", method="clear_faults")
        rt.run_ticks(10)
        rt.reset_fault()
        assert int(h[L.H_SAFETY_FIRST_TICK]) == -1 and rt.status()["faults"] == 0


def test_limp_home_self_test_passes_and_is_reported() -> None:
    cfg = lockstep_config(limp_home_self_test=True)
    with UnitRuntime(cfg) as rt:
        assert rt.ready_info["self_test"]["passed"] is True
        assert int(rt.segment.header[L.H_SELF_TEST]) == 1


def test_a_plate_that_does_not_return_home_refuses_the_unit() -> None:
    cfg = RuntimeConfig(
        driver=DriverSpec(
            "tests.app.runtime.drivers:JammedSimulatedThrottle", {"start_deg": 40.0, "seed": 1}
        ),
        pacing="realtime",  # the self-test is on by default in realtime pacing
    )
    rt = UnitRuntime(cfg)
    try:
        with pytest.raises(RuntimeStartError, match=r"unit refused: limp-home self-test failed"):
            rt.start()
        assert not rt.is_alive() and int(rt.segment.header[L.H_SELF_TEST]) == 2
        assert int(rt.segment.header[L.H_SELF_TEST_US]) == 1_000_000  # it took the full 1 s
    finally:
        rt.close()


def test_a_wrong_configured_limp_home_refuses_the_unit() -> None:
    cfg = lockstep_config(limp_home_self_test=True, limp_home_deg=25.0)
    rt = UnitRuntime(cfg)
    try:
        with pytest.raises(RuntimeStartError, match=r"not within ±1 deg of limp-home 25.00"):
            rt.start()
    finally:
        rt.close()


def test_without_a_measured_limp_home_the_self_test_uses_the_data_sheet_not_the_simulator() -> None:
    """spread:0:12 rests at 18.74 deg. With no measured limp-home configured the test
    checks the data sheet's 17.5 deg within its manufacturing tolerance; the simulator's
    record of the unit is the truth, and the runtime never reads it."""
    cfg = RuntimeConfig(
        driver=DriverSpec("simulated", {"unit": "spread:0:12", "seed": 3}),
        pacing="lockstep",
        law=lockstep_config().law,
        limp_home_self_test=True,
    )
    with UnitRuntime(cfg) as rt:
        reason = rt.ready_info["self_test"]["reason"]
    assert "within ±2 deg of limp-home 17.50 deg" in reason, reason


def test_a_measured_limp_home_is_checked_with_the_tight_band() -> None:
    cfg = RuntimeConfig(
        driver=DriverSpec("simulated", {"unit": "spread:0:12", "seed": 3}),
        pacing="lockstep",
        law=lockstep_config().law,
        limp_home_self_test=True,
        limp_home_deg=18.7,
    )
    with UnitRuntime(cfg) as rt:
        assert "within ±1 deg of limp-home 18.70 deg" in rt.ready_info["self_test"]["reason"]
