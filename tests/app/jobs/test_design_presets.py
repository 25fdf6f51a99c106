"""The design job publishes its weight presets in its inputs schema (the dashboard prefills
its weight editor from them); they must be the core presets, in the form ``weights`` takes."""

from __future__ import annotations

import json

import numpy as np

from app.jobs.kinds.design import DesignInputs, _weights
from core.design.presets import PRESETS, preset


def test_schema_presets_are_the_core_presets_and_accepted_as_weights() -> None:
    schema = json.loads(json.dumps(DesignInputs.model_json_schema()))  # JSON-ready
    presets = schema["properties"]["weights"]["presets"]
    assert sorted(presets) == sorted(PRESETS)
    for name in PRESETS:
        expected = preset(name)[1]
        got = _weights(DesignInputs(identification_run_id=1, weights=presets[name]))
        for region in ("above", "below"):
            e, g = expected[region], got[region]
            np.testing.assert_array_equal(g.controller.total_Q1, e.controller.total_Q1)
            np.testing.assert_array_equal(g.controller.Q2, e.controller.Q2)
            np.testing.assert_array_equal(g.observer.total_R1, e.observer.total_R1)
            np.testing.assert_array_equal(g.observer.R2, e.observer.R2)
            np.testing.assert_array_equal(g.observer.R12, e.observer.R12)
