"""What every start-up experiment shares: the observation it sees, its trace, its driver loop.

An experiment is a sample-by-sample command generator: each sample it gets an
:class:`Observation` (what the driver read) and returns the motor voltage for the next
sample, or ``None`` when it is done. The runner (in ``app``; ``core`` has no drivers)
plays it in lockstep — read, :meth:`Experiment.next`, write, step — and hands the
recorded :class:`Trace` to the experiment's pure analysis.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

H_S = 1e-3


@dataclass(frozen=True, slots=True)
class Observation:
    """One sample as an experiment sees it.

    Attributes
    ----------
    angle_deg : primary sensor converted with the present scaling [deg]
    sensor1_v, sensor2_v : raw potentiometer readings [V]
    current_a : motor current [A]
    """

    angle_deg: float
    sensor1_v: float
    sensor2_v: float
    current_a: float = 0.0


@dataclass(frozen=True, eq=False)
class Trace:
    """The record of one experiment, one row per sample (shape (n,) each).

    ``voltage_v[k]`` is the command applied after ``angle_deg[k]`` was read.
    """

    angle_deg: np.ndarray
    sensor1_v: np.ndarray
    sensor2_v: np.ndarray
    current_a: np.ndarray
    voltage_v: np.ndarray
    h_s: float = H_S

    @property
    def duration_s(self) -> float:
        """Experiment time [s]."""
        return float(self.angle_deg.shape[0] * self.h_s)

    @property
    def t_s(self) -> np.ndarray:
        return np.arange(self.angle_deg.shape[0]) * self.h_s


class Experiment(Protocol):
    """A sample-by-sample command generator."""

    def next(self, obs: Observation) -> float | None:
        """The voltage for the next sample [V], or ``None`` when the experiment is over."""
        ...


@dataclass
class TraceRecorder:
    """Collects observations and commands while an experiment runs."""

    rows: list[tuple[float, float, float, float, float]] = field(default_factory=list)

    def add(self, obs: Observation, voltage_v: float) -> None:
        self.rows.append(
            (obs.angle_deg, obs.sensor1_v, obs.sensor2_v, obs.current_a, float(voltage_v))
        )

    def trace(self, h_s: float = H_S) -> Trace:
        a = np.asarray(self.rows, dtype=float).reshape(-1, 5)
        return Trace(a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4], h_s)


class Schedule:
    """An open-loop voltage schedule as an experiment (a list of (voltage, samples))."""

    def __init__(self, segments: list[tuple[float, int]]) -> None:
        self._volts = np.concatenate(
            [np.full(max(0, int(n)), float(v)) for v, n in segments] or [np.zeros(0)]
        )
        self._k = 0

    @property
    def samples(self) -> int:
        return int(self._volts.shape[0])

    def next(self, obs: Observation) -> float | None:
        if self._k >= self._volts.shape[0]:
            return None
        v = float(self._volts[self._k])
        self._k += 1
        return v
