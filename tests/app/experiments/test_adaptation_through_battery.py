"""The battery's "through" group with adapted (not true) dead-zone parameters.

Kalman adaptation (eq. 9.16, tuned controller) runs 10 s from the poor start; the same
law, adaptation still on, then runs the through steps; and a fresh tuned law given the
adapted estimates (what an approved parameter set runs) runs them too. The reference is
the same controller given the unit's true edges and position, on the same seed.
"""

import pytest

from app.experiments.adaptation import run_adaptation
from app.experiments.battery import run_battery
from core.battery import select_steps
from core.control.factory import make_law
from core.plant import nominal_unit
from hardware.simulated import SimulatedThrottle

STEPS = select_steps(("through",))


@pytest.fixture(scope="module")
def runs():
    unit = nominal_unit()
    # the adaptation and both laws on the unit's own physics: the estimates alone differ
    # the fixed wave these figures were measured with: the tuned law's 19.5→16 step time
    # moves with hundredths of a degree of the position estimate, so another wave (a
    # different noise draw) moves this one seed's result (an issue of its own)
    run = run_adaptation(
        unit, "kalman", duration_s=10.0, controller="tuned", physics="truth",
        low_deg=14.0, high_deg=21.0,
    )  # fmt: skip
    adapted = run_battery(SimulatedThrottle(unit, seed=3), run.law, steps=STEPS)
    frozen_law = make_law("tuned", unit, run.final)
    frozen = run_battery(SimulatedThrottle(unit, seed=3), frozen_law, steps=STEPS)
    true_law = make_law("tuned", unit, run.truth)
    true = run_battery(SimulatedThrottle(unit, seed=3), true_law, steps=STEPS)
    return adapted, frozen, true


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
    adapted, frozen, true = runs
    big = {(12.0, 24.0), (24.0, 12.0), (14.0, 20.0), (16.0, 19.5)}
    for result in (adapted, frozen):
        for s in result.steps:  # the adapted edges and position leave no steady-state error
            assert "ss_error_pct" not in {f["item"] for f in s.metrics.to_dict()["fails"]}
        for a, t in zip(result.steps, true.steps, strict=True):
            if (a.from_deg, a.to_deg) in big:
                assert t.metrics.passed and a.metrics.passed, a.to_dict()["fails"]
    assert true.passed == len(STEPS)
    assert frozen.passed >= len(STEPS) - 1


@pytest.mark.slow
def test_adapted_run_passes_every_item_the_true_parameter_run_passes(runs):
    """Measured on seed 3: with the adapted estimates (b_u +1.1 %, b_l -1.7 %, position
    -0.03°) the fresh law passes all six through steps, as with the true values."""
    _, frozen, true = runs
    assert _items(true) <= _items(frozen)
    assert frozen.passed == len(STEPS), [s.to_dict()["fails"] for s in frozen.steps]
