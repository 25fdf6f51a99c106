"""Commissioning from measurement alone: no law-building path reads the simulator's truth,
and the commissioned set runs the unit by itself."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest

import core.plant
import core.plant.dynamics
import core.plant.linearize
from app.experiments import commission
from app.experiments.adaptation import true_dead_zone
from app.experiments.battery import run_battery
from app.experiments.commission import adapted_battery
from app.services.activation import content_law
from app.services.activation import law_from_content as service_law
from app.services.laws import unit_law
from core.control.inverse import InverseModel
from core.control.spec import LawContentError, law_from_content
from core.plant import UnitParams, resolve_unit
from hardware.simulated import SimulatedThrottle
from tests.commissioned import commissioned_content


def _truth_raises(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every accessor of the simulator's truth a law could use raises from here on."""

    def refuse(*_a: Any, **_k: Any) -> Any:
        raise AssertionError("a law-building path read the simulator's truth")

    for module, name in (
        (core.plant, "resolve_unit"),
        (core.plant, "draw_unit"),
        (core.plant, "nominal_unit"),
        (core.plant.linearize, "linearize"),
        (core.plant.linearize, "linearize_discrete"),
    ):
        monkeypatch.setattr(module, name, refuse)
    monkeypatch.setattr(InverseModel, "from_unit", staticmethod(refuse))
    monkeypatch.setattr(core.plant.dynamics.PlantModel, "from_unit", staticmethod(refuse))
    monkeypatch.setattr(UnitParams, "resistance_at", refuse)
    monkeypatch.setattr(UnitParams, "volts", refuse)


@pytest.mark.slow
def test_commissioning_and_every_law_path_run_with_the_truth_out_of_reach(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    driver = SimulatedThrottle("spread:4:2", seed=3, temperature_c=-40.0)
    _truth_raises(monkeypatch)
    assert unit_law().dead_zone.dzpos_deg == 17.5  # a unit without a set: the data sheet
    result = commission(driver, adapt_s=2.0, verify=False)
    content = json.loads(json.dumps(result.content))  # what a store or an export keeps
    for build in (law_from_content, service_law, content_law):
        law = build(content)
        assert law.measures_current
    assert result.unit_time_s <= 30.0


def test_the_commissioned_model_is_the_units_own_within_its_spread() -> None:
    """Labelled comparison against the truth: what the bench measured on the nominal unit."""
    content = commissioned_content()
    pm, dz = content["physical_model"], content["dead_zone"]
    truth = resolve_unit("nominal")
    inv = InverseModel.from_unit(truth, 20.0)
    assert pm["resistance_ohm"] == pytest.approx(inv.resistance_ohm, rel=0.02)
    assert pm["inductance_h"] == pytest.approx(inv.inductance_h, rel=0.05)
    assert pm["torque_constant_nm_per_a"] == pytest.approx(inv.torque_constant_nm_per_a, rel=0.03)
    assert pm["inertia_kgm2"] == pytest.approx(inv.inertia_kgm2, rel=0.15)
    assert pm["damping_above_nms"] == pytest.approx(inv.damping_above_nms, rel=0.25)
    assert pm["friction_above_v"] == pytest.approx(inv.friction_above_v, rel=0.3)
    assert dz["overlap_band_deg"] == pytest.approx(inv.overlap_half_deg, abs=0.1)
    assert dz["b_u_v"] == pytest.approx(truth.b_u_v, rel=0.03)
    assert dz["b_l_v"] == pytest.approx(truth.b_l_v, rel=0.03)
    assert dz["limp_home_deg"] == pytest.approx(truth.limp_home_deg, abs=0.1)
    # the static map beyond the upper edge, 10 deg out, within 10 mV
    at = np.interp(10.0, pm["static_map_above_offsets_deg"], pm["static_map_above_rise_v"])
    true_at = np.interp(10.0, inv.rise_above_deg, inv.rise_above_v)
    assert at == pytest.approx(true_at, abs=0.01)


def test_a_set_rebuilt_on_another_station_drives_the_same_commands() -> None:
    """The content alone (through JSON) rebuilds a law that answers a recorded input with
    the same voltages, sample for sample, as the law the commissioning designed."""
    content = commissioned_content()
    original = law_from_content(content)
    rebuilt = law_from_content(json.loads(json.dumps(content)))
    driver = SimulatedThrottle("nominal", seed=9)
    # the recorded input: angles and currents (a third law, since a law keeps what it
    # learnt of the unit, such as the armature's resistance, across a reset)
    record = run_battery(driver, law_from_content(content))
    angles = np.concatenate([s.angle_deg for s in record.steps])
    rebuilt.reset(float(angles[0]))
    original.reset(float(angles[0]))
    refs = np.linspace(20.0, 30.0, angles.size)
    current = np.sin(np.arange(angles.size) / 50.0)
    a = [
        original.update(float(y), float(r), float(i))
        for y, r, i in zip(angles, refs, current, strict=False)
    ]
    b = [
        rebuilt.update(float(y), float(r), float(i))
        for y, r, i in zip(angles, refs, current, strict=False)
    ]
    assert a == b


def test_content_without_a_physical_model_names_the_field() -> None:
    content = commissioned_content()
    del content["physical_model"]
    with pytest.raises(LawContentError, match=r"content\.physical_model"):
        law_from_content(content)
    content = commissioned_content()
    content["physical_model"]["inertia_kgm2"] = -1.0
    with pytest.raises(LawContentError, match=r"content\.physical_model\.inertia_kgm2"):
        law_from_content(content)
    content = commissioned_content()
    content["controller"]["gains"]["above"]["state_feedback_gain"][0] *= 1.1
    with pytest.raises(LawContentError, match="state_feedback_gain"):
        law_from_content(content)


def test_the_cli_prints_every_stage_and_the_verification_battery(capsys: Any) -> None:
    from app.cli import main

    assert main(["commission", "--unit", "nominal", "--seed", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {s["stage"] for s in out["stages"]} >= {
        "calibration", "rest", "electrical", "static map above", "dynamics above",
        "static map below", "dynamics below", "design", "adaptation", "verification battery",
    }  # fmt: skip
    assert out["unit_time_s"] <= 30.0
    assert out["battery"]["total"] == 16 and out["battery"]["passed"] >= 15
    assert set(out["content"]) >= {"dead_zone", "physical_model", "controller", "evidence"}


def test_the_law_tracks_the_armature_resistance_a_temperature_changes() -> None:
    """A set commissioned at 20 °C, run at 120 °C with resistance tracking: the law's
    estimate of R follows the copper's rise (+0.39 %/K) from the current alone."""
    content = commissioned_content()
    content["controller"]["settings"]["track_resistance"] = True
    law = law_from_content(content)
    driver = SimulatedThrottle("nominal", seed=4, temperature_c=120.0)
    run_battery(driver, law, steps=(("above", 20.0, 30.0), ("below", 10.0, 8.0)))
    assert law.resistance_ratio == pytest.approx(1.0 + 0.0039 * 100.0, rel=0.02)


@pytest.mark.slow
@pytest.mark.parametrize("temperature_c", [-40.0, 120.0])
def test_a_set_commissioned_at_20_c_meets_the_battery_at_the_ends_of_the_range(
    temperature_c: float,
) -> None:
    """The set carries no temperature: the law follows the armature's resistance from
    the measured current and runs the design scheduled for it. Without the tracking the
    same set loses steps near the dead-zone at either end of the range."""
    content = commissioned_content()
    content["controller"].pop("gains", None)
    scores = {}
    for track in (True, False):
        content["controller"]["settings"]["track_resistance"] = track
        law = law_from_content(content)
        driver = SimulatedThrottle("nominal", seed=4, temperature_c=temperature_c)
        scores[track] = run_battery(driver, law).passed
        if track:
            true_ratio = driver.unit.resistance_at(temperature_c) / driver.unit.resistance_at(20.0)
            assert law.resistance_ratio == pytest.approx(true_ratio, rel=0.02)
    assert scores[True] == 16
    assert scores[False] < scores[True]


@pytest.mark.slow
@pytest.mark.parametrize("temperature_c", [-40.0, 120.0])
def test_a_tuned_set_commissioned_at_20_c_follows_the_temperature_through_its_adapted_edges(
    temperature_c: float,
) -> None:
    """No current signal: the set's adaptation runs (10 s, then through the battery),
    and its edges against the set's measure R. The law's model follows the copper and
    the estimator's static gain with it, so the edges stay on the truth through the
    battery; without the tracking the lower edge drifts 6-10 % at the battery's far
    rests. The angle-only law's battery hardly depends on its model's R once the edges
    are adapted (measured on noise seeds 4, 6, 8, 9: 120 °C 15, 14, 14, 15 tracking
    against 16, 15, 15, 15 without; -40 °C 12, 9, 9, 10 against 10 on each)."""
    content = commissioned_content(controller="tuned")
    assert content["controller"]["settings"]["track_resistance_from_edges"]
    content["controller"].pop("gains", None)
    runs = {}
    for track in (True, False):
        content["controller"]["settings"]["track_resistance_from_edges"] = track
        driver = SimulatedThrottle("nominal", seed=4, temperature_c=temperature_c)
        law, battery = adapted_battery(driver, content)
        # the simulator's edges and resistance at the temperature: labelled truth
        truth = true_dead_zone(driver.unit, temperature_c)
        est = law.dead_zone
        worst = max(abs(est.b_u_v / truth.b_u_v - 1), abs(est.b_l_v / truth.b_l_v - 1))
        runs[track] = (law.resistance_ratio, worst, battery.passed)
    true_ratio = driver.unit.resistance_at(temperature_c) / driver.unit.resistance_at(20.0)
    (ratio, worst, passed), (fixed_ratio, fixed_worst, fixed_passed) = runs[True], runs[False]
    assert ratio == pytest.approx(true_ratio, rel=0.03) and fixed_ratio == 1.0
    assert worst < 0.03 and worst < fixed_worst
    assert passed >= fixed_passed - 1
