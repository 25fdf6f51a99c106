"""Controller design tools: LQG with integral action and a disturbance observer, RST.

See :mod:`core.design.lqg` for the sign conventions.
"""

from core.design.loop import (
    ControllerSS,
    FrequencyResponse,
    LoopMargins,
    LoopSimulation,
    frequency_response,
    loop_margins,
    simulate_loop,
)
from core.design.lqg import (
    ControllerWeights,
    LqgDesign,
    LqgWeights,
    ObserverWeights,
    design_lqg,
    disturbance_extended,
    integrator_extended,
    kalman_predictor_gain,
    lqg_controller,
    lqr_gain,
)
from core.design.model import DesignError, DiscreteModel, make_model
from core.design.presets import PRESETS, THESIS_MODELS, THESIS_WEIGHTS, preset
from core.design.rst import (
    RstController,
    design_rst,
    lqg_to_rst,
    model_polynomials,
    notch_polynomial,
    poles_from_continuous,
    simulate_rst_loop,
    solve_diophantine,
)

__all__ = [
    "PRESETS",
    "THESIS_MODELS",
    "THESIS_WEIGHTS",
    "ControllerSS",
    "ControllerWeights",
    "DesignError",
    "DiscreteModel",
    "FrequencyResponse",
    "LoopMargins",
    "LoopSimulation",
    "LqgDesign",
    "LqgWeights",
    "ObserverWeights",
    "RstController",
    "design_lqg",
    "design_rst",
    "disturbance_extended",
    "frequency_response",
    "integrator_extended",
    "kalman_predictor_gain",
    "loop_margins",
    "lqg_controller",
    "lqg_to_rst",
    "lqr_gain",
    "make_model",
    "model_polynomials",
    "notch_polynomial",
    "poles_from_continuous",
    "preset",
    "simulate_loop",
    "simulate_rst_loop",
    "solve_diophantine",
]
