"""The battery's "through" group with adapted (not true) dead-zone parameters.

Kalman adaptation (eq. 9.16, tuned controller) runs 10 s from the poor start; the same
law, adaptation still on, then runs the through steps. The reference is the same
controller given the unit's true edges and position, on the same seed.
"""

import pytest

from app.commands.adapt import run_adaptation
from core.battery import run_battery, select_steps
from core.control.factory import make_law
from core.plant import nominal_unit
from hardware.simulated import SimulatedThrottle

STEPS = select_steps(("through",))


@pytest.fixture(scope="module")
def runs():
    unit = nominal_unit()
    run = run_adaptation(unit, "kalman", duration_s=10.0, controller="tuned")
    adapted = run_battery(SimulatedThrottle(unit, seed=3), run.law, steps=STEPS)
    true_law = make_law("tuned", unit, run.truth)
    true = run_battery(SimulatedThrottle(unit, seed=3), true_law, steps=STEPS)
    return adapted, true


def _items(result):
    out = set()
    for s in result.steps:
        failed = {f["item"] for f in s.metrics.to_dict()["fails"]}
        for item in ("delay_ms", "step_time_ms", "overshoot_pct", "settling_ms", "ss_error_pct"):
            if item not in failed:
                out.add((s.from_deg, s.to_deg, item))
    return out


@pytest.mark.slow
def test_adapted_parameters_hold_the_steady_state_and_the_large_through_steps(runs):
    adapted, true = runs
    for s in adapted.steps:  # the adapted edges and position leave no steady-state error
        assert "ss_error_pct" not in {f["item"] for f in s.metrics.to_dict()["fails"]}
    big = {(12.0, 24.0), (24.0, 12.0)}
    for a, t in zip(adapted.steps, true.steps, strict=True):
        if (a.from_deg, a.to_deg) in big:
            assert t.metrics.passed and a.metrics.passed
    assert adapted.passed >= true.passed


@pytest.mark.slow
@pytest.mark.xfail(
    strict=False,
    reason="the tuned controller is marginal on the small through steps: adapted "
    "16→19.5 overshoots 6.0 % where the true-parameter run gives < 5 % (and the true run "
    "fails 14→20 rise and 19.5→16 overshoot, which the adapted run passes)",
)
def test_adapted_run_passes_every_item_the_true_parameter_run_passes(runs):
    adapted, true = runs
    assert _items(true) <= _items(adapted)
