"""A complete, plausible parameter-set content for tests (SPEC §7 sections)."""

from __future__ import annotations

import copy
from typing import Any

_CONTENT: dict[str, Any] = {
    "sensor_calibration": {
        "primary_deg_per_v": 4.92,
        "primary_offset_deg": -2.46,
        "redundant_deg_per_v": -4.92,
        "redundant_offset_deg": 22.14,
        "lower_stop_deg": -0.5,
        "upper_stop_deg": 90.0,
        "limp_home_deg": 17.5,
    },
    "dead_zone": {
        "b_l_v": -1.2,
        "b_u_v": 1.05,
        "limp_home_deg": 17.5,
        "overlap_band_deg": 0.4,
        "guard_band_deg": 0.5,
    },
    "plant_models": {
        region: {
            "A": [[1.0, 0.000951, 0.0], [0.0, 0.9025, 0.0187], [0.0, -0.11, 0.7165]],
            "B": [[0.0], [0.0], [0.2833]],
            "C": [[1.0, 0.0, 0.0]],
            "D": [[0.0]],
            "period_s": 0.001,
            "fit_percent": fit,
            "validation": {"residual_whiteness_ok": True, "bode_max_error_db": 1.3},
        }
        for region, fit in (("above", 93.5), ("below", 88.25))
    },
    "controller": {
        region: {
            "weights": {
                "Q1": [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
                "Q2": 1e-3,
                "Q12": [0.0, 0.0, 0.0],
                "alpha": 0.25,
                "q": [1.0, -0.5, 0.0],
                "R1": [[1e-4, 0.0], [0.0, 1e-2]],
                "R2": 2.5e-3,
                "R12": [0.0, 0.0],
            },
            "state_feedback_gain": [[12.5, 0.81, 0.034, -3.2e-7]],
            "integral_gain": 0.0625,
            "observer_gain": [[0.41], [2.05], [0.77], [1e16]],
        }
        for region in ("above", "below")
    },
    "adaptation": {
        "estimator": "observer",
        "gains": {"b_l_v": 0.02, "b_u_v": 0.02, "limp_home_deg": 0.001},
        "bounds": {"b_l_min_v": -2.0, "b_u_max_v": 2.0},
        "initial": {"b_l_v": -1.2, "b_u_v": 1.05, "limp_home_deg": 17.5},
    },
    "evidence": {
        "battery": {
            "passed": True,
            "steps": [
                {"from_deg": 20.0, "to_deg": 22.0, "overshoot_percent": 1.2, "ok": True},
                {"from_deg": 14.0, "to_deg": 20.0, "overshoot_percent": 4.1, "ok": True},
            ],
            "failed_items": [],
        },
        "limit_cycle": {"predicted": False, "note": "no intersection"},
    },
}
_CONTENT["controller"]["compensation"] = {"mode": "soft", "softening_v": 0.05}
_CONTENT["controller"]["overlap_fix"] = {"enabled": True, "gain_scale": 1.4}
_CONTENT["controller"]["saturation_v"] = 12


def sample_content(**section_overrides: Any) -> dict[str, Any]:
    """A fresh deep copy of the sample content, with whole sections replaced if given."""
    content = copy.deepcopy(_CONTENT)
    content.update(copy.deepcopy(section_overrides))
    return content
