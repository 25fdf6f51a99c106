import numpy as np
import pytest

from app.identification_runner import identify, tuned_law_from_identification
from core.battery import run_battery
from core.control.factory import to_physical_basis
from core.design.model import make_model
from core.plant import nominal_unit
from core.plant.linearize import linearize_discrete
from hardware.simulated import SimulatedThrottle


def test_basis_change_keeps_the_transfer_function_and_reaches_the_template():
    unit = nominal_unit()
    lin = linearize_discrete(unit, 20.0)
    template = make_model(lin.A, lin.B, lin.C, 0.0, 1e-3)
    # the same system in a scrambled basis
    rng = np.random.default_rng(3)
    T = rng.normal(size=(3, 3)) + 3 * np.eye(3)
    scrambled = make_model(T @ lin.A @ np.linalg.inv(T), T @ lin.B, lin.C @ np.linalg.inv(T))
    back = to_physical_basis(scrambled, template)
    w = np.logspace(0, 3, 20)
    assert np.allclose(back.frequency_response(w), template.frequency_response(w), rtol=1e-8)
    assert np.allclose(back.A, template.A, atol=1e-8)
    assert np.allclose(back.B, template.B, atol=1e-10)


@pytest.mark.slow
def test_tuned_controller_from_the_identification_alone_runs_the_battery():
    """Models, edges, static map and friction all from the identification (never the
    unit's parameters). Measured on noise seeds 0-5: 14, 15, 15, 14, 14, 14 of 16; the
    above and below groups pass on seeds 0, 1, 2 and 4 (on 3 and 5, 20->22's step time
    is 20.7 and 20.2 ms against 20); the misses are through the dead-zone, mostly
    19.5->16's step time (about 50 ms against 40: the identified inverse model crosses
    the preloads later than the unit's own)."""
    unit = nominal_unit()
    result = identify(SimulatedThrottle(unit, seed=1), seed=0)
    law = tuned_law_from_identification(result)
    res = run_battery(SimulatedThrottle(unit, seed=0), law)
    fails = [s.to_dict()["fails"] for s in res.steps]
    assert res.group_passed("above"), fails
    assert res.group_passed("below"), fails
    assert res.passed >= 14, fails
