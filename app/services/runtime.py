"""Connected units: a :class:`~app.runtime.UnitRuntime` handle per unit, supervised here.

In realtime pacing the units run in worker groups, one SCHED_FIFO process per CPU the
station may own (:func:`realtime_cpus`), each ticking up to ``units_per_core`` units: a
connect joins the unit to a group with room, else starts a group on a free CPU, else
answers 409 naming the capacity. A group whose last unit disconnects stops (its CPU is
free again). Lockstep units keep a worker process each.

``connect`` builds the worker's configuration from the unit's row (simulated address or
CAN bus settings) with the ``thesis`` control law for closed loop; ``disconnect`` stops
it (motor off). Live commands map the runtime's refusals to 409 answers. Telemetry
batches are read from the shared-memory ring for the WebSocket, decimated per client by
sequence number, so a client sees gaps as jumps in ``seq``.
"""

from __future__ import annotations

import concurrent.futures
import logging
import math
import os
import threading
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from typing import Any

from app.runtime import (
    UNITS_PER_CORE,
    DriverSpec,
    LawSpec,
    RuntimeCommandError,
    RuntimeConfig,
    RuntimeFault,
    UnitRuntime,
    WorkerDiedError,
    WorkerGroup,
)
from app.runtime.group import GroupConfig
from app.services.activation import warm_laws
from app.services.metrics import Gauge
from app.store import Conflict, Store, StoreError, paramsets, units
from app.store.models import Unit

log = logging.getLogger(__name__)
LAW_FACTORY = "app.services.laws:unit_law"
COMMAND_TIMEOUT_S = 10.0
#: how long ``status`` waits for the worker before reporting what its header shows
STATUS_TIMEOUT_S = 0.5


def realtime_cpus() -> list[int]:
    """The CPUs a realtime worker may be pinned to, highest first.

    One CPU is left to the app (the web server, the watchdog) whenever there are two or
    more: a busy-waiting SCHED_FIFO loop owns its CPU, and the lowest one is where the
    kernel and the server's threads find room.
    """
    try:
        allowed = sorted(os.sched_getaffinity(0), reverse=True)
    except (AttributeError, OSError):
        allowed = list(range((os.cpu_count() or 1) - 1, -1, -1))
    return allowed[:-1] if len(allowed) > 1 else allowed


class CapacityExceeded(Conflict):
    """Every worker group on every CPU a realtime worker may own is full."""


class NotConnected(Conflict):
    """The unit has no running worker."""


class RuntimeUnavailable(StoreError):
    """The worker could not start, or did not answer in time."""

    http_status = 503


@dataclass(frozen=True)
class LoopHealth:
    """The loop's timing health as its worker's header shows it (NaN quantiles: None)."""

    pacing: str
    period_s: float
    ticks: int
    lateness_p50_s: float | None
    lateness_p99_s: float | None
    lateness_max_s: float
    overruns: int
    longest_overrun_run: int
    compute_max_s: float
    granted: list[str]
    watchdog_trips: int


@dataclass
class UnitStatus:
    """A unit's loop state: connected or not, its mode, latched faults and health.

    Filled in steps by :meth:`RuntimeManager.status` (header first, then the worker's
    answer), hence mutable.
    """

    unit_id: int
    connected: bool
    alive: bool
    pid: int | None
    mode: str | None = None
    faults: list[str] = field(default_factory=list)
    fault_message: str | None = None
    #: when the first latched fault latched
    fault_at: datetime | None = None
    reference_deg: float | None = None
    voltage_v: float | None = None
    has_law: bool = False
    #: counts the laws set_law installed
    law_version: int | None = None
    #: False: the worker did not answer
    responding: bool = True
    crash: str | None = None
    health: LoopHealth | None = None
    #: the loop's most recent recorded stall and its cause, and when it was
    last_stall: str | None = None
    last_stall_at: datetime | None = None


#: a stall recorded this long after the latch still counts as its cause [s] (the record is
#: written once the late tick has run)
STALL_CAUSE_SLACK_S = 1.0


def causing_stall(stalls: list[Any], fault_wall_time_s: float | None) -> Any | None:
    """The stall that explains a latched overrun/watchdog fault: the last one recorded up to
    the latch (the loop keeps running with the motor off, so later stalls are not the
    cause); the last one when the latch time is unknown."""
    if not stalls:
        return None
    if fault_wall_time_s is None:
        return stalls[-1]
    before = [s for s in stalls if s.wall_time_s <= fault_wall_time_s + STALL_CAUSE_SLACK_S]
    return before[-1] if before else stalls[-1]


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def runtime_config(unit: Unit, pacing: str, limp_home_deg: float | None = None) -> RuntimeConfig:
    """The worker configuration for a registered unit (``limp_home_deg``: what its approved
    set measured, for the start-up self-test; None: the data sheet's)."""
    settings = dict(unit.connection_settings)
    if unit.connection_kind in ("simulated", "simulated-can"):
        address = settings.pop("address", "nominal")
        driver = DriverSpec(unit.connection_kind, {"unit": address, **settings})
    else:
        driver = DriverSpec("can", settings)
    # until a parameter set is activated: the thesis law with the data sheet's edges
    return RuntimeConfig(
        driver=driver,
        law=LawSpec(LAW_FACTORY, {}),
        # lockstep pacing has no deadlines to miss while a law loads its kernels
        warm_laws=warm_laws() if pacing == "realtime" else (),
        pacing=pacing,  # type: ignore[arg-type]
        limp_home_deg=limp_home_deg,
    )


def measured_limp_home_deg(session: Any, unit_id: int) -> float | None:
    """The limp-home the unit's approved set measured, if it has one."""
    approved = paramsets.approved_set(session, unit_id)
    value = (approved.content.get("dead_zone") or {}).get("limp_home_deg") if approved else None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        return None
    return float(value)


class RuntimeManager:
    """The app's connected units by unit id, and their worker groups by CPU (thread-safe).

    Parameters
    ----------
    store : the store (unit rows)
    pacing : ``realtime`` (worker groups) or ``lockstep`` (a worker process per unit)
    cpus : the CPUs worker groups are pinned to (default :func:`realtime_cpus`)
    units_per_core : the units one group ticks (``Settings.runtime_units_per_core``)
    """

    def __init__(
        self,
        store: Store,
        pacing: str = "realtime",
        cpus: list[int] | None = None,
        units_per_core: int = UNITS_PER_CORE,
    ) -> None:
        if units_per_core < 1:
            raise ValueError(f"units_per_core must be >= 1, got {units_per_core}")
        self.store = store
        self.pacing = pacing
        #: the CPUs worker groups are pinned to, one group per CPU
        self.cpus = realtime_cpus() if cpus is None else list(cpus)
        self.units_per_core = units_per_core
        self._runtimes: dict[int, UnitRuntime] = {}
        self._groups: dict[int, WorkerGroup] = {}
        self._group_of: dict[int, int] = {}  # unit id -> CPU of its group
        self._lock = threading.Lock()
        self._starting: dict[int, int | None] = {}

    def _place(self, unit_id: int, config: RuntimeConfig) -> int | None:
        """The CPU of the group the unit joins (lockstep: None); under the lock.

        A live group with room first (the lowest-numbered of them), else a new group on
        a free CPU; CapacityExceeded when every CPU's group is full.
        """
        if self.pacing != "realtime":
            return None
        load: dict[int, int] = {}
        for uid, cpu in list(self._group_of.items()) + list(self._starting.items()):
            if cpu is not None and uid != unit_id and (uid in self._starting or self._alive(uid)):
                load[cpu] = load.get(cpu, 0) + 1
        for cpu in self.cpus:
            group = self._groups.get(cpu)
            if group is not None and group.is_alive() and load.get(cpu, 0) < group.capacity:
                return cpu
        for cpu in self.cpus:
            group = self._groups.get(cpu)
            if load.get(cpu, 0) == 0 and (group is None or not group.is_alive()):
                self._groups[cpu] = WorkerGroup(
                    GroupConfig(config, cpu, self.units_per_core), name=f"cpu{cpu}"
                )
                return cpu
        total = self.units_per_core * len(self.cpus)
        raise CapacityExceeded(
            f"unit {unit_id}: this station runs at most {total} realtime unit(s): "
            f"{self.units_per_core} per core on the {len(self.cpus)} CPU(s) it may own "
            f"(CPUs {sorted(self.cpus)}), and all are connected; disconnect a unit first"
        )

    def _alive(self, unit_id: int) -> bool:
        runtime = self._runtimes.get(unit_id)
        return runtime is not None and runtime.is_alive()

    def placement(self) -> dict[int, list[int]]:
        """The connected realtime units by the CPU of their worker group."""
        with self._lock:
            out: dict[int, list[int]] = {}
            for uid, cpu in sorted(self._group_of.items()):
                if self._alive(uid):
                    out.setdefault(cpu, []).append(uid)
            return out

    def _release_group(self, cpu: int | None) -> None:
        """Stop the group on ``cpu`` if no unit is in it or joining it any more."""
        if cpu is None:
            return
        with self._lock:
            busy = any(c == cpu for c in self._group_of.values()) or any(
                c == cpu for c in self._starting.values()
            )
            group = None if busy else self._groups.pop(cpu, None)
        if group is not None:
            group.close()

    # --- life cycle -----------------------------------------------------------------
    def connect(self, unit_id: int) -> UnitStatus:
        """Start (or restart a crashed) worker for the unit; 409 if it already runs."""
        with self.store.session() as session:
            unit = units.get_unit(session, unit_id)
            config = runtime_config(unit, self.pacing, measured_limp_home_deg(session, unit_id))
        with self._lock:
            existing = self._runtimes.get(unit_id)
            if unit_id in self._starting or (existing is not None and existing.is_alive()):
                raise Conflict(f"unit {unit_id} is already connected")
            self._group_of.pop(unit_id, None)
            cpu = self._place(unit_id, config)
            self._starting[unit_id] = cpu
            group = None if cpu is None else self._groups[cpu]
        started = False
        try:
            if existing is not None:
                existing.close()
            if cpu is not None:
                config = replace(config, cpu=cpu)
            runtime = UnitRuntime(config, name=f"unit-{unit_id}", group=group)
            try:
                runtime.start()
            except Exception as exc:  # RuntimeStartError, or the OS refusing a process
                log.exception("unit %s: runtime worker did not start", unit_id)
                runtime.close()
                raise RuntimeUnavailable(f"unit {unit_id}: worker did not start: {exc}") from None
            with self._lock:
                self._runtimes[unit_id] = runtime
                if cpu is not None:
                    self._group_of[unit_id] = cpu
            started = True
        finally:
            with self._lock:
                self._starting.pop(unit_id, None)
            if not started:
                self._release_group(cpu)
        return self.status(unit_id)

    def disconnect(self, unit_id: int) -> UnitStatus:
        """Stop the unit's loop (motor off), take it out of its group, free its memory."""
        with self._lock:
            runtime = self._runtimes.pop(unit_id, None)
            cpu = self._group_of.pop(unit_id, None)
        if runtime is None:
            raise NotConnected(f"unit {unit_id} is not connected")
        runtime.close()
        self._release_group(cpu)
        return UnitStatus(unit_id=unit_id, connected=False, alive=False, pid=None)

    def close_all(self) -> None:
        """Stop every worker and group (app shutdown)."""
        with self._lock:
            runtimes = list(self._runtimes.values())
            self._runtimes.clear()
            self._group_of.clear()
            groups = list(self._groups.values())
            self._groups.clear()
        for runtime in runtimes:
            try:
                runtime.close()
            except Exception:
                log.exception("stopping %s failed", runtime.name)
        for group in groups:
            try:
                group.close()
            except Exception:
                log.exception("stopping worker group %s failed", group.name)

    def runtime(self, unit_id: int) -> UnitRuntime:
        """The unit's worker handle (NotConnected when it has none)."""
        with self._lock:
            runtime = self._runtimes.get(unit_id)
        if runtime is None:
            raise NotConnected(
                f"unit {unit_id} is not connected; POST /api/units/{unit_id}/connect first"
            )
        return runtime

    def check_ready(self, unit_id: int) -> None:
        """Conflict unless the unit's worker runs with no latched fault (jobs check it)."""
        runtime = self.runtime(unit_id)
        if not runtime.is_alive():
            raise Conflict(f"unit {unit_id}: the worker is not running; connect again")
        if runtime.faulted:
            status = self.status(unit_id)
            raise Conflict(
                f"unit {unit_id}: fault latched ({status.fault_message or status.faults}); "
                f"POST /api/units/{unit_id}/reset-fault first"
            )

    # --- commands -------------------------------------------------------------------
    def _request(self, unit_id: int, name: str, **args: Any) -> Any:
        runtime = self.runtime(unit_id)
        try:
            return runtime.request(name, timeout_s=COMMAND_TIMEOUT_S, **args)
        except RuntimeCommandError as exc:
            raise Conflict(f"unit {unit_id}: {exc}") from None
        except WorkerDiedError as exc:
            raise Conflict(f"unit {unit_id}: {exc}; connect again to restart it") from None
        except concurrent.futures.TimeoutError:
            raise RuntimeUnavailable(f"unit {unit_id}: worker did not answer {name!r}") from None

    def set_mode(self, unit_id: int, mode: str) -> UnitStatus:
        """Switch the loop's mode (off, voltage, closed_loop)."""
        self._request(unit_id, "set_mode", mode=mode)
        return self.status(unit_id)

    # The value and the mode change go as one command (``enter``), so a refusal of
    # either (a latched fault, a running experiment) leaves the stored setpoint as it was.
    def step(self, unit_id: int, angle_deg: float) -> UnitStatus:
        """Set the reference angle, entering closed loop if the loop is not in it."""
        self._request(unit_id, "set_reference", reference_deg=angle_deg, enter=True)
        return self.status(unit_id)

    def set_voltage(self, unit_id: int, voltage_v: float) -> UnitStatus:
        """Set the open-loop voltage, entering voltage mode if the loop is not in it."""
        self._request(unit_id, "set_voltage", voltage_v=voltage_v, enter=True)
        return self.status(unit_id)

    def reset_fault(self, unit_id: int) -> UnitStatus:
        """Clear a latched fault (the motor stays off until a mode is chosen)."""
        runtime = self.runtime(unit_id)
        try:
            runtime.reset_fault()
        except RuntimeCommandError as exc:
            raise Conflict(f"unit {unit_id}: {exc}") from None
        except WorkerDiedError as exc:
            raise Conflict(f"unit {unit_id}: {exc}; connect again to restart it") from None
        except concurrent.futures.TimeoutError:
            raise RuntimeUnavailable(
                f"unit {unit_id}: worker did not answer 'reset_fault'; the fault stays latched"
            ) from None
        return self.status(unit_id)

    # --- state ----------------------------------------------------------------------
    def status(self, unit_id: int) -> UnitStatus:
        """The unit's loop state and health (``connected`` False when it has no worker)."""
        with self._lock:
            runtime = self._runtimes.get(unit_id)
        if runtime is None:
            return UnitStatus(unit_id=unit_id, connected=False, alive=False, pid=None)
        h = runtime.health()
        health = LoopHealth(
            pacing=h.pacing,
            period_s=h.period_s,
            ticks=h.ticks,
            lateness_p50_s=_finite(h.lateness_p50_s),
            lateness_p99_s=_finite(h.lateness_p99_s),
            lateness_max_s=h.lateness_max_s,
            overruns=h.overruns,
            longest_overrun_run=h.longest_overrun_run,
            compute_max_s=h.compute_max_s,
            granted=[g.name or "" for g in type(h.granted) if g and h.granted & g],
            watchdog_trips=h.watchdog_trips,
        )
        out = UnitStatus(
            unit_id=unit_id, connected=True, alive=runtime.is_alive(), pid=runtime.pid,
            health=health,
        )  # fmt: skip
        if runtime.crash is not None:
            out.crash = f"worker exited with code {runtime.crash.exitcode}"
        if out.alive:
            try:
                state = runtime.request("status", timeout_s=STATUS_TIMEOUT_S)
            except (WorkerDiedError, concurrent.futures.TimeoutError):
                return self._unanswered(out, runtime, h)
            out.mode = state["mode"]
            out.faults = list(state["fault_names"])
            out.fault_message = state["fault_message"]
            if state.get("fault_wall_time_s") is not None:
                out.fault_at = datetime.fromtimestamp(state["fault_wall_time_s"], tz=UTC)
            out.reference_deg = state["reference_deg"]
            out.voltage_v = state["voltage_v"]
            out.has_law = bool(state["has_law"])
            out.law_version = state.get("law_version")
        elif h.faults:
            out.faults = [f.name or "" for f in RuntimeFault if f and h.faults & f]
        if {"OVERRUN", "WATCHDOG"} & set(out.faults):
            _, stalls = runtime.reader().stalls()
            fault_s = out.fault_at.timestamp() if out.fault_at is not None else None
            last = causing_stall(stalls, fault_s)
            if last is not None:
                out.last_stall = last.line()
                out.last_stall_at = datetime.fromtimestamp(last.wall_time_s, tz=UTC)
        return out

    @staticmethod
    def _unanswered(out: UnitStatus, runtime: UnitRuntime, h: Any) -> UnitStatus:
        """The state of a worker that did not answer: what its header and watchdog show."""
        out.responding = False
        out.mode = h.mode.name.lower() if h.mode is not None else None
        bits = RuntimeFault(int(h.faults))
        if h.force_disable or runtime.watchdog_trip is not None:
            bits |= RuntimeFault.WATCHDOG
            out.mode = "off"  # the watchdog holds the motor off whatever the loop last set
        out.faults = [f.name or "" for f in RuntimeFault if f and bits & f]
        out.fault_message = f"the worker did not answer within {STATUS_TIMEOUT_S} s" + (
            "; the watchdog has forced the motor off" if bits & RuntimeFault.WATCHDOG else ""
        )
        return out

    def connected_ids(self) -> list[int]:
        with self._lock:
            return sorted(self._runtimes)

    def telemetry(
        self, unit_id: int, seq: int | None, decimation: int, max_records: int = 2000
    ) -> dict[str, Any]:
        """New samples since ``seq`` (None: from now), every ``decimation``-th by sequence.

        Returns ``{"next_seq", "lost", "fields", "samples"}`` where ``samples`` is a list
        of rows in ``fields`` order (NaN as null) and ``lost`` counts records overwritten
        before they could be read.
        """
        reader = self.runtime(unit_id).reader()
        start = reader.head if seq is None else seq
        records, next_seq, lost = reader.read_since(start, max_records)
        if decimation > 1 and len(records):
            records = records[records["seq"] % decimation == 0]
        fields = list(records.dtype.names or ())
        rows = [
            [None if isinstance(v, float) and not math.isfinite(v) else v for v in row]
            for row in records.tolist()
        ]
        return {"next_seq": next_seq, "lost": lost, "fields": fields, "samples": rows}

    def gauges(self) -> list[Gauge]:
        """Loop health of every connected unit, for ``/metrics``."""
        with self._lock:
            items = sorted(self._runtimes.items())
        families: dict[str, tuple[str, list[tuple[tuple[tuple[str, str], ...], float]]]] = {
            "throttlelab_loop_alive": ("1 when the unit's worker runs.", []),
            "throttlelab_loop_lateness_p50_seconds": ("Loop lateness median.", []),
            "throttlelab_loop_lateness_p99_seconds": ("Loop lateness 99th percentile.", []),
            "throttlelab_loop_lateness_max_seconds": ("Largest loop lateness.", []),
            "throttlelab_loop_overruns": ("Missed deadlines since the worker started.", []),
            "throttlelab_loop_longest_overrun_run": ("Longest run of missed deadlines.", []),
            "throttlelab_loop_ticks": ("Loop ticks since the worker started.", []),
            "throttlelab_loop_faults": ("Latched runtime fault bits.", []),
        }
        for unit_id, runtime in items:
            labels = (("unit_id", str(unit_id)),)
            h = runtime.health()
            values = {
                "throttlelab_loop_alive": 1.0 if runtime.is_alive() else 0.0,
                "throttlelab_loop_lateness_p50_seconds": h.lateness_p50_s,
                "throttlelab_loop_lateness_p99_seconds": h.lateness_p99_s,
                "throttlelab_loop_lateness_max_seconds": h.lateness_max_s,
                "throttlelab_loop_overruns": float(h.overruns),
                "throttlelab_loop_longest_overrun_run": float(h.longest_overrun_run),
                "throttlelab_loop_ticks": float(h.ticks),
                "throttlelab_loop_faults": float(int(h.faults)),
            }
            for name, value in values.items():
                families[name][1].append((labels, value))
        return [Gauge(name, text, tuple(samples)) for name, (text, samples) in families.items()]
