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
