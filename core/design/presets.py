"""The thesis' Appendix A models and weights (§13.1 above, §13.2 below the dead-zone).

Numbers are exactly as printed. ``α = 10e4`` and ``α = 20e4`` are read in Matlab
notation, i.e. 10·10⁴ = 1e5 and 20·10⁴ = 2e5: with that reading the design above
the dead-zone gives the ≈ 4.4 dB gain margin the thesis reports in §6.3 (Fig. 25),
while 1e4 gives ≈ 4.9 dB. The sample period is h = 1 ms.
"""

from __future__ import annotations

from core.design.lqg import ControllerWeights, LqgWeights, ObserverWeights
from core.design.model import DiscreteModel, make_model

THESIS_H_S = 1e-3

THESIS_MODELS: dict[str, DiscreteModel] = {
    "above": make_model(
        A=[[0.9906, -0.1838, 0.0333], [0.0, 1.9378, -0.9401], [0.0, 1.0, 0.0]],
        B=[0.0292, 0.1166, 0.0],
        C=[-0.1166, 0.0, 0.0],
        D=0.0,
        h_s=THESIS_H_S,
    ),
    "below": make_model(
        A=[[0.9098, -0.2002, 0.0502], [0.0, 1.9211, -0.9226], [0.0, 1.0, 0.0]],
        B=[0.0077, 0.0982, 0.0],
        C=[-0.1227, 0.0, 0.0],
        D=0.0,
        h_s=THESIS_H_S,
    ),
}

THESIS_WEIGHTS: dict[str, LqgWeights] = {
    "above": LqgWeights(
        controller=ControllerWeights.make(
            Q1=[1.0, 3.0, 3.0, 1.0],
            Q2=100.0,
            Q12=[0.0, 0.0, 0.0, 0.0],
            q=[0.0027, -0.0117, 0.009, 1.0],
            alpha=10e4,
        ),
        observer=ObserverWeights.make(
            R1=[1.0, 12.0, 12.0, 0.1],
            R2=0.1,
            R12=[0.0, 0.0, 0.0, 0.0],
            q=[0.0009, -0.0662, 0.0627, 1.0],
            alpha=30.0,
        ),
    ),
    "below": LqgWeights(
        controller=ControllerWeights.make(
            Q1=[0.3, 4.2, 2.1, 1.0],
            Q2=140.0,
            Q12=[0.0, 0.0, 0.0, 0.0],
            q=[0.0013, -0.0101, 0.0082, 1.0],
            alpha=20e4,
        ),
        observer=ObserverWeights.make(
            R1=[1.0, 15.0, 15.0, 0.01],
            R2=0.05,
            R12=[0.0, 0.0, 0.0, 0.0],
            q=[0.0002, -0.0190, 0.0175, 1.0],
            alpha=30.0,
        ),
    ),
}

PRESETS = ("thesis",)


def preset(name: str) -> tuple[dict[str, DiscreteModel], dict[str, LqgWeights]]:
    """Models and weights of a named preset, keyed by region ("above", "below")."""
    if name != "thesis":
        raise ValueError(f"unknown preset {name!r}; known presets: {', '.join(PRESETS)}")
    return dict(THESIS_MODELS), dict(THESIS_WEIGHTS)
