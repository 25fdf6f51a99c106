"""What crosses the process boundary: configuration, modes, fault bits, command names.

Commands go app → worker as ``(request_id, name, args)`` tuples through a pipe; the
worker answers each with ``("reply", request_id, ok, payload)`` where ``payload`` is the
result (``ok``) or an error message. Unsolicited events come back on the same pipe:
``("ready", info)``, ``("startup_error", message)``, ``("fault", bits, message)`` and
``("experiment_raw", request_id, (target, n_samples, completed, error, count))``
followed by the ``count`` records as raw bytes (``send_bytes``; the app rebuilds the
:class:`ExperimentRecord`).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np

from core.safety import SafetyFault, SupervisorConfig

Pacing = Literal["realtime", "lockstep"]

#: every command the worker understands (``args`` in brackets)
COMMANDS = (
    "set_mode",  # {mode: "off" | "voltage" | "closed_loop"}
    "set_voltage",  # {voltage_v, enter?: bool (and switch to voltage mode, atomically)}
    "set_reference",  # {reference_deg, enter?: bool (and switch to closed loop, atomically)}
    "start_experiment",  # {signal, target: "voltage" | "reference"}
    "cancel_experiment",  # {}
    "reset_fault",  # {clear_force?: bool (also clear the watchdog's force-disable word)}
    "set_decimation",  # {decimation: int >= 1}
    "set_law",  # {factory: "module:attr", kwargs: {...}} (not while the law runs)
    "inject",  # {method, args: [...], kwargs: {...}} simulation fault injection
    "status",  # {}
    "run",  # {ticks} lockstep only: run N ticks, then reply
    "stop",  # {}
)

#: the largest pickled command the app sends: unpickling happens on the control thread,
#: so this bounds the time a command can take from the loop's period
MAX_COMMAND_BYTES = 4 << 20

#: the units one worker group ticks by default (``Settings.runtime_units_per_core``). Each
#: member ticks in a slot of its own (:class:`app.runtime.pacing.GroupPacer`), 60 % of
#: the period over this many slots: 75 µs, twice what a simulated unit's tick costs with
#: the tuned-current law (``bench/loop_jitter.py --units`` prints the budget), so a
#: member that runs long does not delay the next one's deadline
UNITS_PER_CORE = 8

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
    # confirmed by the level-2 supervisor (core.safety), SPEC §6
    PLAUSIBILITY = 16  # the redundant sensors disagree by more than 5 % of the range
    SENSOR_RANGE = 32  # a position sensor reads outside its range
    JAM = 64  # closed loop: |r - theta| > 10 %angle for more than 1 s
    BUS = 128  # the bus driver reported a CRC error, a counter jump or a timeout
    LIMIT = 256  # an active reference or a commanded voltage beyond its limit


#: how each :class:`core.safety.SafetyFault` bit is latched in the loop
SAFETY_TO_RUNTIME = {
    SafetyFault.PLAUSIBILITY: RuntimeFault.PLAUSIBILITY,
    SafetyFault.SENSOR_RANGE: RuntimeFault.SENSOR_RANGE,
    SafetyFault.JAM: RuntimeFault.JAM,
    SafetyFault.OVERRUN: RuntimeFault.OVERRUN,
    SafetyFault.BUS: RuntimeFault.BUS,
    SafetyFault.REFERENCE_LIMIT: RuntimeFault.LIMIT,
    SafetyFault.VOLTAGE_LIMIT: RuntimeFault.LIMIT,
}


def runtime_fault_bits(safety_bits: int) -> int:
    """The :class:`RuntimeFault` bits for a set of :class:`core.safety.SafetyFault` bits."""
    out = 0
    for src, dst in SAFETY_TO_RUNTIME.items():
        if safety_bits & src:
            out |= int(dst)
    return out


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

    def update(
        self, angle_deg: float, reference_deg: float, current_a: float | None = None
    ) -> float: ...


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
    warm_laws : laws the worker builds, ticks through :data:`app.runtime.laws.WARM_UP`
        and discards before its loop starts, so that a law of their kind installed
        later loads no compiled code beside the running loop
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
    stall_threshold_s : realtime wake-ups later than this are recorded with their cause
        in the stall table (:mod:`app.runtime.stalls`) [s]
    decimation : publish every N-th tick to the ring
    supervisor : the level-2 supervisor's limits (None: the defaults of
        :class:`core.safety.SupervisorConfig` with this config's period, overrun,
        voltage and reference limits)
    limp_home_self_test : run the limp-home self-test before the worker reports ready
        (None: in realtime pacing only, so lockstep traces stay bit-exact)
    limp_home_deg : the unit's measured limp-home (None: the data sheet's, with its
        manufacturing tolerance as the band)
    limp_home_band_deg : half-width of the self-test's band [deg]
    limp_home_timeout_s : the plate must be home within this time [s]
    """

    driver: DriverSpec = field(default_factory=DriverSpec)
    law: LawSpec | None = None
    warm_laws: tuple[LawSpec, ...] = ()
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
    stall_threshold_s: float = 2e-3
    decimation: int = 1
    supervisor: SupervisorConfig | None = None
    limp_home_self_test: bool | None = None
    limp_home_deg: float | None = None
    limp_home_band_deg: float = 1.0
    limp_home_timeout_s: float = 1.0

    def supervisor_config(self) -> SupervisorConfig:
        """The supervisor limits in effect (see ``supervisor``)."""
        if self.supervisor is not None:
            return self.supervisor
        return SupervisorConfig(
            period_s=self.period_s,
            max_consecutive_overruns=self.max_consecutive_overruns,
            voltage_limit_v=self.voltage_limit_v,
            reference_min_deg=self.reference_min_deg,
            reference_max_deg=self.reference_max_deg,
        )

    @property
    def runs_self_test(self) -> bool:
        """Whether the worker runs the limp-home self-test at start-up."""
        if self.limp_home_self_test is None:
            return self.pacing == "realtime"
        return self.limp_home_self_test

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
        if not self.stall_threshold_s > 0:
            raise ValueError(f"stall_threshold_s must be > 0, got {self.stall_threshold_s}")
        if self.decimation < 1:
            raise ValueError(f"decimation must be >= 1, got {self.decimation}")
        if not self.limp_home_band_deg > 0:
            raise ValueError(f"limp_home_band_deg must be > 0, got {self.limp_home_band_deg}")
        if not self.limp_home_timeout_s > 0:
            raise ValueError(f"limp_home_timeout_s must be > 0, got {self.limp_home_timeout_s}")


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
