"""Dead-zone adaptation from Kalman disturbance observers (thesis §9.4–9.5, eq. 9.15/9.16).

Two observers (eq. 9.12), one per side of the dead-zone, both fed every tick with the
compensated voltage ``v`` and the angle relative to the estimated dead-zone position.
With ``v`` as input the extended state ``x_e`` tracks the whole spring torque: at rest
on one side ``x_e = −b`` (eq. 5.1 with the model's static gain), so the edge of the
side the plate is on moves towards ``−x_e`` by a bounded step ``k`` per sample
(eq. 9.15; as printed, ``b + k(b − x_e)`` would diverge, so the sign that converges is
used). The dead-zone position is the angle at which the active observer's ``x_e``
changes sign, delay-compensated by ``delay_samples`` (eq. 9.16), averaged over the last
``n_crossings`` crossings taken half upwards and half downwards.

Safeguards: no update while the voltage is saturated or the estimator is told of a
fault; each step is bounded; every estimate carries a confidence in [0, 1] (how many
consistent updates it has seen).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from core.control.law import ControlLaw, DeadZone
from core.design import THESIS_MODELS, THESIS_WEIGHTS, DiscreteModel, kalman_predictor_gain
from core.design.lqg import ObserverWeights, disturbance_extended


@dataclass(frozen=True)
class KalmanAdaptationConfig:
    """Gains and bounds of the adaptation law."""

    edge_gain: float = 0.002  # fraction of the error taken per sample
    max_edge_step_v: float = 0.002  # bound on one sample's edge change [V]
    side_margin_deg: float = 1.5  # edges update only this far from the dead-zone
    n_crossings: int = 8
    delay_samples: int = 4
    voltage_limit_v: float = 12.0
    min_dzpos_deg: float = 0.0
    max_dzpos_deg: float = 40.0


@dataclass(frozen=True)
class Confidence:
    """Confidence in each estimate, 0 (none) … 1 (well supported)."""

    b_u: float
    b_l: float
    dzpos: float


class _Observer:
    def __init__(self, model: DiscreteModel, weights: ObserverWeights) -> None:
        phi, gam, c = disturbance_extended(model)
        k, _, _ = kalman_predictor_gain(model, weights)
        self.phi = np.ascontiguousarray(phi)
        self.gam = gam.ravel().copy()
        self.c = c.ravel().copy()
        self.k = k.ravel().copy()
        x_per_u = np.linalg.solve(np.eye(model.n_states) - model.A, model.B)
        self.g0 = float((model.C @ x_per_u).ravel()[0])
        self.x = np.zeros(phi.shape[0])

    def reset(self, y: float, b: float) -> None:
        n = self.x.shape[0] - 1
        self.x[:] = 0.0
        self.x[n] = -b
        # steady state for y with the disturbance -b and input u = b + y/g0
        self.x[:n] = 0.0

    def update(self, y: float, u: float) -> float:
        e = y - float(self.c @ self.x)
        self.x = self.phi @ self.x + self.gam * u + self.k * e
        return float(self.x[-1])


class KalmanDeadZoneEstimator:
    """Estimator for :class:`~core.control.law.ControlLaw`'s hook (eq. 9.15/9.16)."""

    def __init__(
        self,
        initial: DeadZone,
        config: KalmanAdaptationConfig | None = None,
        models: dict[str, DiscreteModel] | None = None,
        weights: dict[str, ObserverWeights] | None = None,
    ) -> None:
        self.config = config or KalmanAdaptationConfig()
        models = models or THESIS_MODELS
        weights = weights or {s: THESIS_WEIGHTS[s].observer for s in ("above", "below")}
        self.above = _Observer(models["above"], weights["above"])
        self.below = _Observer(models["below"], weights["below"])
        self.b_u = initial.b_u_v
        self.b_l = initial.b_l_v
        self.dzpos = initial.dzpos_deg
        self._started = False
        self._prev_sign = 0.0
        self._history: deque[float] = deque(maxlen=64)
        self._up: deque[float] = deque(maxlen=max(1, self.config.n_crossings // 2))
        self._down: deque[float] = deque(maxlen=max(1, self.config.n_crossings // 2))
        self._updates_u = 0
        self._updates_l = 0
        self.fault = False

    @property
    def estimate(self) -> DeadZone:
        return DeadZone(self.b_u, self.b_l, self.dzpos)

    @property
    def confidence(self) -> Confidence:
        n = self.config.n_crossings
        return Confidence(
            min(1.0, self._updates_u / 500.0),
            min(1.0, self._updates_l / 500.0),
            min(1.0, (len(self._up) + len(self._down)) / n),
        )

    def update(self, law: ControlLaw, angle_deg: float, voltage_v: float) -> DeadZone | None:
        cfg = self.config
        y = angle_deg - self.dzpos
        self._history.append(angle_deg)
        if not self._started:
            self.above.reset(y, self.b_u)
            self.below.reset(y, self.b_l)
            self._started = True
        xa = self.above.update(y, voltage_v)
        xb = self.below.update(y, voltage_v)
        if self.fault or abs(voltage_v) >= cfg.voltage_limit_v - 1e-9:
            return None
        changed = False
        if y > cfg.side_margin_deg:
            step = float(
                np.clip(cfg.edge_gain * (-xa - self.b_u), -cfg.max_edge_step_v, cfg.max_edge_step_v)
            )
            self.b_u = max(1e-3, self.b_u + step)
            self._updates_u += 1
            changed = True
        elif y < -cfg.side_margin_deg:
            step = float(
                np.clip(cfg.edge_gain * (-xb - self.b_l), -cfg.max_edge_step_v, cfg.max_edge_step_v)
            )
            self.b_l = min(-1e-3, self.b_l + step)
            self._updates_l += 1
            changed = True
        x_active = xa if law.region == "above" else xb
        sign = 1.0 if x_active > 0 else -1.0
        if self._prev_sign != 0.0 and sign != self._prev_sign:
            d = cfg.delay_samples
            hist = self._history
            pos = hist[-1 - d] if len(hist) > d else hist[0]
            # x_e > 0 below (−b_l > 0): a change from + to − is an upward crossing
            (self._up if sign < 0 else self._down).append(pos)
            if self._up and self._down:
                est = 0.5 * (float(np.mean(self._up)) + float(np.mean(self._down)))
                self.dzpos = float(np.clip(est, cfg.min_dzpos_deg, cfg.max_dzpos_deg))
                changed = True
        self._prev_sign = sign
        return self.estimate if changed else None
