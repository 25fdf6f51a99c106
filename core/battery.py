"""The step battery of SPEC §3 and its lockstep runner.

The runner drives any lockstep driver (an object with ``read()`` returning a sample with
``sensor1_deg``, ``write(voltage_v)`` and ``step()``) with a control law (an object with
``reset(angle_deg)`` and ``update(angle_deg, reference_deg) -> voltage``): it settles
each step's start angle, steps, records the primary sensor as the controller sees it and
scores the window with :func:`core.metrics.step_metrics`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from core.metrics import StepMetrics, step_metrics

BATTERY: tuple[tuple[str, float, float], ...] = (
    ("above", 20.0, 22.0),
    ("above", 22.0, 20.0),
    ("above", 25.0, 30.0),
    ("above", 30.0, 60.0),
    ("above", 60.0, 30.0),
    ("above", 40.0, 42.0),
    ("below", 5.0, 8.0),
    ("below", 8.0, 14.0),
    ("below", 14.0, 8.0),
    ("below", 10.0, 11.5),
    ("through", 14.0, 20.0),
    ("through", 20.0, 14.0),
    ("through", 12.0, 24.0),
    ("through", 24.0, 12.0),
    ("through", 16.0, 19.5),
    ("through", 19.5, 16.0),
)
GROUPS = ("above", "below", "through")


class LockstepDriver(Protocol):
    def read(self) -> Any: ...
    def write(self, voltage_v: float) -> float: ...
    def step(self) -> None: ...


class Law(Protocol):
    def reset(self, angle_deg: float) -> None: ...
    def update(
        self, angle_deg: float, reference_deg: float | None = None, current_a: float | None = None
    ) -> float: ...


@dataclass(frozen=True)
class StepRecord:
    group: str
    from_deg: float
    to_deg: float
    metrics: StepMetrics
    t_s: np.ndarray
    angle_deg: np.ndarray
    voltage_v: np.ndarray

    def to_dict(self) -> dict[str, Any]:
        d = self.metrics.to_dict()
        d.pop("limits", None)
        return {"group": self.group, "from_deg": self.from_deg, "to_deg": self.to_deg, **d}


@dataclass(frozen=True)
class BatteryResult:
    steps: tuple[StepRecord, ...]

    @property
    def passed(self) -> int:
        return sum(1 for s in self.steps if s.metrics.passed)

    @property
    def total(self) -> int:
        return len(self.steps)

    def group_passed(self, group: str) -> bool:
        return all(s.metrics.passed for s in self.steps if s.group == group)

    def to_dict(self) -> dict[str, Any]:
        return {
            "steps": [s.to_dict() for s in self.steps],
            "passed": self.passed,
            "total": self.total,
        }


def select_steps(groups: tuple[str, ...] | None = None) -> tuple[tuple[str, float, float], ...]:
    """The battery's steps, optionally only some groups."""
    if groups is None:
        return BATTERY
    unknown = set(groups) - set(GROUPS)
    if unknown:
        raise ValueError(f"unknown battery group(s) {sorted(unknown)}; known: {', '.join(GROUPS)}")
    return tuple(s for s in BATTERY if s[0] in groups)


def _run(
    driver: LockstepDriver,
    law: Law,
    reference: float,
    n: int,
    angles: np.ndarray | None = None,
    volts: np.ndarray | None = None,
    on_tick: Callable[[], None] | None = None,
) -> float:
    y = 0.0
    takes_current = getattr(law, "measures_current", False)
    for k in range(n):
        sample = driver.read()
        y = sample.sensor1_deg
        if takes_current:
            v = law.update(y, reference, sample.current_a)
        else:
            v = law.update(y, reference)
        applied = driver.write(v)
        if angles is not None and volts is not None:
            angles[k] = y
            volts[k] = applied
        driver.step()
        if on_tick is not None:
            on_tick()
    return y


def run_battery(
    driver: LockstepDriver,
    law: Law,
    *,
    steps: tuple[tuple[str, float, float], ...] = BATTERY,
    settle_s: float = 0.6,
    window_s: float = 0.4,
    period_s: float = 1e-3,
    on_tick: Callable[[], None] | None = None,
) -> BatteryResult:
    """Run the steps in order on one driver; each step settles at its start first."""
    n_settle = round(settle_s / period_s)
    n_win = round(window_s / period_s)
    first = driver.read().sensor1_deg
    law.reset(first)
    records = []
    for group, a, b in steps:
        _run(driver, law, a, n_settle, on_tick=on_tick)
        angles = np.empty(n_win)
        volts = np.empty(n_win)
        _run(driver, law, b, n_win, angles, volts, on_tick)
        t = np.arange(n_win) * period_s
        m = step_metrics(t, angles, a, b, window_s)
        records.append(StepRecord(group, a, b, m, t, angles, volts))
    return BatteryResult(tuple(records))
