"""The identified models of the thesis' Appendix A (above and below the dead-zone).

Discrete state space at h = 1 ms from voltage [V] to plate angle [deg], identified close
to the dead-zone (thesis §13.1 and §13.2), exactly as printed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DiscreteModel:
    """``x[k+1] = Phi x[k] + Gamma u[k]``, ``y[k] = C x[k] + D u[k]`` at period ``h``."""

    Phi: np.ndarray
    Gamma: np.ndarray
    C: np.ndarray
    D: np.ndarray
    h: float
    name: str = ""

    def frequency_response(self, w_rad_s: np.ndarray) -> np.ndarray:
        """Complex response at the frequencies ``w`` [rad/s]."""
        w = np.asarray(w_rad_s, dtype=float)
        n = self.Phi.shape[0]
        out = np.empty(w.shape, dtype=complex)
        for k, wk in enumerate(w.ravel()):
            z = np.exp(1j * wk * self.h)
            out.flat[k] = (self.C @ np.linalg.solve(z * np.eye(n) - self.Phi, self.Gamma))[
                0, 0
            ] + self.D[0, 0]
        return out

    def dc_gain(self) -> float:
        n = self.Phi.shape[0]
        return float(
            (self.C @ np.linalg.solve(np.eye(n) - self.Phi, self.Gamma))[0, 0] + self.D[0, 0]
        )


APPENDIX_A_ABOVE = DiscreteModel(
    Phi=np.array([[0.9906, -0.1838, 0.0333], [0.0, 1.9378, -0.9401], [0.0, 1.0, 0.0]]),
    Gamma=np.array([[0.0292], [0.1166], [0.0]]),
    C=np.array([[-0.1166, 0.0, 0.0]]),
    D=np.zeros((1, 1)),
    h=1e-3,
    name="thesis Appendix A, above the dead-zone",
)

APPENDIX_A_BELOW = DiscreteModel(
    Phi=np.array([[0.9098, -0.2002, 0.0502], [0.0, 1.9211, -0.9226], [0.0, 1.0, 0.0]]),
    Gamma=np.array([[0.0077], [0.0982], [0.0]]),
    C=np.array([[-0.1227, 0.0, 0.0]]),
    D=np.zeros((1, 1)),
    h=1e-3,
    name="thesis Appendix A, below the dead-zone",
)
