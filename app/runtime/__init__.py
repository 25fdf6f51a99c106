"""The real-time runtime: one worker process per unit with the 1 ms loop.

App side: :class:`UnitRuntime` (start/stop/restart, commands, watchdog) and
:class:`TelemetryReader` (ring buffer and health in shared memory). Worker side:
:mod:`app.runtime.worker`, :mod:`app.runtime.pacing`, :mod:`app.runtime.loop`.
"""

from app.runtime.layout import RECORD_DTYPE, TelemetrySegment
from app.runtime.protocol import (
    COMMANDS,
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
    "ControlLaw",
    "CrashReport",
    "DriverSpec",
    "ExperimentHandle",
    "ExperimentRecord",
    "Granted",
    "HealthSnapshot",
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
    "lateness_percentiles_s",
]
