"""The supervisor's frozen configuration (SPEC §6) and the fault bits it reports."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

#: 100 %angle = 90 deg (SPEC §1)
DEG_PER_PCT_ANGLE = 0.9


class SafetyConfigError(ValueError):
    """A supervisor setting is out of its domain; the message names it and its value."""


class SafetyFault(enum.IntFlag):
    """Fault kinds the supervisor confirms (each one means: motor off, latched)."""

    NONE = 0
    PLAUSIBILITY = 1  # the two position sensors disagree by more than the limit
    SENSOR_RANGE = 2  # a position sensor reads outside its valid range
    JAM = 4  # closed loop: |r - theta| above the limit for longer than the jam time
    OVERRUN = 8  # more consecutive missed deadlines than allowed
    BUS = 16  # the bus driver reported a CRC error, a counter jump or a timeout
    REFERENCE_LIMIT = 32  # an active reference outside the allowed range (or NaN)
    VOLTAGE_LIMIT = 64  # a commanded voltage beyond the unit's limit (or NaN)


@dataclass(frozen=True)
class SupervisorConfig:
    """Limits and times of the level-2 supervisor.

    Attributes
    ----------
    period_s : sample period h [s]
    range_min_deg, range_max_deg : the sensors' valid range, the plate's travel [deg]
    range_margin_fraction : a reading is out of range beyond the travel by more than
        this fraction of the range (ADC noise and stop tolerance) [-]
    disagreement_fraction : the sensors disagree when ``|s1 - s2|`` exceeds this
        fraction of the range (SPEC: 5 %) [-]
    debounce_s : an assumed sensor fault is confirmed when it persists this long
        (SPEC: 5 ms) [s]
    jam_error_deg : closed-loop error that counts towards a jam (SPEC: 10 %angle) [deg]
    jam_time_s : the error must last longer than this (SPEC: 1 s) [s]
    max_consecutive_overruns : more missed deadlines in a row are a fault (SPEC: 3)
    voltage_limit_v : commanded voltages beyond ±this are a fault [V]
    reference_min_deg, reference_max_deg : allowed reference range [deg]
    """

    period_s: float = 1e-3
    range_min_deg: float = -0.5
    range_max_deg: float = 90.0
    range_margin_fraction: float = 0.01
    disagreement_fraction: float = 0.05
    debounce_s: float = 5e-3
    jam_error_deg: float = 10.0 * DEG_PER_PCT_ANGLE
    jam_time_s: float = 1.0
    max_consecutive_overruns: int = 3
    voltage_limit_v: float = 12.0
    reference_min_deg: float = -0.5
    reference_max_deg: float = 90.0

    def __post_init__(self) -> None:
        positive = {
            "period_s": self.period_s,
            "disagreement_fraction": self.disagreement_fraction,
            "jam_error_deg": self.jam_error_deg,
            "jam_time_s": self.jam_time_s,
            "voltage_limit_v": self.voltage_limit_v,
        }
        for name, value in positive.items():
            if not (math.isfinite(value) and value > 0):
                raise SafetyConfigError(f"{name} must be finite and > 0, got {value!r}")
        for name, value in (
            ("range_margin_fraction", self.range_margin_fraction),
            ("debounce_s", self.debounce_s),
        ):
            if not (math.isfinite(value) and value >= 0):
                raise SafetyConfigError(f"{name} must be finite and >= 0, got {value!r}")
        if not self.range_min_deg < self.range_max_deg:
            raise SafetyConfigError(
                f"range_min_deg={self.range_min_deg} must be < range_max_deg={self.range_max_deg}"
            )
        if not self.reference_min_deg <= self.reference_max_deg:
            raise SafetyConfigError(
                f"reference_min_deg={self.reference_min_deg} must be <= "
                f"reference_max_deg={self.reference_max_deg}"
            )
        if self.max_consecutive_overruns < 0:
            raise SafetyConfigError(
                f"max_consecutive_overruns must be >= 0, got {self.max_consecutive_overruns}"
            )

    @property
    def range_deg(self) -> float:
        """Width of the sensor range [deg]."""
        return self.range_max_deg - self.range_min_deg

    @property
    def disagreement_limit_deg(self) -> float:
        """``|s1 - s2|`` above this is implausible [deg]."""
        return self.disagreement_fraction * self.range_deg

    @property
    def debounce_ticks(self) -> int:
        """Samples after the first faulty one until confirmation (5 ms → 5)."""
        return round(self.debounce_s / self.period_s)

    @property
    def jam_ticks(self) -> int:
        """Samples of large error tolerated before a jam is confirmed (1 s → 1000)."""
        return round(self.jam_time_s / self.period_s)
