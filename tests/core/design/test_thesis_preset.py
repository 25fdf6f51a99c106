"""The thesis preset against what the thesis reports (§6.3: ≈ 4.4 dB, ≈ 300 rad/s)."""

from __future__ import annotations

import numpy as np
import pytest

from core.design import ControllerWeights, LqgWeights, design_lqg, preset

MODELS, WEIGHTS = preset("thesis")


def test_models_static_gains_match_spec():
    # SPEC §4: ≈ 95–100 °/V above and ≈ 13–15 °/V below near the dead-zone
    assert 85 < MODELS["above"].dc_gain() < 105
    assert 12 < MODELS["below"].dc_gain() < 16


def test_alpha_reading_matches_reported_gain_margin():
    above = design_lqg(MODELS["above"], WEIGHTS["above"])
    assert WEIGHTS["above"].controller.alpha == 1e5  # "10e4" in Matlab notation
    assert above.gain_margin_db == pytest.approx(4.4, abs=0.2)
    # the other reading (10⁴) is further from the thesis' 4.4 dB
    c = WEIGHTS["above"].controller
    alt = LqgWeights(ControllerWeights.make(c.Q1, c.Q2, c.Q12, c.q, 1e4), WEIGHTS["above"].observer)
    alt_gm = design_lqg(MODELS["above"], alt).gain_margin_db
    assert abs(alt_gm - 4.4) > abs(above.gain_margin_db - 4.4) + 0.2


@pytest.mark.parametrize("region", ["above", "below"])
def test_loop_in_plausible_range(region):
    d = design_lqg(MODELS[region], WEIGHTS[region])
    m = d.margins
    # the loop crosses over in the few-hundred rad/s range the thesis describes
    assert 150 < m.crossover_rad_s < 450
    assert 20 < m.phase_margin_deg < 60
    assert m.gain_margin_db > 3
    # T peaks above 0 dB near crossover, so its −3 dB point lies beyond it
    assert m.bandwidth_rad_s > m.crossover_rad_s
    assert m.bandwidth_rad_s < np.pi / d.model.h_s
    # the reference enters through the integrator only: y/r is much slower than T
    assert m.reference_bandwidth_rad_s < 0.3 * m.bandwidth_rad_s
