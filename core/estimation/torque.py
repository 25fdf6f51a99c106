"""Spring-torque estimators for comparison: recursive least squares and the Lyapunov law.

Both estimate the input-equivalent spring torque ``θ`` [V] of the side the plate is on
(``θ = −b``: at rest ``y = G(1)(v + θ)`` with ``y`` the angle from the dead-zone
position), and neither has a regressor for the dead-zone position (thesis §9.2–9.3):
it stays at its starting value, so an error there biases the edges by
``offset / G(1)``.

RLS (eqs. 9.3, 9.6): ``Ay − Bv = B θ`` with ``B`` as regressor. Equation error on a
noisy, quantised angle is hopeless (``A`` differentiates three times and ``B(1)`` is
tiny), so both sides are filtered by ``1/A`` — the usual pre-filter — which gives the
regression ``y − (B/A) v = (B/A)·1 · θ``: the regressor is the side model's response to
a unit input, the target the angle minus its response to ``v``. The models restart at
rest at the present angle each time the plate enters a side, and the first
``settle_samples`` after that are left out.

Lyapunov (eqs. 9.7–9.10): ``e = y − y_m`` with the model ``y_m = (B/A)(v + θ̂)`` and
``θ̂ ← θ̂ + γ e / G(1)`` per sample (``V = e²/2`` decreases for small γ).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.control.law import DeadZone
from core.design import THESIS_MODELS, DiscreteModel
from core.estimation.models import Confidence, steady_state_per_volt


@dataclass(frozen=True)
class TorqueEstimatorConfig:
    """Gains of the RLS (forgetting ``lam``) and Lyapunov (``gamma``) laws.

    Attributes
    ----------
    lam : RLS forgetting factor λ (0 < λ ≤ 1)
    p0 : initial RLS covariance [V²]
    gamma : Lyapunov adaptation gain per sample (dimensionless, > 0)
    side_margin_deg : estimates update only this far from the dead-zone position [deg]
    settle_samples : samples left out after the plate enters a side
    voltage_limit_v : no update at or beyond this |v| [V]
    max_step_v : bound on one sample's change [V]
    """

    lam: float = 0.999
    p0: float = 1.0
    gamma: float = 0.003
    side_margin_deg: float = 1.5
    settle_samples: int = 30
    voltage_limit_v: float = 12.0
    max_step_v: float = 0.01

    def __post_init__(self) -> None:
        if not 0 < self.lam <= 1:
            raise ValueError(f"lam must be in (0, 1], got {self.lam}")
        if not self.gamma > 0:
            raise ValueError(f"gamma must be positive, got {self.gamma}")


class _SideModel:
    def __init__(self, model: DiscreteModel) -> None:
        self.A = np.array(model.A)
        self.B = np.array(model.B).ravel()
        self.C = np.array(model.C).ravel()
        self.xu, self.g0 = steady_state_per_volt(model)
        self.xv = np.zeros(self.A.shape[0])  # driven by v (RLS) or v + θ̂ (Lyapunov)
        self.x1 = np.zeros(self.A.shape[0])  # driven by 1 (RLS regressor)

    def restart(self, y: float, u_equiv: float) -> None:
        """At rest at angle y: the v-model holds y, the unit-input model starts at 0."""
        del u_equiv
        self.xv = self.xu * (y / self.g0)
        self.x1 = np.zeros_like(self.x1)


class _TorqueEstimator:
    """The hook protocol shared by both laws (per side: above → b_u, below → b_l)."""

    kind = ""

    def __init__(
        self,
        initial: DeadZone,
        config: TorqueEstimatorConfig | None = None,
        models: dict[str, DiscreteModel] | None = None,
    ) -> None:
        self.config = config or TorqueEstimatorConfig()
        models = models or THESIS_MODELS
        self.models = {"above": _SideModel(models["above"]), "below": _SideModel(models["below"])}
        self.theta = {"above": -initial.b_u_v, "below": -initial.b_l_v}
        self.p = {"above": self.config.p0, "below": self.config.p0}
        self.dzpos = initial.dzpos_deg
        self._side = ""
        self._since = 0
        self._updates = {"above": 0, "below": 0}
        self.fault = False

    @property
    def b_u(self) -> float:
        return -self.theta["above"]

    @property
    def b_l(self) -> float:
        return -self.theta["below"]

    @property
    def estimate(self) -> DeadZone:
        return DeadZone(self.b_u, self.b_l, self.dzpos)

    @property
    def confidence(self) -> Confidence:
        """Edges by the number of updates; the position is never estimated (0)."""
        return Confidence(
            min(1.0, self._updates["above"] / 500.0),
            min(1.0, self._updates["below"] / 500.0),
            0.0,
        )

    def _step(self, side: str, y: float, v: float, use: bool) -> bool:
        raise NotImplementedError

    def update(self, law: object, angle_deg: float, voltage_v: float) -> DeadZone | None:
        """The hook: one tick's data in, new edge estimates (or ``None``) out."""
        cfg = self.config
        y = angle_deg - self.dzpos
        side = "above" if y > cfg.side_margin_deg else "below" if y < -cfg.side_margin_deg else ""
        if side != self._side:
            self._side = side
            self._since = 0
            if side:
                self.models[side].restart(y, voltage_v + self.theta[side])
        if not side:
            return None
        self._since += 1
        use = (
            self._since > cfg.settle_samples
            and not self.fault
            and abs(voltage_v) < cfg.voltage_limit_v - 1e-9
        )
        changed = self._step(side, y, voltage_v, use)
        if changed:
            self._updates[side] += 1
            if side == "above":
                self.theta[side] = min(self.theta[side], -1e-3)
            else:
                self.theta[side] = max(self.theta[side], 1e-3)
            return self.estimate
        return None


class RlsTorqueEstimator(_TorqueEstimator):
    """Recursive least squares (eq. 9.3) on the 1/A-filtered eq. 9.6."""

    kind = "rls"

    def _step(self, side: str, y: float, v: float, use: bool) -> bool:
        m = self.models[side]
        phi = float(m.C @ m.x1)
        target = y - float(m.C @ m.xv)
        m.xv = m.A @ m.xv + m.B * v
        m.x1 = m.A @ m.x1 + m.B
        if not use or abs(phi) < 1e-9:
            return False
        lam, p = self.config.lam, self.p[side]
        k = p * phi / (lam + phi * p * phi)
        step = k * (target - phi * self.theta[side])
        lim = self.config.max_step_v
        self.theta[side] += float(np.clip(step, -lim, lim))
        self.p[side] = (1.0 - k * phi) * p / lam
        return True


class LyapunovTorqueEstimator(_TorqueEstimator):
    """The Lyapunov law θ̂ ← θ̂ + γ e / G(1) (eq. 9.10, sign for e = y − y_m)."""

    kind = "lyapunov"

    def _step(self, side: str, y: float, v: float, use: bool) -> bool:
        m = self.models[side]
        e = y - float(m.C @ m.xv)
        m.xv = m.A @ m.xv + m.B * (v + self.theta[side])
        if not use:
            return False
        lim = self.config.max_step_v
        self.theta[side] += float(np.clip(self.config.gamma * e / m.g0, -lim, lim))
        return True
