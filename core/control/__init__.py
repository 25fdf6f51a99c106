"""The runtime control law: gain-scheduled LQG with dead-zone compensation."""

from core.control.law import ControlLaw, DeadZone, LawConfig, ReferenceError_

__all__ = ["ControlLaw", "DeadZone", "LawConfig", "ReferenceError_"]
