"""What crosses the process boundary: configuration, modes, fault bits, command names.

Commands go app → worker as ``(request_id, name, args)`` tuples through a pipe; the
worker answers each with ``("reply", request_id, ok, payload)`` where ``payload`` is the
result (``ok``) or an error message. Unsolicited events come back on the same pipe:
``("ready", info)``, ``("startup_error", message)``, ``("fault", bits, message)`` and
``("experiment", request_id, ExperimentRecord)``.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np

Pacing = Literal["realtime", "lockstep"]

#: every command the worker understands (``args`` in brackets)
COMMANDS = (
    "set_mode",  # {mode: "off" | "voltage" | "closed_loop"}
    "set_voltage",  # {voltage_v}
    "set_reference",  # {reference_deg}
    "start_experiment",  # {signal, target: "voltage" | "reference"}
    "cancel_experiment",  # {}
    "reset_fault",  # {}
    "set_decimation",  # {decimation: int >= 1}
    "set_law",  # {factory: "module:attr", kwargs: {...}} (not while the law runs)
    "inject",  # {method, args: [...], kwargs: {...}} simulation fault injection
    "status",  # {}
    "run",  # {ticks} lockstep only: run N ticks, then reply
    "stop",  # {}
)

#: simulator methods the ``inject`` command may call (on the driver or its ``sim``)
INJECTABLE = (
    "inject_sensor_fault",
    "jam",
    "break_spring",
    "drop_supply",
    "clear_faults",
    "set_dither",
    "set_engine_vibration",
)


class Mode(enum.IntEnum):
    """Operating mode of a unit's loop."""

    OFF = 0  # motor off (driver disabled)
    VOLTAGE = 1  # open loop: the commanded voltage
    CLOSED_LOOP = 2  # the control law tracks the reference
    EXPERIMENT = 3  # a signal drives the voltage or the reference sample by sample


class RuntimeFault(enum.IntFlag):
    """Latched fault bits of the loop (motor off until ``reset_fault``)."""

    NONE = 0
    EXCEPTION = 1  # an exception in the loop body (law, driver call, bad value)
    DRIVER_FAULT = 2  # the driver reported fault bits for the debounce time
    OVERRUN = 4  # more than ``max_consecutive_overruns`` missed deadlines in a row
    WATCHDOG = 8  # the app's watchdog saw the heartbeat stall and forced the motor off


class Granted(enum.IntFlag):
    """Real-time privileges the worker obtained (bits in the health block)."""

    NONE = 0
    AFFINITY = 1
    SCHED_FIFO = 2


class RuntimeCommandError(ValueError):
    """The worker refused a command; the message says why and names the value."""


class WorkerDiedError(RuntimeError):
    """The worker process is gone (crashed or stopped) while a reply was awaited."""


class RuntimeStartError(RuntimeError):
    """The worker could not set up (bad driver name, law factory, ...)."""


@runtime_checkable
class ControlLaw(Protocol):
    """The closed-loop control law the loop calls once per sample.

    ``telemetry`` (optional) holds extra per-tick values, positionally:
    ``(compensated_v, region, b_u_v, b_l_v, dzpos_deg)``; missing ones are recorded as
    NaN (region as -1).
    """

    def reset(self, angle_deg: float) -> None: ...

    def update(self, angle_deg: float, reference_deg: float) -> float: ...


@dataclass(frozen=True)
class DriverSpec:
    """A registered driver name and the keyword arguments to open it with."""

    name: str = "simulated"
    kwargs: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class LawSpec:
    """An importable factory (``"package.module:function"``) and JSON-able kwargs."""

    factory: str
    kwargs: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class RuntimeConfig:
    """Everything a worker needs to open its unit and run the loop.

    Attributes
    ----------
    driver : which driver to open in the worker
    law : the control-law factory (None: closed loop is refused)
    pacing : ``realtime`` (wall clock) or ``lockstep`` (ticks on ``run`` commands)
    period_s : sample period [s]
    ring_capacity : telemetry ring length [samples]
    spin_s : the loop sleeps until this long before a deadline, then spins [s]
    cpu : CPU to pin the control thread to (None: the last allowed CPU); realtime only
    realtime_priority : SCHED_FIFO priority (None: do not ask); realtime only
    max_consecutive_overruns : more missed deadlines in a row latch ``OVERRUN``
    fault_debounce_ticks : driver fault bits must persist this many ticks to latch
    voltage_limit_v : commanded voltages beyond ±this are refused [V]
    reference_min_deg, reference_max_deg : allowed reference range [deg]
    watchdog_limit_s : heartbeat stall that trips the app's watchdog [s]
    decimation : publish every N-th tick to the ring
    """

    driver: DriverSpec = field(default_factory=DriverSpec)
    law: LawSpec | None = None
    pacing: Pacing = "lockstep"
    period_s: float = 1e-3
    ring_capacity: int = 1 << 16
    spin_s: float = 200e-6
    cpu: int | None = None
    realtime_priority: int | None = 10
    max_consecutive_overruns: int = 3
    fault_debounce_ticks: int = 5
    voltage_limit_v: float = 12.0
    reference_min_deg: float = -0.5
    reference_max_deg: float = 90.0
    watchdog_limit_s: float = 5e-3
    decimation: int = 1

    def __post_init__(self) -> None:
        if self.pacing not in ("realtime", "lockstep"):
            raise ValueError(f"pacing must be 'realtime' or 'lockstep', got {self.pacing!r}")
        if not 1e-5 <= self.period_s <= 1.0:
            raise ValueError(f"period_s must be in [1e-5, 1] s, got {self.period_s}")
        if self.ring_capacity < 16:
            raise ValueError(f"ring_capacity must be >= 16, got {self.ring_capacity}")
        if not 0 <= self.spin_s < self.period_s:
            raise ValueError(f"spin_s must be in [0, period_s), got {self.spin_s}")
        if self.max_consecutive_overruns < 0:
            raise ValueError(
                f"max_consecutive_overruns must be >= 0, got {self.max_consecutive_overruns}"
            )
        if self.fault_debounce_ticks < 1:
            raise ValueError(f"fault_debounce_ticks must be >= 1, got {self.fault_debounce_ticks}")
        if not self.watchdog_limit_s > 0:
            raise ValueError(f"watchdog_limit_s must be > 0, got {self.watchdog_limit_s}")
        if self.decimation < 1:
            raise ValueError(f"decimation must be >= 1, got {self.decimation}")


@dataclass(frozen=True)
class ExperimentRecord:
    """What an experiment returns: one ring record per sample, in order.

    Attributes
    ----------
    target : ``voltage`` or ``reference`` (what the signal drove)
    n_samples : the signal's length
    records : structured array of :data:`app.runtime.layout.RECORD_DTYPE`, shape (n,)
        (n < n_samples only when ``completed`` is False)
    completed : False when a fault or a cancel cut it short
    error : why it was cut short
    """

    target: str
    n_samples: int
    records: np.ndarray
    completed: bool
    error: str | None = None
