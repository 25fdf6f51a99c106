"""Plain-data (JSON-ready) forms of design inputs and results. No I/O here."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from core.design.lqg import ControllerWeights, LqgDesign, LqgWeights, ObserverWeights
from core.design.model import DesignError, DiscreteModel, make_model


def _get(d: Any, key: str, where: str) -> Any:
    if not isinstance(d, dict):
        raise DesignError(f"{where} must be an object, got {type(d).__name__}")
    if key not in d:
        raise DesignError(f"{where} is missing {key!r}")
    return d[key]


def model_from_dict(d: Any, h_s: float, where: str = "model") -> DiscreteModel:
    """Build a model from {"A": [[..]], "B": [..], "C": [..], "D": 0 (optional)}."""
    a = np.asarray(_get(d, "A", where), dtype=object)
    try:
        a_f = np.array(a.tolist(), dtype=float)
    except (TypeError, ValueError) as exc:
        raise DesignError(f"{where}.A is not a numeric matrix") from exc
    if a_f.ndim != 2 or a_f.shape[0] != a_f.shape[1]:
        raise DesignError(f"{where}.A must be a square matrix, got shape {a_f.shape}")
    try:
        return make_model(a_f, _get(d, "B", where), _get(d, "C", where), d.get("D", 0.0), h_s)
    except (TypeError, ValueError) as exc:
        raise DesignError(f"{where}: {exc}") from exc


def weights_from_dict(d: Any, where: str = "weights") -> LqgWeights:
    """Build weights from {"controller": {"Q1", "Q2", "Q12"?, "q"?, "alpha"?},
    "observer": {"R1", "R2", "R12"?, "q"?, "alpha"?}}; a flat Q1/R1 is the diagonal."""
    c = _get(d, "controller", where)
    o = _get(d, "observer", where)
    try:
        return LqgWeights(
            controller=ControllerWeights.make(
                _get(c, "Q1", f"{where}.controller"),
                _get(c, "Q2", f"{where}.controller"),
                c.get("Q12"),
                c.get("q"),
                float(c.get("alpha", 0.0)),
            ),
            observer=ObserverWeights.make(
                _get(o, "R1", f"{where}.observer"),
                _get(o, "R2", f"{where}.observer"),
                o.get("R12"),
                o.get("q"),
                float(o.get("alpha", 0.0)),
            ),
        )
    except (TypeError, ValueError) as exc:
        raise DesignError(f"{where}: {exc}") from exc


def weights_to_dict(w: LqgWeights) -> dict[str, Any]:
    """Inverse of :func:`weights_from_dict` (full matrices)."""
    c, o = w.controller, w.observer
    return {
        "controller": {
            "Q1": c.Q1.tolist(),
            "Q2": float(c.Q2[0, 0]),
            "Q12": c.Q12.ravel().tolist(),
            "q": c.q.tolist(),
            "alpha": c.alpha,
        },
        "observer": {
            "R1": o.R1.tolist(),
            "R2": float(o.R2[0, 0]),
            "R12": o.R12.ravel().tolist(),
            "q": o.q.tolist(),
            "alpha": o.alpha,
        },
    }


def _num(x: float) -> float | None:
    """JSON-clean float: non-finite values become None."""
    return float(x) if math.isfinite(x) else None


def poles_to_pairs(poles: Any) -> list[list[float]]:
    """Complex poles as [re, im] pairs, sorted by decreasing modulus then angle."""
    p = np.asarray(poles, dtype=complex)
    order = sorted(range(p.size), key=lambda i: (-abs(p[i]), p[i].imag))
    return [[float(p[i].real), float(p[i].imag)] for i in order]


def design_summary(design: LqgDesign) -> dict[str, Any]:
    """The figures of one design as JSON-ready data (poles as [re, im] pairs)."""
    m = design.margins
    return {
        "L": design.L.ravel().tolist(),
        "K": design.K.ravel().tolist(),
        "closed_loop_poles": poles_to_pairs(design.closed_loop_poles),
        "observer_poles": poles_to_pairs(design.observer_poles),
        "gain_margin_db": _num(m.gain_margin_db),
        "phase_margin_deg": _num(m.phase_margin_deg),
        "bandwidth_rad_s": _num(m.bandwidth_rad_s),
        "gain_margin_rad_s": _num(m.gain_margin_rad_s),
        "crossover_rad_s": _num(m.crossover_rad_s),
        "reference_bandwidth_rad_s": _num(m.reference_bandwidth_rad_s),
        "peak_sensitivity_db": _num(m.peak_sensitivity_db),
        "peak_complementary_db": _num(m.peak_complementary_db),
    }
