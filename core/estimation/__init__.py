"""Online adaptation of the dead-zone parameters inside the control law (thesis §9).

* :mod:`.kalman` — the Kalman disturbance-observer laws (eqs. 9.14–9.16), compiled;
* :mod:`.torque` — recursive least squares (eqs. 9.3, 9.6) and the Lyapunov law (9.10)
  for the spring torque (no position estimate);
* :mod:`.models` — the observers' side models (temperature scaling) and confidence.

Every estimator has ``update(law, angle_deg, voltage_v) -> DeadZone | None`` (the
control law's hook), ``b_u``, ``b_l``, ``dzpos``, ``estimate``, ``confidence`` and a
``fault`` flag that stops its updates.
"""

from core.estimation.kalman import (
    LAWS,
    KalmanAdaptationConfig,
    KalmanDeadZoneEstimator,
    kalman_tick,
)
from core.estimation.models import Confidence, scaled_models
from core.estimation.torque import (
    LyapunovTorqueEstimator,
    RlsTorqueEstimator,
    TorqueEstimatorConfig,
)

ESTIMATORS = ("kalman", "rls", "lyapunov")

__all__ = [
    "ESTIMATORS",
    "LAWS",
    "Confidence",
    "KalmanAdaptationConfig",
    "KalmanDeadZoneEstimator",
    "LyapunovTorqueEstimator",
    "RlsTorqueEstimator",
    "TorqueEstimatorConfig",
    "kalman_tick",
    "scaled_models",
]
