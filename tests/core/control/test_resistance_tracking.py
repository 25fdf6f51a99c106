"""Following the armature resistance: the fit, the moments the law takes it, the
designs scheduled on it, and (without a current signal) the adapted edges as its
measure."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from core.control import DeadZone
from core.control import law as law_module
from core.control.resistance import (
    EdgeResistanceTracker,
    EdgeResistanceTracking,
    ResistanceTracker,
    ResistanceTracking,
)
from core.control.spec import (
    law_from_content,
    physical_model_from_content,
    preset_defaults,
    resistance_schedule,
    schedule_ratios,
    tuned_designs,
)

CONTENT = Path(__file__).parent / "pinned" / "pinned_content.json"


def _feed(tracker: ResistanceTracker, r_ohm: float, current_a: float, windows: int) -> None:
    """Still windows of a plate held with ``current_a`` through ``r_ohm``."""
    for _ in range(windows * tracker.cfg.window):
        tracker.update(20.0, current_a, r_ohm * current_a)


def test_still_windows_fit_the_resistance_and_the_prior_fades() -> None:
    tracker = ResistanceTracker(2.0)
    assert tracker.ratio == 1.0
    _feed(tracker, 1.6, 0.3, 40)
    assert tracker.windows == 40
    assert tracker.ratio == pytest.approx(0.8, rel=5e-3)


def test_windows_where_the_plate_moves_or_the_current_is_small_are_refused() -> None:
    tracker = ResistanceTracker(2.0)
    n = tracker.cfg.window
    for k in range(4 * n):  # a plate moving 0.1 deg per window
        tracker.update(20.0 + 0.1 * k / n, 0.3, 0.6)
    _feed(tracker, 1.0, 0.05, 4)  # below min_current_a
    assert tracker.windows == 0 and tracker.ratio == 1.0


def test_forgetting_follows_a_drift() -> None:
    tracker = ResistanceTracker(2.0, ResistanceTracking(memory_windows=20.0))
    _feed(tracker, 2.0, 0.3, 60)
    _feed(tracker, 2.6, 0.3, 100)
    assert tracker.ratio == pytest.approx(1.3, rel=0.01)


def test_the_law_takes_a_ratio_only_after_enough_windows_and_a_real_change() -> None:
    cfg = ResistanceTracking(min_windows=8, apply_step=0.01)
    tracker = ResistanceTracker(2.0, cfg)
    _feed(tracker, 1.5, 0.3, 7)
    assert tracker.take() is None  # 7 windows: not yet
    _feed(tracker, 1.5, 0.3, 1)
    taken = tracker.take()
    assert taken is not None and tracker.applied == taken
    _feed(tracker, 1.5, 0.3, 200)
    assert tracker.take() == pytest.approx(0.75, rel=1e-3)  # the prior's pull, gone
    _feed(tracker, 1.5 * 1.005, 0.3, 200)
    assert tracker.take() is None  # moved by less than apply_step
    _feed(tracker, 1.5 * 1.05, 0.3, 200)
    assert tracker.take() == pytest.approx(0.75 * 1.05, rel=2e-3)
    with pytest.raises(ValueError, match="positive"):
        ResistanceTracker(0.0)


def test_the_schedule_is_the_tuned_design_at_each_resistance() -> None:
    content = json.loads(CONTENT.read_text())
    inverse = physical_model_from_content(content)
    _, weights = preset_defaults("tuned-current")
    ratios = schedule_ratios()
    assert 1.0 in ratios and ratios[0] <= 0.6 and ratios[-1] >= 1.8
    schedule = resistance_schedule(inverse, weights, ratios=(0.8, 1.25))
    for ratio, above, below in schedule:
        want = tuned_designs(inverse.at_resistance_ratio(ratio), weights)
        np.testing.assert_allclose(above.L, want[0].L, rtol=1e-12)
        np.testing.assert_allclose(below.K, want[1].K, rtol=1e-12)
    scaled = inverse.at_resistance_ratio(1.25)
    assert scaled.resistance_ohm == pytest.approx(1.25 * inverse.resistance_ohm)
    assert scaled.rise_above_v[-1] == pytest.approx(1.25 * inverse.rise_above_v[-1])
    assert scaled.inertia_kgm2 == inverse.inertia_kgm2


def test_a_tracking_law_carries_a_design_per_scheduled_ratio() -> None:
    content = json.loads(CONTENT.read_text())
    content["controller"].pop("gains", None)
    content["controller"]["settings"]["track_resistance"] = True
    tracking = law_from_content(content)
    content["controller"]["settings"]["track_resistance"] = False
    fixed = law_from_content(content)
    assert fixed.resistance_schedule == ()
    assert len(tracking.resistance_schedule) == len(schedule_ratios())
    # the commissioned design runs first, bit for bit the law without tracking
    np.testing.assert_array_equal(tracking._ll, fixed._ll)
    np.testing.assert_array_equal(tracking._kkc, fixed._kkc)


def test_the_eigen_logarithm_is_scipys_for_a_sampled_plant() -> None:
    content = json.loads(CONTENT.read_text())
    content["controller"].pop("gains", None)
    law = law_from_content(content)
    phi = law._phi[0][:3, :3]
    np.testing.assert_allclose(
        law_module._eigen_log(phi), np.real(scipy.linalg.logm(phi)), atol=1e-12
    )
    # a defective matrix (one eigenvector) falls back to scipy's algorithm
    jordan = np.array([[0.9, 1.0], [0.0, 0.9]])
    np.testing.assert_allclose(
        law_module._eigen_log(jordan), np.real(scipy.linalg.logm(jordan)), atol=1e-12
    )


def test_the_adapted_edges_measure_the_resistance_when_both_sides_agree() -> None:
    tracker = EdgeResistanceTracker((1.0, -1.2))
    assert tracker.ratio(1.0, -1.2) == pytest.approx(1.0)
    # the geometric mean of the two sides' ratios
    assert tracker.ratio(1.36, -1.2 * 1.42) == pytest.approx(np.sqrt(1.36 * 1.42))
    # one side not yet adapted (still at the set's edge): no measurement
    assert tracker.ratio(1.39, -1.2) is None
    assert tracker.ratio(-0.1, -1.2) is None  # an edge that lost its sign
    lo, hi = EdgeResistanceTracking().bounds
    assert tracker.ratio(3.0, -3.6) == hi and tracker.ratio(0.2, -0.24) == lo
    with pytest.raises(ValueError, match="b_u > 0"):
        EdgeResistanceTracker((0.0, -1.2))
    with pytest.raises(ValueError, match="needs the trajectory law"):
        law_module.LawConfig(track_resistance_from_edges=True)


def test_the_law_takes_an_edge_ratio_only_on_a_real_change() -> None:
    tracker = EdgeResistanceTracker((1.0, -1.2), EdgeResistanceTracking(apply_step=0.03))
    assert tracker.take(1.02, -1.2 * 1.02) is None  # 2 %: within what the edges tell
    assert tracker.take(1.30, -1.2 * 1.30) == pytest.approx(1.30)
    assert tracker.applied == pytest.approx(1.30)
    assert tracker.take(1.31, -1.2 * 1.32) is None
    assert tracker.take(1.10, -1.2 * 1.10) == pytest.approx(1.10)


class _HotEdges:
    """An estimator whose edges are the set's times ``ratio`` (what a hot armature's
    adaptation finds), from the first tick on."""

    def __init__(self, edges: DeadZone, ratio: float) -> None:
        self.estimate = DeadZone(edges.b_u_v * ratio, edges.b_l_v * ratio, edges.dzpos_deg)

    def update(self, law: object, angle_deg: float, voltage_v: float) -> DeadZone:
        return self.estimate


def _angle_only_law(track: bool) -> law_module.ControlLaw:
    content = json.loads(CONTENT.read_text())
    content["controller"].pop("gains", None)
    content["controller"]["preset"] = "tuned"
    content["physical_model"]["current_measured"] = False
    settings = content["controller"]["settings"]
    for key in ("track_resistance", "current_noise_a", "torque_disturbance", "crossing_stop"):
        settings.pop(key, None)
    settings["track_resistance_from_edges"] = track
    return law_from_content(content)


def test_without_a_current_the_law_follows_the_edges_an_estimator_adapts() -> None:
    law = _angle_only_law(track=True)
    assert not law.measures_current and len(law.resistance_schedule) == len(schedule_ratios())
    r0 = float(law._tracking.model.p[law_module.M_R])
    law.reset(20.0)
    law.update(20.0, 20.0)
    assert law.resistance_ratio == 1.0  # no estimator: the set's edges are all it has
    law.estimator = _HotEdges(law.dead_zone, 1.35)
    law.update(20.0, 20.0)  # the estimator's edges arrive after this tick's voltage
    law.update(20.0, 25.0)  # a new step: the law takes the ratio
    assert law.resistance_ratio == pytest.approx(1.35)
    assert float(law._tracking.model.p[law_module.M_R]) == pytest.approx(1.35 * r0)
    assert law._scheduled[law._schedule_index][0] == pytest.approx(1.36, abs=0.05)
    assert law.dead_zone == law.estimator.estimate  # the estimator's edges, not rescaled


def test_an_angle_only_law_without_edge_tracking_keeps_its_model() -> None:
    law = _angle_only_law(track=False)
    assert law.resistance_schedule == ()
    law.reset(20.0)
    law.estimator = _HotEdges(law.dead_zone, 1.35)
    for reference in (20.0, 20.0, 25.0, 30.0):
        law.update(20.0, reference)
    assert law.resistance_ratio == 1.0
