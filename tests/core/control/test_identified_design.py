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
    unit's parameters): measured 13, 14 and 14 of 16 on noise seeds 0-2, against 14, 15
    and 14 for the same controller given the unit's own physics."""
    unit = nominal_unit()
    result = identify(SimulatedThrottle(unit, seed=1), seed=0)
    law = tuned_law_from_identification(result)
    res = run_battery(SimulatedThrottle(unit, seed=0), law)
    assert res.group_passed("above"), [s.to_dict()["fails"] for s in res.steps]
    assert res.passed >= 13, [s.to_dict()["fails"] for s in res.steps]
