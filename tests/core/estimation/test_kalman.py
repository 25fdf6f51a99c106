"""Kalman disturbance-observer adaptation (eq. 9.15/9.16) in the closed loop on the simulator."""

from typing import Any

import pytest

from core.control import DeadZone
from core.control.factory import make_law
from core.estimation import KalmanAdaptationConfig, KalmanDeadZoneEstimator
from core.plant import nominal_unit
from hardware.simulated import SimulatedThrottle

POOR = DeadZone(1.5, -1.5, 18.5)


def _adapt(controller, seconds, temperature_c=20.0):
    unit = nominal_unit()
    est = KalmanDeadZoneEstimator(POOR)
    law = make_law(controller, unit, POOR, temperature_c=temperature_c)
    law.estimator = est
    driver = SimulatedThrottle(unit, seed=1, temperature_c=temperature_c)
    law.reset(driver.read().sensor1_deg)
    for k in range(int(seconds * 1000)):
        r = 14.0 if (k // 500) % 2 == 0 else 21.0  # 1 Hz square wave through the dead-zone
        v = law.update(driver.read().sensor1_deg, r)
        driver.write(v)
        driver.step()
    return unit, est


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["thesis"])
def test_poor_initial_values_converge_within_10_s(controller):
    unit, est = _adapt(controller, 10.0)
    assert est.b_u == pytest.approx(unit.b_u_v, rel=0.05)
    assert est.b_l == pytest.approx(unit.b_l_v, rel=0.05)
    assert est.dzpos == pytest.approx(unit.limp_home_deg, abs=0.2)
    c = est.confidence
    assert min(c.b_u, c.b_l, c.dzpos) == 1.0


class _Law:
    region = "above"


def test_no_update_while_saturated_and_steps_are_bounded():
    cfg = KalmanAdaptationConfig()
    est = KalmanDeadZoneEstimator(POOR, cfg)
    law: Any = _Law()
    assert est.update(law, 25.0, cfg.voltage_limit_v) is None  # saturated: nothing moves
    assert est.estimate == POOR
    before = est.b_u
    for _ in range(10):
        est.update(law, 25.0, 1.0)
    assert 0 < abs(est.b_u - before) <= 10 * cfg.max_edge_step_v + 1e-12
    est.fault = True
    frozen = est.estimate
    est.update(law, 25.0, 1.0)
    assert est.estimate == frozen
