"""The real-time runtime: the 1 ms loop of each unit, in worker processes.

Realtime units run in worker groups (:mod:`app.runtime.group`: one SCHED_FIFO process
per core ticking several units); lockstep units in a worker process each.

App side: :class:`UnitRuntime` (start/stop/restart, commands, watchdog) and
:class:`TelemetryReader` (ring buffer and health in shared memory). Worker side:
:mod:`app.runtime.worker`, :mod:`app.runtime.pacing`, :mod:`app.runtime.loop`.
"""

from app.runtime.group import GroupConfig, HostedProcess, WorkerGroup
from app.runtime.layout import RECORD_DTYPE, TelemetrySegment
from app.runtime.protocol import (
    COMMANDS,
    UNITS_PER_CORE,
    ControlLaw,
    DriverSpec,
    ExperimentRecord,
    Granted,
    LawSpec,
    Mode,
    RuntimeCommandError,
    RuntimeConfig,
    RuntimeFault,
    RuntimeStartError,
    WorkerDiedError,
)
from app.runtime.reader import HealthSnapshot, TelemetryReader, lateness_percentiles_s
from app.runtime.supervisor import (
    CrashReport,
    ExperimentHandle,
    UnitRuntime,
    Watchdog,
    WatchdogTrip,
)

__all__ = [
    "COMMANDS",
    "RECORD_DTYPE",
    "UNITS_PER_CORE",
    "ControlLaw",
    "CrashReport",
    "DriverSpec",
    "ExperimentHandle",
    "ExperimentRecord",
    "Granted",
    "GroupConfig",
    "HealthSnapshot",
    "HostedProcess",
    "LawSpec",
    "Mode",
    "RuntimeCommandError",
    "RuntimeConfig",
    "RuntimeFault",
    "RuntimeStartError",
    "TelemetryReader",
    "TelemetrySegment",
    "UnitRuntime",
    "Watchdog",
    "WatchdogTrip",
    "WorkerDiedError",
    "WorkerGroup",
    "lateness_percentiles_s",
]
