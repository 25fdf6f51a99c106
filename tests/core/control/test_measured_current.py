"""The tuned law with the measured armature current as the observer's second output."""

import numpy as np
import pytest

from core.battery import run_battery
from core.control import DeadZone
from core.control.factory import make_law
from core.plant import nominal_unit
from hardware.simulated import SimulatedThrottle


def _law(name: str = "tuned-current", temperature_c: float = 20.0):
    unit = nominal_unit()
    scale = unit.resistance_at(temperature_c) / unit.resistance_ohm
    dz = DeadZone(unit.b_u_v * scale, unit.b_l_v * scale, unit.limp_home_deg)
    return unit, make_law(name, unit, dz, temperature_c=temperature_c)


def test_the_two_output_observer_is_stable_and_uses_the_current():
    _, law = _law()
    for j in range(2):
        a = law._phi[j]
        c = np.vstack([law._co[j], [0.0, 0.0, 1.0, 0.0]])
        gain = law._kkc[j].T
        # predictor form: the estimation error evolves with A - K·C
        assert np.max(np.abs(np.linalg.eigvals(a - gain @ c))) < 1.0
        assert np.any(np.abs(law._kkc[j, 1]) > 1e-3)  # the current innovation matters
    _, plain = _law("tuned")
    assert not np.any(plain._kkc)


def test_the_measured_current_quiets_the_voltage_at_rest():
    """At rest above the dead-zone the angle noise alone drives the voltage of the
    angle-only observer; with the current measured the voltage ripple drops."""
    ripple = {}
    for name in ("tuned", "tuned-current"):
        unit, law = _law(name)
        drv = SimulatedThrottle(unit, seed=3)
        law.reset(drv.read().sensor1_deg)
        volts = []
        for k in range(1500):
            s = drv.read()
            v = law.update(s.sensor1_deg, 25.0, s.current_a)
            drv.write(v)
            drv.step()
            if k >= 1000:
                volts.append(v)
        ripple[name] = float(np.std(volts))
    assert ripple["tuned-current"] < 0.3 * ripple["tuned"], ripple


def test_without_a_current_reading_the_law_falls_back_to_the_angle_only_gains():
    unit, law = _law()
    drv = SimulatedThrottle(unit, seed=1)
    law.reset(drv.read().sensor1_deg)
    for _ in range(800):
        v = law.update(drv.read().sensor1_deg, 30.0)  # no current_a
        assert np.isfinite(v)
        drv.write(v)
        drv.step()
    assert abs(drv.true_angle_deg - 30.0) < 0.3


@pytest.mark.slow
@pytest.mark.parametrize(("seed", "temperature_c"), [(0, 20.0), (1, 20.0), (2, -40.0)])
def test_tuned_current_passes_the_above_and_below_groups(seed, temperature_c):
    unit, law = _law(temperature_c=temperature_c)
    drv = SimulatedThrottle(unit, seed=seed, temperature_c=temperature_c)
    res = run_battery(drv, law)
    fails = [
        (s.from_deg, s.to_deg, s.to_dict()["fails"]) for s in res.steps if not s.metrics.passed
    ]
    assert res.group_passed("above") and res.group_passed("below"), fails
    assert res.passed >= 14, fails
