"""Online adaptation of the dead-zone parameters inside the control law (thesis §9)."""

from core.estimation.kalman import Confidence, KalmanAdaptationConfig, KalmanDeadZoneEstimator

__all__ = ["Confidence", "KalmanAdaptationConfig", "KalmanDeadZoneEstimator"]
