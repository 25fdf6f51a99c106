"""What the adaptation laws share: the observers' side models and the confidence figure.

Each side of the dead-zone has its own discrete model (thesis Appendix A by default).
Temperature changes the armature resistance R, and with it the volts needed per unit of
torque: the edges scale with ``R(T)/R_ref`` and the static gains with the inverse. The
observers can follow a known temperature by scaling their input matrix ``B`` with
``R_ref/R(T)`` (:func:`scaled_models`), as the controller's own design does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.design import THESIS_MODELS, DiscreteModel, make_model

SIDE_NAMES = ("above", "below")


@dataclass(frozen=True)
class Confidence:
    """Confidence in each estimate, 0 (none) … 1 (well supported)."""

    b_u: float
    b_l: float
    dzpos: float


def scaled_models(
    gain_factor: float, models: dict[str, DiscreteModel] | None = None
) -> dict[str, DiscreteModel]:
    """The side models with their input matrix (hence static gain) times ``gain_factor``.

    Parameters
    ----------
    gain_factor : ``R_ref / R(T)`` for a unit at temperature T (dimensionless, > 0)
    models : ``{"above": …, "below": …}``; default the thesis' Appendix A models
    """
    if not gain_factor > 0:
        raise ValueError(f"gain_factor must be positive, got {gain_factor}")
    base = models or THESIS_MODELS
    return {s: make_model(m.A, m.B * gain_factor, m.C, m.D, m.h_s) for s, m in base.items()}


def steady_state_per_volt(model: DiscreteModel) -> tuple[np.ndarray, float]:
    """(state per volt of constant input, shape (n,); static gain [deg/V])."""
    n = model.n_states
    x = np.linalg.solve(np.eye(n) - model.A, model.B).ravel()
    return x, float(model.C.ravel() @ x)
