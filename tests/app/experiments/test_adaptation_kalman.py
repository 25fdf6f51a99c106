"""Kalman dead-zone adaptation (eqs. 9.14-9.16) in the closed loop on the simulator."""

import pytest

from app.experiments.adaptation import run_adaptation
from core.control import DeadZone
from core.plant import nominal_unit

POOR = DeadZone(1.5, -1.5, 18.5)


def _within(run, edge_tol=0.05, dz_tol=0.2):
    t, f = run.truth, run.final
    assert f.b_u_v == pytest.approx(t.b_u_v, rel=edge_tol)
    assert f.b_l_v == pytest.approx(t.b_l_v, rel=edge_tol)
    assert f.dzpos_deg == pytest.approx(t.dzpos_deg, abs=dz_tol)


@pytest.mark.parametrize("controller", ["thesis", "tuned"])
def test_poor_initial_values_converge_within_10_s(controller):
    run = run_adaptation(nominal_unit(), "kalman", POOR, duration_s=10.0, controller=controller)
    _within(run)
    assert run.converged_s is not None and run.converged_s <= 10.0
    c = run.estimator_object.confidence
    assert min(c.b_u, c.b_l, c.dzpos) == 1.0


@pytest.mark.slow
@pytest.mark.parametrize("temperature_c", [120.0, -40.0])
def test_adaptation_tracks_the_edges_at_temperature(temperature_c):
    unit = nominal_unit()
    run = run_adaptation(unit, "kalman", POOR, duration_s=12.0, temperature_c=temperature_c)
    factor = unit.resistance_at(temperature_c) / unit.resistance_ohm
    assert run.truth.b_u_v == pytest.approx(unit.b_u_v * factor)
    assert abs(factor - 1) > 0.2  # the edges moved by more than 20 % …
    _within(run)  # … and the estimates followed them


def test_eq_9_14_moves_the_edges_towards_the_truth():
    run = run_adaptation(
        nominal_unit(), "kalman", POOR, duration_s=8.0, controller="thesis", kalman_law="9.14"
    )
    t, f = run.truth, run.final
    assert abs(f.b_u_v - t.b_u_v) < abs(POOR.b_u_v - t.b_u_v) / 3
    assert abs(f.b_l_v - t.b_l_v) < abs(POOR.b_l_v - t.b_l_v) / 3
    assert abs(f.dzpos_deg - t.dzpos_deg) < abs(POOR.dzpos_deg - t.dzpos_deg)


@pytest.mark.parametrize("temperature_c", [20.0, 120.0])
def test_started_on_the_truth_a_spread_unit_stays_there(temperature_c):
    """spread:0:1's lower gain is far from the thesis model's; with the thesis gain the
    lower edge walked ~6 % away from the truth whatever the temperature."""
    from core.plant import draw_unit

    unit = draw_unit(0, 1)
    truth = run_adaptation(unit, "kalman", POOR, duration_s=0.1).truth  # just the truth
    factor = unit.resistance_at(temperature_c) / unit.resistance_ohm
    start = DeadZone(truth.b_u_v * factor, truth.b_l_v * factor, truth.dzpos_deg)
    # the estimator's own behaviour on the unit's true models: a labelled comparison
    run = run_adaptation(unit, "kalman", start, duration_s=10.0, temperature_c=temperature_c,
                         seed=5, physics="truth")  # fmt: skip
    _within(run)


@pytest.mark.parametrize(
    ("index", "controller", "seed"), [(7, "tuned", 7), (99, "tuned-current", 9999)]
)
def test_a_rest_near_the_dead_zone_does_not_pull_the_position_estimate(index, controller, seed):
    """At −40 °C spread:0:7's limp-home is at 16.4°, 2.4° above the square wave's low
    rest (the drive's burst at the start of a step); spread:0:99's at 18.7°, 2.3° below
    its high rest (settling swings there). Before the window fix spread:0:7 ended 0.46 deg
    off; before the arrival fix spread:0:99 ended 1.05 deg off."""
    from core.plant import draw_unit

    unit, temp = draw_unit(0, index), -40.0
    truth = run_adaptation(unit, "kalman", POOR, duration_s=0.1, temperature_c=temp).truth
    run = run_adaptation(unit, "kalman", truth, duration_s=10.0, controller=controller,
                         temperature_c=temp, seed=seed)  # fmt: skip
    assert abs(run.final.dzpos_deg - truth.dzpos_deg) < 0.25


@pytest.mark.parametrize("temperature_c", [-40.0, 120.0])
def test_the_data_sheet_law_takes_the_resistance_measured_on_the_unit(temperature_c):
    """The adaptation's law knows the type's data sheet, not the unit's temperature: the
    armature's resistance measured in the dead-zone puts the sheet at the temperature
    where its copper has that resistance."""
    from app.experiments.adaptation import measure_resistance_ohm, resistance_temperature_c
    from core.plant.datasheet import type_datasheet
    from hardware.simulated import SimulatedThrottle

    driver = SimulatedThrottle("nominal", seed=6, temperature_c=temperature_c)
    driver.enable()
    r = measure_resistance_ohm(driver)
    assert r == pytest.approx(driver.unit.resistance_at(temperature_c), rel=0.02)
    assert resistance_temperature_c(type_datasheet(), r) == pytest.approx(temperature_c, abs=6.0)
    assert resistance_temperature_c(type_datasheet(), None) == 20.0
