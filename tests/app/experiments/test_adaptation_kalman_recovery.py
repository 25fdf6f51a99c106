"""Kalman adaptation's position recovery (``recover_position``) and what stays as it was."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from app.experiments.adaptation import POOR_START, run_adaptation, true_dead_zone
from core.control import DeadZone
from core.estimation import KalmanAdaptationConfig
from core.plant import draw_unit, nominal_unit

#: the estimates' history of two runs, taken on the kernel before position recovery
PINNED_OFF = "64e13e3601e61bae43bd1d7ad6f2589be45ce23f71182a23d1efcb83b52ac869"


def _history(run) -> np.ndarray:  # type: ignore[no-untyped-def]
    return np.asarray([[r["b_u_v"], r["b_l_v"], r["dzpos_deg"]] for r in run.history])


def test_without_recovery_the_kernel_is_bit_for_bit_as_before():
    h = hashlib.sha256()
    for unit, temp in ((nominal_unit(), 20.0), (draw_unit(0, 1), 120.0)):
        run = run_adaptation(
            unit, "kalman", POOR_START, duration_s=3.0, temperature_c=temp, history_every_s=0.01,
            physics="truth",  # the pin was taken on the unit's own models
            low_deg=14.0, high_deg=21.0,  # and on the fixed square wave of that time
        )  # fmt: skip
        h.update(_history(run).tobytes())
    assert h.hexdigest() == PINNED_OFF


def test_recovery_changes_nothing_when_the_position_is_within_the_window():
    unit = draw_unit(4242, 2)
    truth = true_dead_zone(unit, 20.0)
    start = DeadZone(1.5, -1.5, truth.dzpos_deg + 0.8)
    runs = [
        run_adaptation(unit, "kalman", start, duration_s=4.0, recover_position=on)
        for on in (False, True)
    ]
    assert np.array_equal(_history(runs[0]), _history(runs[1]))


@pytest.mark.slow
@pytest.mark.parametrize("offset_deg", [2.5, -2.5])
def test_a_position_2_5_deg_off_is_recovered(offset_deg):
    unit = draw_unit(4242, 0)  # a development unit
    truth = true_dead_zone(unit, 20.0)
    start = DeadZone(truth.b_u_v, truth.b_l_v, truth.dzpos_deg + offset_deg)
    off = run_adaptation(unit, "kalman", start, duration_s=10.0)
    assert off.converged_s is None  # the window around the estimate never sees a crossing
    assert off.final.dzpos_deg == start.dzpos_deg
    on = run_adaptation(unit, "kalman", start, duration_s=10.0, recover_position=True)
    assert on.converged_s is not None and on.converged_s < 10.0
    assert abs(on.final.dzpos_deg - truth.dzpos_deg) < 0.2


def test_recovery_speed_must_be_positive():
    with pytest.raises(ValueError, match="recover_speed_deg_per_s"):
        KalmanAdaptationConfig(recover_position=True, recover_speed_deg_per_s=0.0)


def _swing_state() -> np.ndarray:
    from core.estimation import kalman as K

    return np.zeros(K.N_S)


def _cross(s: np.ndarray, direction: float, at: float) -> bool:
    from core.estimation import kalman as K

    s[K.S_RC_POS] = at
    return bool(K._swing_ended(direction, s))


def test_of_a_swings_crossings_the_one_nearest_the_other_direction_counts():
    """Up swings cross at 16.4 (the plate) and 19.4 (the law braking on the wrong side),
    down swings at 17.0 (the law's compensation switching at a wrong estimate) and 16.3
    (the plate): the means must come from the plate's crossings."""
    from core.estimation import kalman as K

    s = _swing_state()
    UP, DOWN = -1.0, 1.0
    for _ in range(3):
        _cross(s, UP, 16.4)
        _cross(s, UP, 19.4)
        _cross(s, DOWN, 17.0)
        _cross(s, DOWN, 16.3)
    _cross(s, UP, 16.4)  # ends the last down swing
    assert s[K.S_RC_NUP] == 3 and s[K.S_RC_NDN] == 3
    assert s[K.S_RC_UP] == pytest.approx(16.4) and s[K.S_RC_DN] == pytest.approx(16.3)


def test_a_second_crossing_in_the_same_swing_ends_nothing():
    s = _swing_state()
    assert not _cross(s, -1.0, 16.0)  # the first swing begins
    assert not _cross(s, -1.0, 19.0)
    assert _cross(s, 1.0, 16.2)  # a down crossing ends the up swing


@pytest.mark.slow
def test_from_the_data_sheet_position_the_law_s_crossings_do_not_hold_the_estimate():
    """Development unit spread:0:2 (limp-home 16.36°) from (1.5 V, -1.5 V, 18.5°): every
    swing also crosses where the law switches sides; taken into the mean, those held the
    estimate at 18.1° after 10 s."""
    unit = draw_unit(0, 2)
    truth = true_dead_zone(unit, 20.0)
    run = run_adaptation(unit, "kalman", POOR_START, duration_s=10.0, recover_position=True)
    assert abs(run.final.dzpos_deg - truth.dzpos_deg) < 0.2
    assert run.converged_s is not None and run.converged_s < 10.0


def test_after_a_recovery_the_edges_start_again_from_the_given_ones():
    """Edge updates made around a wrong position are biased by the position error over
    the static gain; a recovery discards them."""
    from app.experiments.adaptation import (
        adapt,
        make_estimator,
        measure_resistance_ohm,
        resistance_temperature_c,
        square_wave,
    )
    from core.control.factory import make_law
    from core.plant.datasheet import type_datasheet
    from hardware.simulated import SimulatedThrottle

    unit = draw_unit(0, 1)  # a development unit, limp-home 18.36°
    truth = true_dead_zone(unit, 20.0)
    start = DeadZone(truth.b_u_v, truth.b_l_v, truth.dzpos_deg + 2.5)
    driver = SimulatedThrottle(unit, seed=1, temperature_c=20.0)
    known = type_datasheet()
    known_c = resistance_temperature_c(known, measure_resistance_ohm(driver))
    est = make_estimator("kalman", start, known, known_c, "9.16", recover_position=True)
    law = make_law("tuned", known, start, temperature_c=known_c)
    seen: list[tuple[float, float, float]] = []

    def watch(_k: int, _sample: object, _applied: float) -> None:
        if est.dzpos != (seen[-1][2] if seen else start.dzpos_deg):
            seen.append((est.b_u, est.b_l, est.dzpos))

    adapt(driver, law, est, 6000, square_wave(14.0, 21.0), watch)
    jumps = [e for e in seen if abs(e[2] - start.dzpos_deg) > 1.5]
    assert jumps, "the position was never recovered"
    b_u, b_l, _ = jumps[0]
    assert (b_u, b_l) == (start.b_u_v, start.b_l_v)
