"""The limp-home self-test of a unit that connects: motor off, the plate must return.

With the motor off the two return springs must bring the plate to its limp-home
position. The test watches the primary sensor, sample by sample, and passes once the
plate has stayed inside ``limp_home_deg ± band_deg`` for ``settle_s``; it fails if that
has not happened within ``timeout_s`` or if the sensors are implausible (a plate that
seems to be home on one broken sensor is not a pass).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from core.safety.config import SafetyConfigError, SupervisorConfig
from core.safety.supervisor import Supervisor


class SelfTestState(enum.Enum):
    """Where a :class:`LimpHomeTest` stands."""

    RUNNING = "running"
    PASSED = "passed"
    FAILED = "failed"


@dataclass(frozen=True)
class LimpHomeTestConfig:
    """Attributes
    ----------
    limp_home_deg : the unit's configured limp-home position [deg]
    band_deg : half-width of the band around it [deg]
    timeout_s : the plate must be settled in the band within this time [s]
    settle_s : it must stay in the band this long to count as arrived [s]
    period_s : sample period [s]
    """

    limp_home_deg: float
    band_deg: float = 1.0
    timeout_s: float = 1.0
    settle_s: float = 0.01
    period_s: float = 1e-3

    def __post_init__(self) -> None:
        if not math.isfinite(self.limp_home_deg):
            raise SafetyConfigError(f"limp_home_deg must be finite, got {self.limp_home_deg!r}")
        for name in ("band_deg", "timeout_s", "period_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise SafetyConfigError(f"{name} must be finite and > 0, got {value!r}")
        if not 0 <= self.settle_s < self.timeout_s:
            raise SafetyConfigError(
                f"settle_s must be in [0, timeout_s={self.timeout_s}), got {self.settle_s!r}"
            )

    @property
    def max_samples(self) -> int:
        """Samples the test may take at most."""
        return round(self.timeout_s / self.period_s) + 1


@dataclass(frozen=True)
class LimpHomeResult:
    """The outcome: passed or not, when, where the plate was, and why it failed."""

    passed: bool
    samples: int  # samples read
    time_s: float  # time until it passed (or gave up) [s]
    angle_deg: float  # the last primary-sensor reading [deg]
    reason: str


class LimpHomeTest:
    """Feed :meth:`update` one reading per sample until it stops returning RUNNING."""

    def __init__(
        self, config: LimpHomeTestConfig, supervisor_config: SupervisorConfig | None = None
    ) -> None:
        self.config = config
        self._sup = Supervisor(supervisor_config or SupervisorConfig(period_s=config.period_s))
        self._settle = max(1, round(config.settle_s / config.period_s))
        self._max = config.max_samples
        self._in_band = 0
        self.samples = 0
        self.state = SelfTestState.RUNNING
        self._angle = math.nan
        self._reason = ""

    def update(self, sensor1_deg: float, sensor2_deg: float) -> SelfTestState:
        """One sample with the motor off; returns the state after it."""
        if self.state is not SelfTestState.RUNNING:
            return self.state
        cfg = self.config
        self.samples += 1
        self._angle = sensor1_deg
        bits = self._sup.check(sensor1_deg, sensor2_deg, math.nan, 0.0, False, False)
        if bits:
            self.state = SelfTestState.FAILED
            self._reason = (
                f"sensors implausible during the limp-home test: {self._sup.describe(bits)}"
            )
            return self.state
        if abs(sensor1_deg - cfg.limp_home_deg) <= cfg.band_deg:
            self._in_band += 1
            if self._in_band >= self._settle:
                self.state = SelfTestState.PASSED
                self._reason = (
                    f"plate at {sensor1_deg:.2f} deg, within ±{cfg.band_deg:g} deg of "
                    f"limp-home {cfg.limp_home_deg:.2f} deg"
                )
                return self.state
        else:
            self._in_band = 0
        if self.samples >= self._max:
            self.state = SelfTestState.FAILED
            self._reason = (
                f"limp-home self-test failed: with the motor off the plate is at "
                f"{sensor1_deg:.2f} deg after {cfg.timeout_s:g} s, not within "
                f"±{cfg.band_deg:g} deg of limp-home {cfg.limp_home_deg:.2f} deg"
            )
        return self.state

    def result(self) -> LimpHomeResult:
        """The outcome so far (``passed`` False while still running)."""
        reason = self._reason or "still running"
        return LimpHomeResult(
            passed=self.state is SelfTestState.PASSED,
            samples=self.samples,
            time_s=max(0, self.samples - 1) * self.config.period_s,
            angle_deg=self._angle,
            reason=reason,
        )
