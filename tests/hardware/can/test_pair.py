"""The CAN path against the direct simulated unit: same seed, same plate, and the path's
extra delay in samples; plus the driver's interface contract over CAN."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hardware.base import DriverDisabledError, FaultFlag, driver_class
from hardware.can import CanThrottleDriver, SimulatedCanThrottle, make_simulated_can_pair
from hardware.simulated import SimulatedThrottle

N = 400


def _direct(seed: int, voltages: np.ndarray, noise: bool = True) -> tuple[list, np.ndarray]:
    sim = SimulatedThrottle("nominal", seed=seed, noise=noise)
    samples, truth = [], []
    for v in voltages:
        samples.append(sim.read())
        sim.write(float(v))
        sim.step()
        truth.append(sim.true_angle_deg)
    return samples, np.array(truth)


def _over_can(seed: int, voltages: np.ndarray, noise: bool = True, **options: object):  # type: ignore[no-untyped-def]
    sim = SimulatedThrottle("nominal", seed=seed, noise=noise)
    driver, box = make_simulated_can_pair(sim, **options)  # type: ignore[arg-type]
    samples, truth = [], []
    for v in voltages:
        samples.append(driver.read())
        driver.write(float(v))
        driver.step()
        truth.append(box.sim.true_angle_deg)
    driver.close()
    return samples, np.array(truth)


def _extra_delay(direct: np.ndarray, can_path: np.ndarray, max_shift: int = 5) -> tuple[int, float]:
    """The shift d (samples) with can_path[k + d] == direct[k], and the residual [deg]."""
    errors = []
    for d in range(max_shift + 1):
        n = len(direct) - max_shift
        errors.append(float(np.max(np.abs(can_path[d : d + n] - direct[:n]))))
    best = int(np.argmin(errors))
    return best, errors[best]


def _constant(volts: float) -> np.ndarray:
    return np.full(N, volts)


@pytest.mark.parametrize("volts", [1.6, -2.0, 0.5])
def test_constant_voltage_moves_the_plate_exactly_as_the_direct_unit(volts: float) -> None:
    direct, direct_truth = _direct(7, _constant(volts))
    can, can_truth = _over_can(7, _constant(volts))
    # truth and every sensor reading bit for bit (12-bit counts cross the bus losslessly)
    assert np.array_equal(direct_truth, can_truth)
    assert abs(direct_truth[-1] - direct_truth[0]) > 1.0 or volts == 0.5  # it did move
    for a, b in zip(direct, can, strict=True):
        assert (a.sensor1_v, a.sensor2_v) == (b.sensor1_v, b.sensor2_v)
        assert (a.sensor1_deg, a.sensor2_deg) == (b.sensor1_deg, b.sensor2_deg)
        assert a.applied_v == b.applied_v
        assert a.t_s == pytest.approx(b.t_s, abs=1e-9)
        assert abs(a.current_a - b.current_a) <= 0.001 + 1e-12  # 2 mA per bit
        assert abs(a.supply_v - b.supply_v) <= 0.05 + 1e-12  # 100 mV per bit
        assert a.faults == b.faults == FaultFlag.NONE


def test_extra_delay_of_the_can_path_is_measured_in_samples() -> None:
    # a voltage programme that moves the plate both ways; noise off so that shifting a
    # trace is meaningful (noise is drawn per sample, not per angle)
    t = np.arange(N)
    volts = np.where(t < 150, 1.6, np.where(t < 300, -1.8, 0.0))
    _, direct = _direct(0, volts, noise=False)
    _, synchronous = _over_can(0, volts, noise=False)
    _, ticked = _over_can(0, volts, noise=False, command_latency_periods=1)
    d0, r0 = _extra_delay(direct, synchronous)
    d1, r1 = _extra_delay(direct, ticked)
    print(
        f"\nextra delay of the CAN path: {d0} samples (box applies on receipt), "
        f"{d1} samples (box applies at its next tick); residuals {r0:.2e}, {r1:.2e} deg"
    )
    assert (d0, d1) == (0, 1)
    assert r0 == 0.0 and r1 < 1e-9
    # and the shift search would see a wrong shift: the plate moves several degrees
    assert np.max(np.abs(np.diff(direct))) > 0.05


def test_write_saturates_quantises_and_reports_applied_volts() -> None:
    driver, box = make_simulated_can_pair("nominal", seed=1)
    assert driver.write(20.0) == 12.0  # the unit's limit
    assert driver.write(-20.0) == -12.0
    assert driver.write(1.23456) == 1.235  # what the frame carries (1 mV)
    driver.step()
    assert driver.read().applied_v == 1.235 == box.last_sample.applied_v  # type: ignore[union-attr]
    with pytest.raises(ValueError, match="NaN"):
        driver.write(math.nan)
    driver.close()


def test_disable_is_safe_state_on_the_box_and_write_then_raises() -> None:
    driver, box = make_simulated_can_pair("nominal", seed=1)
    driver.write(2.0)
    driver.step()
    assert box.motor_enabled
    driver.disable()
    driver.step()
    assert not box.motor_enabled and not box.safe  # motor off on request, not a fault
    assert driver.read().faults == FaultFlag.DRIVER_DISABLED
    with pytest.raises(DriverDisabledError):
        driver.write(1.0)
    for _ in range(10):  # keeps sending (enable=0) each period: no timeout on either side
        driver.step()
    assert not driver.fault_latched and not box.safe
    driver.enable()
    driver.write(1.0)
    driver.step()
    assert box.motor_enabled and driver.read().applied_v == 1.0
    driver.close()


def test_pairs_use_their_own_channels() -> None:
    a, _ = make_simulated_can_pair("nominal", seed=1)
    b, _ = make_simulated_can_pair("nominal", seed=1)
    assert a.channel != b.channel
    a.write(2.0)
    b.write(-2.0)
    for _ in range(50):
        a.step()
        b.step()
    assert a.read().sensor1_deg > 17.5 + 1 and b.read().sensor1_deg < 17.5 - 0.5
    assert a.frames_received == b.frames_received == 51
    a.close()
    b.close()


def test_registered_names() -> None:
    import hardware.can  # noqa: F401 - registers on import

    assert driver_class("can") is CanThrottleDriver
    assert driver_class("simulated-can") is SimulatedCanThrottle
    unit = driver_class("simulated-can")("spread:1:0", seed=2)  # type: ignore[call-arg]
    assert unit.read().faults == FaultFlag.NONE
    unit.close()


class _Clock:
    def __init__(self) -> None:
        self.t_s = 0.0

    def __call__(self) -> float:
        return self.t_s


def test_real_time_timeout_runs_on_the_injected_clock() -> None:

    from hardware.can.benchbox import SimulatedBenchBox
    from hardware.can.virtual import open_virtual_bus, virtual_channel_name

    channel = virtual_channel_name("rt")
    # listening before the box publishes; keeps the driver's stamps (its injected clock),
    # so the box's gap check does not depend on how fast this test runs
    driver_bus = open_virtual_bus(channel)
    box = SimulatedBenchBox(open_virtual_bus(channel), "nominal", max_age_periods=None)
    clock = _Clock()
    driver = CanThrottleDriver(driver_bus, clock=clock, connect_timeout_s=1.0)
    assert driver.read().faults == FaultFlag.NONE  # the initial status was waiting
    for _ in range(5):  # the box answers; time passes only on the injected clock
        clock.t_s += 1e-3
        driver.write(1.0)
        box.step()
        assert driver.read().faults == FaultFlag.NONE
    clock.t_s += 3.4e-3  # 3 periods + less than the jitter allowance: still fine
    assert not driver.read().faults & FaultFlag.BUS_TIMEOUT
    clock.t_s += 0.2e-3
    assert driver.read().faults & FaultFlag.BUS_TIMEOUT
    driver.close()
    box.close()
    driver_bus.shutdown()


def test_no_box_raises_not_connected() -> None:
    import can

    from hardware.base import NotConnectedError

    with pytest.raises(NotConnectedError, match="connect_timeout_s"):
        CanThrottleDriver(interface="virtual", channel="nobody-here", connect_timeout_s=0.05)
    _ = can  # python-can configures itself from the keyword arguments


def test_bus_comes_from_python_can_configuration(monkeypatch: pytest.MonkeyPatch) -> None:
    import can

    channel = "env-configured"
    monkeypatch.setenv("CAN_INTERFACE", "virtual")
    monkeypatch.setenv("CAN_CHANNEL", channel)
    listener = can.Bus(interface="virtual", channel=channel)
    driver = CanThrottleDriver()  # no arguments: python-can reads CAN_* (and its config file)
    driver.write(0.75)
    msg = listener.recv(timeout=1.0)
    assert msg is not None and msg.arbitration_id == 0x100
    assert driver.codec.decode_command(msg.data)[0].motor_voltage_v == 0.75
    driver.close()
    driver.close()  # idempotent
    listener.shutdown()


def test_simulated_can_takes_the_simulated_unit_options() -> None:
    unit = SimulatedCanThrottle("nominal", seed=3, noise=False, start_deg=40.0)
    sample = unit.read()
    assert abs(sample.sensor1_deg - 40.0) < 0.01  # one ADC step is ~0.024°
    assert not unit.sim.noise
    unit.close()
    unit.close()
