"""The limp-home self-test on the simulated unit (motor off) and on broken ones."""

from __future__ import annotations

import pytest

from core.safety import LimpHomeTest, LimpHomeTestConfig, SafetyConfigError, SelfTestState
from hardware.simulated import SimulatedThrottle


def _run(drv: SimulatedThrottle, test: LimpHomeTest) -> SelfTestState:
    drv.disable()
    state = SelfTestState.RUNNING
    while state is SelfTestState.RUNNING:
        s = drv.read()
        state = test.update(s.sensor1_deg, s.sensor2_deg)
        drv.step()
    return state


@pytest.mark.parametrize("start_deg", [17.5, 60.0, 3.0])
def test_springs_bring_the_plate_home_within_a_second(start_deg: float) -> None:
    drv = SimulatedThrottle("nominal", seed=2, start_deg=start_deg)
    test = LimpHomeTest(LimpHomeTestConfig(limp_home_deg=drv.unit.limp_home_deg))
    assert _run(drv, test) is SelfTestState.PASSED
    res = test.result()
    assert res.passed and res.time_s < 1.0
    assert abs(drv.true_angle_deg - 17.5) < 1.0  # physics agrees: the plate is home
    if start_deg == 17.5:
        assert res.samples == 10  # settle time only


def test_a_jammed_plate_fails_with_the_reason() -> None:
    drv = SimulatedThrottle("nominal", seed=2, start_deg=40.0)
    drv.jam()
    test = LimpHomeTest(LimpHomeTestConfig(limp_home_deg=17.5))
    assert _run(drv, test) is SelfTestState.FAILED
    res = test.result()
    assert not res.passed and res.samples == 1001
    assert "plate is at 40.0" in res.reason and "limp-home 17.50" in res.reason


def test_a_broken_sensor_fails_even_if_the_other_reads_home() -> None:
    drv = SimulatedThrottle("nominal", seed=2)
    drv.inject_sensor_fault(2, "short")
    test = LimpHomeTest(LimpHomeTestConfig(limp_home_deg=17.5))
    assert _run(drv, test) is SelfTestState.FAILED
    assert "implausible" in test.result().reason


def test_a_wrong_configured_limp_home_fails() -> None:
    drv = SimulatedThrottle("nominal", seed=2)
    test = LimpHomeTest(LimpHomeTestConfig(limp_home_deg=20.0, band_deg=1.0))
    assert _run(drv, test) is SelfTestState.FAILED


def test_config_is_checked() -> None:
    with pytest.raises(SafetyConfigError, match="band_deg"):
        LimpHomeTestConfig(limp_home_deg=17.5, band_deg=0.0)
    with pytest.raises(SafetyConfigError, match="settle_s"):
        LimpHomeTestConfig(limp_home_deg=17.5, settle_s=2.0)
