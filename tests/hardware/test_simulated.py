import numpy as np
import pytest

from hardware import DriverDisabledError, FaultFlag, SimulatedThrottle, driver_class
from hardware.fidelity import full_check, sweep_check


def _trace(seed: int, n: int = 500) -> list[tuple[float, float]]:
    sim = SimulatedThrottle("spread:1:3", seed=seed)
    out = []
    for k in range(n):
        s = sim.read()
        out.append((s.sensor1_v, s.sensor2_v))
        sim.write(1.5 if k > 50 else 0.0)
        sim.step()
    return out


def test_one_conversion_per_sample():
    sim = SimulatedThrottle(seed=3)
    a, b = sim.read(), sim.read()
    assert (a.sensor1_v, a.sensor2_v) == (b.sensor1_v, b.sensor2_v)
    sim.step()
    c = sim.read()
    assert (c.sensor1_v, c.sensor2_v) != (a.sensor1_v, a.sensor2_v)


def test_same_seed_same_trace_bit_for_bit():
    assert _trace(4) == _trace(4)
    assert _trace(4) != _trace(5)


def test_registry_knows_the_simulator():
    assert driver_class("simulated") is SimulatedThrottle
    with pytest.raises(KeyError, match="known drivers"):
        driver_class("nope")


def test_quantisation_step_is_range_over_4096():
    sim = SimulatedThrottle(seed=1)
    values = []
    for _ in range(2000):
        values.append(sim.read().sensor1_v)
        sim.step()
    values = np.array(values)
    lsb = 20.0 / 4096
    steps = np.diff(np.unique(values))
    assert np.min(steps) == pytest.approx(lsb, rel=1e-9)
    counts = (values + 10.0) / lsb
    assert np.allclose(counts, np.round(counts), atol=1e-6)


def test_noise_amplitude_is_about_005_deg():
    sim = SimulatedThrottle(seed=2)
    for _ in range(300):
        sim.read()
        sim.step()
    readings = []
    for _ in range(5000):
        readings.append(sim.read().sensor1_deg)
        sim.step()
    theta = np.array(readings)
    dev = theta - np.median(theta)
    amplitude = np.percentile(np.abs(dev), 99.7)
    assert 0.035 <= amplitude <= 0.08
    quiet = SimulatedThrottle(seed=2, noise=False)
    assert np.ptp([quiet.read().sensor1_deg for _ in range(100)]) == 0.0


def test_sensors_have_opposite_slopes_and_agree():
    sim = SimulatedThrottle(noise=False)
    a = sim.read()
    for _ in range(1500):
        sim.write(1.5)
        sim.step()
    b = sim.read()
    assert (b.sensor1_v - a.sensor1_v) > 0 > (b.sensor2_v - a.sensor2_v)
    assert b.sensor1_deg == pytest.approx(b.sensor2_deg, abs=0.05)
    assert b.sensor1_deg == pytest.approx(sim.true_angle_deg, abs=0.05)


def test_disabled_driver_refuses_writes_and_returns_to_limp_home():
    sim = SimulatedThrottle(noise=False, start_deg=60.0)
    sim.disable()
    with pytest.raises(DriverDisabledError):
        sim.write(1.0)
    for _ in range(1000):
        sim.step()
    s = sim.read()
    assert s.faults & FaultFlag.DRIVER_DISABLED
    assert abs(s.sensor1_deg - 17.5) < 0.2


def test_write_returns_the_applied_voltage():
    sim = SimulatedThrottle()
    assert sim.write(20.0) == 12.0
    sim.drop_supply(6.0)
    assert sim.write(20.0) == 6.0
    assert sim.read().faults & FaultFlag.SUPPLY_LOW


def test_sensor_faults_show_in_the_readings():
    sim = SimulatedThrottle(noise=False)
    ok = sim.read()
    assert ok.faults == FaultFlag.NONE
    sim.inject_sensor_fault(1, "open")
    s = sim.read()
    assert s.sensor1_v == pytest.approx(-10.0) and s.faults & FaultFlag.SENSOR1_OUT_OF_RANGE
    assert s.sensor2_v == ok.sensor2_v
    sim.clear_faults()
    sim.inject_sensor_fault(2, "short")
    s = sim.read()
    assert s.sensor2_v > 9.9 and s.faults & FaultFlag.SENSOR2_OUT_OF_RANGE
    sim.clear_faults()
    sim.inject_sensor_fault(1, "drift", rate_v_per_s=1.0)
    for _ in range(500):
        sim.step()
    s = sim.read()
    assert s.sensor1_deg - s.sensor2_deg == pytest.approx(0.5 * 4.92, abs=0.05)


def test_jam_and_broken_spring():
    sim = SimulatedThrottle(noise=False)
    for _ in range(800):
        sim.write(1.4)
        sim.step()
    sim.jam()
    held = sim.true_angle_deg
    for _ in range(500):
        sim.write(-3.0)
        sim.step()
    assert sim.true_angle_deg == held
    broken = SimulatedThrottle(noise=False, start_deg=40.0)
    broken.break_spring("upper")
    broken.disable()
    for _ in range(2000):
        broken.step()
    # without the closing spring the plate no longer returns to limp-home
    assert broken.true_angle_deg > 30.0


def test_engine_vibration_breaks_static_friction():
    # with stiction alone the plate stops short of the static map; vibration lets it in
    still = SimulatedThrottle(noise=False)
    shaken = SimulatedThrottle(noise=False)
    shaken.set_engine_vibration(0.4)
    v = -1.8
    for sim in (still, shaken):
        sim.run_open_loop(np.full(2000, v))
    target = still.model.static_angle_deg(v)
    assert abs(shaken.true_angle_deg - target) < abs(still.true_angle_deg - target)


@pytest.mark.slow
def test_fidelity_of_the_nominal_unit():
    r = full_check("nominal")
    assert abs(r.limp_home_deg - 17.5) <= 0.1
    assert r.b_u_v == pytest.approx(1.05, rel=0.05)
    assert r.b_l_v == pytest.approx(-1.20, rel=0.05)
    assert 0.85 * 95 <= r.gain_above_deg_per_v <= 1.15 * 100
    assert 0.85 * 13 <= r.gain_below_deg_per_v <= 1.15 * 15
    assert r.fr_above_max_db <= 2 and r.fr_above_max_deg <= 15
    assert r.fr_below_max_db <= 2 and r.fr_below_max_deg <= 15
    assert r.breakaway_above_v == pytest.approx(0.046, rel=0.2)
    assert r.stop_above_v == pytest.approx(0.034, rel=0.2)
    assert r.breakaway_below_v == pytest.approx(0.31, rel=0.2)
    assert r.stop_below_v == pytest.approx(0.22, rel=0.2)
    assert r.return_to_limp_home_s <= 1.0


def test_hot_unit_gains_fall_as_resistance_implies():
    cold = sweep_check("nominal", temperature_c=20.0)
    hot = sweep_check("nominal", temperature_c=120.0)
    assert hot.gain_above_deg_per_v / cold.gain_above_deg_per_v == pytest.approx(1 / 1.39, rel=0.05)
    assert hot.gain_below_deg_per_v / cold.gain_below_deg_per_v == pytest.approx(1 / 1.39, rel=0.08)
    assert hot.b_u_v / cold.b_u_v == pytest.approx(1.39, rel=0.05)
