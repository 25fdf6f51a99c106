"""The tuned law with the measured armature current as the observer's second output."""

import dataclasses

import numpy as np
import pytest

from core.battery import run_battery
from core.control import DeadZone
from core.control.factory import make_law
from core.control.law import ControlLaw
from core.plant import nominal_unit
from hardware.simulated import SimulatedThrottle


def _law(temperature_c: float = 20.0, **changes: object) -> ControlLaw:
    unit = nominal_unit()
    scale = unit.resistance_at(temperature_c) / unit.resistance_ohm
    dz = DeadZone(unit.b_u_v * scale, unit.b_l_v * scale, unit.limp_home_deg)
    law = make_law("tuned-current", unit, dz, temperature_c=temperature_c)
    if changes:
        cfg = dataclasses.replace(law.config, **changes)
        law = ControlLaw(law.above, law.below, dz, cfg, inverse=law.inverse)
    return law


def test_the_two_output_observer_is_stable_and_uses_the_current():
    law = _law()
    assert law.measures_current
    for j in range(2):
        a = law._phi[j]
        c = np.vstack([law._co[j], [0.0, 0.0, 1.0, 0.0]])
        gain = law._kkc[j].T
        # predictor form: the estimation error evolves with A - K·C
        assert np.max(np.abs(np.linalg.eigvals(a - gain @ c))) < 1.0
        assert np.any(np.abs(law._kkc[j, 1]) > 1e-3)  # the current innovation matters
    plain = _law(current_noise_a=0.0)
    assert not plain.measures_current
    assert not np.any(plain._kkc)


def _ripple(law: ControlLaw, with_current: bool, reference_deg: float) -> float:
    drv = SimulatedThrottle(nominal_unit(), seed=3)
    law.reset(drv.read().sensor1_deg)
    volts = []
    for k in range(1500):
        s = drv.read()
        v = law.update(s.sensor1_deg, reference_deg, s.current_a if with_current else None)
        drv.write(v)
        drv.step()
        if k >= 1000:
            volts.append(v)
    return float(np.std(volts))


def test_the_measured_current_quiets_the_voltage_at_rest():
    """At rest above the dead-zone the angle noise alone drives the angle-only observer's
    voltage; with the current measured the ripple drops."""
    quiet = _ripple(_law(), True, 25.0)
    noisy = _ripple(_law(), False, 25.0)  # no reading: the angle-only gains
    assert quiet < 0.3 * noisy, (quiet, noisy)


def test_without_a_current_reading_the_law_falls_back_to_the_angle_only_gains():
    law = _law()
    drv = SimulatedThrottle(nominal_unit(), seed=1)
    law.reset(drv.read().sensor1_deg)
    for _ in range(800):
        v = law.update(drv.read().sensor1_deg, 30.0)  # no current_a
        assert np.isfinite(v)
        drv.write(v)
        drv.step()
    assert abs(drv.true_angle_deg - 30.0) < 0.3


def test_the_current_observer_needs_the_physical_basis_and_an_inverse():
    law = _law()
    cfg = dataclasses.replace(law.config, trajectory_rad_s=0.0)
    with pytest.raises(ValueError, match="current_noise_a"):
        ControlLaw(law.above, law.below, law.dead_zone, cfg)


@pytest.mark.slow
@pytest.mark.parametrize(("seed", "temperature_c"), [(0, 20.0), (1, 120.0), (2, -40.0)])
def test_the_tuned_law_passes_hot_and_cold(seed, temperature_c):
    """Seeds 0-9 measured: 20 °C 156/160, 120 °C 157/160, -40 °C 147/160."""
    law = _law(temperature_c)
    drv = SimulatedThrottle(nominal_unit(), seed=seed, temperature_c=temperature_c)
    res = run_battery(drv, law)
    fails = [
        (s.from_deg, s.to_deg, s.to_dict()["fails"]) for s in res.steps if not s.metrics.passed
    ]
    if temperature_c == 20.0:
        assert res.passed == 16, fails
    assert res.group_passed("above"), fails
    assert res.passed >= 14, fails
