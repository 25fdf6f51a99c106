"""Worker groups: several units' loops ticked by one real-time worker process per core.

A busy-waiting SCHED_FIFO process owns its CPU, so a station runs one such process per
CPU it may own and puts several units in it: a group. Its control thread (the process's
main thread, pinned and SCHED_FIFO) ticks every member once per period, each in a slot
of its own (:class:`app.runtime.pacing.GroupPacer`: the capacity's slots spread over the
period, so a member's deadline does not wait for every other member's tick). Each
member keeps everything a one-unit worker has: its own driver, law,
:class:`~app.runtime.loop.UnitLoop`, command pipe and event pipe, shared-memory ring
and header, heartbeat (so its own watchdog in the app), latched faults and law
preparer. A fault in one member turns only that
member's motor off; a member that stops leaves between two ticks; a crash of the whole
process ends every member's event pipe, so each member's handle reports the crash and
each member's watchdog has already forced its motor off if the loop had stalled.

App side: :class:`WorkerGroup` starts the process and hosts units in it; a member's
:class:`~app.runtime.supervisor.UnitRuntime` sees its membership as a process
(:class:`HostedProcess`: alive while it is a member and the group runs). The unit's two
pipe ends travel to the running group over the group's control socket (``SCM_RIGHTS``,
:func:`multiprocessing.reduction.send_handle`), so the app keeps talking to each member
exactly as to a one-unit worker.

Group side (:func:`group_main`): a helper thread reads the control socket and builds a
joining unit (driver, law, self-test, a priming tick) at one SCHED_FIFO priority below
the control thread on its CPU (as :class:`app.runtime.laws.LawPreparer` does, so it
never holds the GIL while preempted by another process), then hands it to the pacer; a
reaper thread tears down a unit that left (motor already off) and reports it.
"""

from __future__ import annotations

import contextlib
import copy
import gc
import importlib
import logging
import multiprocessing as mp
import os
import queue
import signal
import sys
import threading
import time
import traceback
from concurrent.futures import Future
from dataclasses import dataclass, replace
from multiprocessing.connection import Connection
from multiprocessing.reduction import recv_handle, send_handle
from typing import Any

from app.runtime import layout as L
from app.runtime.laws import Scheduling, prepare_law
from app.runtime.loop import GuardedDriver, UnitLoop
from app.runtime.pacing import (
    GroupPacer,
    Runner,
    apply_realtime_privileges,
    drop_realtime_privileges,
)
from app.runtime.protocol import ControlLaw, Granted, LawSpec, RuntimeConfig, RuntimeStartError
from app.runtime.worker import (
    COMMAND_MODULES,
    GIL_SWITCH_INTERVAL_S,
    UnitRefused,
    _Sender,
    build_unit,
    mark_running,
    open_driver,
    release_driver,
)
from app.threads import limit_blas_threads
from hardware.base import ThrottleDriver

log = logging.getLogger("app.runtime")


@dataclass(frozen=True)
class GroupConfig:
    """A worker group's pacing and placement.

    ``pacing`` is a unit's configuration: the period, spin, stall threshold and
    SCHED_FIFO priority of the group (every member must have the same period), and the
    driver and laws whose code the group loads at start-up (:func:`warm_unit`); ``cpu`` is the
    CPU the control thread is pinned to; ``capacity`` the most units it hosts.
    """

    pacing: RuntimeConfig
    cpu: int | None
    capacity: int

    def __post_init__(self) -> None:
        if self.capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {self.capacity}")
        if self.pacing.pacing != "realtime":
            raise ValueError("a worker group paces realtime units only")


# --- the group process -------------------------------------------------------------------
@dataclass
class _Member:
    key: str
    runner: Runner | None  # None: refused before its runner existed
    segment: L.TelemetrySegment
    sender: _Sender
    conns: tuple[Connection, Connection]
    drivers: list[ThrottleDriver]


class _GroupHost:
    """The group process's bookkeeping: joins (helper thread) and leaves (reaper)."""

    def __init__(
        self, settings: GroupConfig, ctl: Connection, warmed: ControlLaw | None = None
    ) -> None:
        self.settings = settings
        #: prepared laws by spec: a joining unit gets a copy (building one takes about a
        #: second of CPU, at SCHED_FIFO on the group's CPU: long enough for the kernel's
        #: realtime throttling to stop every member for tens of milliseconds)
        self._laws: dict[str, ControlLaw] = {}
        if warmed is not None and settings.pacing.law is not None:
            self._laws[self._law_key(settings.pacing.law)] = warmed
        self.ctl = ctl
        self._ctl_lock = threading.Lock()
        cfg = settings.pacing
        self.pacer = GroupPacer(
            round(cfg.period_s * 1e9),
            round(cfg.spin_s * 1e9),
            round(cfg.stall_threshold_s * 1e9),
            hold_open=True,
            on_leave=self._left,
            slots=settings.capacity,
        )
        self.members: dict[int, _Member] = {}  # by id(runner)
        self._lock = threading.Lock()
        self._leaving: queue.SimpleQueue[Runner | None] = queue.SimpleQueue()
        self.granted = Granted.NONE
        self.line = ""
        #: the scheduling a joining unit is built at (set once the control thread has its own)
        self.helper: Scheduling | None = None
        self.ready = threading.Event()

    def take_helper_scheduling(self) -> None:
        """Run the calling thread, and the threads it starts (a member's sender, receiver
        and law preparer), on the group's CPU one FIFO priority below the control thread.

        So no other thread of the process runs Python in parallel with the control
        thread: on another CPU, every event a sender pickles takes the GIL from the
        control thread for a switch interval at a time (during joins, runs of missed
        deadlines for every member). Here they run while the control thread sleeps, and
        nothing but the control thread preempts one of them while it holds the GIL.
        """
        if self.helper is not None:
            self.helper.apply()

    def send(self, msg: tuple[Any, ...]) -> None:
        with self._ctl_lock, contextlib.suppress(OSError, ValueError):
            self.ctl.send(msg)

    # helper thread ----------------------------------------------------------------------
    def serve(self) -> None:
        """Read the control socket until ``close`` or the app is gone."""
        self.ready.wait()
        self.take_helper_scheduling()
        while True:
            try:
                msg = self.ctl.recv()
            except (EOFError, OSError):
                break
            if msg[0] == "close":
                break
            if msg[0] == "add":
                _, key, config, segment_name = msg
                try:
                    cmd_fd = recv_handle(self.ctl)
                    evt_fd = recv_handle(self.ctl)
                except (EOFError, OSError):
                    break
                self._add(key, config, segment_name, cmd_fd, evt_fd)
        self.pacer.close()

    def _add(
        self, key: str, config: RuntimeConfig, segment_name: str, cmd_fd: int, evt_fd: int
    ) -> None:
        cmd_conn = Connection(cmd_fd, writable=False)
        evt_conn = Connection(evt_fd, readable=False)
        segment = L.TelemetrySegment.attach(segment_name)
        sender = _Sender(evt_conn)
        drivers: list[ThrottleDriver] = []
        try:
            self._check(config)
            # the group loaded the laws' code at start-up (warm_unit): not again here
            unit = replace(config, warm_laws=())
            runner, self_test = build_unit(
                unit, segment, cmd_conn, sender, drivers, make_law=self.law_for
            )
            runner.prime()  # the unit's first tick, outside the schedule
        except Exception as exc:
            reason = str(exc) if isinstance(exc, UnitRefused) else f"{type(exc).__name__}: {exc}"
            sender.put(("startup_error", reason))
            self._teardown(_Member(key, None, segment, sender, (cmd_conn, evt_conn), drivers))
            self.send(("left", key, 1))
            return
        member = _Member(key, runner, segment, sender, (cmd_conn, evt_conn), drivers)
        with self._lock:
            self.members[id(runner)] = member
        hdr = segment.header_mv
        hdr[L.H_GC_RUNS] = 0
        mark_running(hdr, config, self.granted)
        self.pacer.join(runner)
        sender.put(
            (
                "ready",
                {
                    "pid": os.getpid(),
                    "granted": int(self.granted),
                    "line": self.line,
                    "self_test": self_test,
                },
            )
        )
        self.send(("added", key))

    @staticmethod
    def _law_key(spec: LawSpec) -> str:
        return repr((spec.factory, sorted(spec.kwargs.items())))

    def law_for(self, spec: LawSpec) -> ControlLaw:
        """A fresh law for ``spec``: a copy of the one prepared for an earlier unit."""
        key = self._law_key(spec)
        law = self._laws.get(key)
        if law is None:
            law = self._laws[key] = prepare_law(spec)
        return copy.deepcopy(law)

    def _check(self, config: RuntimeConfig) -> None:
        group = self.settings.pacing
        if config.pacing != "realtime":
            raise UnitRefused(f"a worker group runs realtime units, not {config.pacing!r}")
        if config.period_s != group.period_s:
            raise UnitRefused(
                f"period_s={config.period_s} differs from the group's {group.period_s} s"
            )

    # control thread (on_leave) and reaper ------------------------------------------------
    def _left(self, runner: Runner) -> None:
        self._leaving.put(runner)  # never blocks the control thread

    def reap(self) -> None:
        """Tear down the units that left (the motor is already off)."""
        self.ready.wait()
        self.take_helper_scheduling()
        while (runner := self._leaving.get()) is not None:
            with self._lock:
                member = self.members.pop(id(runner), None)
            if member is None:
                continue
            member.segment.header_mv[L.H_STATE] = L.STATE_STOPPED
            self._teardown(member)
            self.send(("left", member.key, 0))

    def stop_reaper(self) -> None:
        self._leaving.put(None)

    @staticmethod
    def _teardown(member: _Member) -> None:
        if member.runner is not None:
            member.runner.laws.close()
        for driver in member.drivers:
            release_driver(driver)
        member.sender.close()  # sends what is queued (the stop's reply) first
        for conn in member.conns:
            with contextlib.suppress(OSError):
                conn.close()
        with contextlib.suppress(Exception):
            member.segment.close()

    def remaining(self) -> list[_Member]:
        with self._lock:
            out = list(self.members.values())
            self.members.clear()
        return out


#: driver kinds a group opens a scratch instance of at start-up to load their code (a
#: bus driver is not opened twice: its code is plain Python, nothing to load)
WARMED_DRIVERS = ("simulated", "simulated-can")


def warm_unit(config: RuntimeConfig) -> ControlLaw | None:
    """Load the code a unit like ``config`` runs, before the group's loop starts.

    Ticks a scratch loop (its own segment, a copy of the law and a scratch simulated
    driver) in open and closed loop: the first calls of a law's or a simulator's
    compiled kernels load them, tens to hundreds of milliseconds holding the GIL; in a
    joining unit's build that would stall every running member. Returns the prepared
    law of ``config`` (None without one).
    """
    for spec in config.warm_laws:
        prepare_law(spec)
    law = prepare_law(config.law) if config.law is not None else None
    if config.driver.name not in WARMED_DRIVERS:
        return law
    segment = L.TelemetrySegment.create(256)
    scratch = copy.deepcopy(law)
    driver = open_driver(config.driver)
    try:
        loop = UnitLoop(
            GuardedDriver(driver, segment.header_mv),
            scratch,
            replace(config, ring_capacity=256),
            segment,
            lambda _event: None,
        )
        loop.handle(0, "set_voltage", {"voltage_v": 1.0})
        loop.handle(0, "set_mode", {"mode": "voltage"})
        for _ in range(WARM_TICKS):
            loop.tick()
        if scratch is not None:
            loop.handle(0, "set_mode", {"mode": "closed_loop"})
            for _ in range(WARM_TICKS):
                loop.tick()
        loop.handle(0, "set_mode", {"mode": "off"})
        del loop
    finally:
        release_driver(driver)
        segment.close()
    return law


#: ticks of each mode in :func:`warm_unit`
WARM_TICKS = 100


def group_main(settings: GroupConfig, ctl: Connection) -> None:
    """Entry point of a worker group process."""
    limit_blas_threads()  # before any law runs a matrix routine (see app.threads)
    for module in COMMAND_MODULES:
        importlib.import_module(module)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the app stops us, not the terminal
    try:
        warmed = warm_unit(settings.pacing)
    except Exception as exc:
        with contextlib.suppress(OSError):
            ctl.send(("startup_error", f"warming a unit's code: {type(exc).__name__}: {exc}"))
        raise SystemExit(1) from None
    host = _GroupHost(settings, ctl, warmed)
    # helpers start before the control thread takes its CPU and SCHED_FIFO (threads
    # inherit both); once it has, they take the scheduling just below it
    serve = threading.Thread(target=host.serve, name="group-admin", daemon=True)
    reaper = threading.Thread(target=host.reap, name="group-reaper", daemon=True)
    serve.start()
    reaper.start()
    sys.setswitchinterval(GIL_SWITCH_INTERVAL_S)

    def count_gc(phase: str, _info: dict[str, Any]) -> None:
        if phase == "start":
            for runner in host.pacer.members:
                runner.loop.header[L.H_GC_RUNS] += 1

    gc.collect()
    gc.freeze()
    gc.disable()
    gc.callbacks.append(count_gc)
    host.granted, host.line = apply_realtime_privileges(replace(settings.pacing, cpu=settings.cpu))
    host.line += f"; worker group of up to {settings.capacity} units (pid {os.getpid()})"
    if host.granted & Granted.AFFINITY or host.granted & Granted.SCHED_FIFO:
        host.helper = Scheduling.of_this_thread().below()
    host.send(("ready", {"pid": os.getpid(), "granted": int(host.granted), "line": host.line}))
    host.ready.set()
    try:
        host.pacer.run()
    except BaseException:
        detail = traceback.format_exc()
        for runner in host.pacer.members:
            with contextlib.suppress(Exception):
                runner.loop.driver.disable()
        for member in host.remaining():
            member.sender.put(("crash", detail))
            host._teardown(member)
        raise
    finally:
        drop_realtime_privileges()  # the shutdown runs as an ordinary thread
        gc.callbacks.remove(count_gc)
        gc.enable()
    host.stop_reaper()
    reaper.join(10)
    for member in host.remaining():  # the group closed with members still in it
        member.segment.header_mv[L.H_STATE] = L.STATE_STOPPED
        host._teardown(member)


# --- the app side --------------------------------------------------------------------------
def reaped(proc: Any, timeout_s: float) -> bool:
    """Wait up to ``timeout_s`` until ``proc`` has exited *and* been reaped.

    ``join`` returns as soon as the child's sentinel closes, which can be a moment before
    the exit status is collectable; ``is_alive`` then still says True. Poll the exit code
    until it is there.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        proc.join(max(0.0, min(0.05, deadline - time.monotonic())))
        if proc.exitcode is not None:
            return True
        if time.monotonic() >= deadline:
            return False


class HostedProcess:
    """A unit's membership of a group, seen as its worker process by the unit's handle.

    Alive while the unit is a member and the group runs; ``exitcode`` is 0 once the
    unit left after a stop, 1 when the group refused it, the group process's exit code
    when the group died with the unit in it.
    """

    def __init__(self, group: WorkerGroup, key: str) -> None:
        self.group = group
        self.key = key
        self.exitcode: int | None = None
        self._done = threading.Event()

    @property
    def pid(self) -> int | None:
        return self.group.pid

    def is_alive(self) -> bool:
        return not self._done.is_set()

    def join(self, timeout: float | None = None) -> None:
        self._done.wait(timeout)

    def kill(self) -> None:
        """The unit does not leave: kill the whole group (it is stuck for every member)."""
        self.group.kill()

    def _end(self, exitcode: int | None) -> None:
        if not self._done.is_set():
            self.exitcode = exitcode
            self._done.set()


class WorkerGroup:
    """A worker group process on one CPU, hosting up to ``settings.capacity`` units."""

    def __init__(self, settings: GroupConfig, *, name: str = "group") -> None:
        self.settings = settings
        self.name = name
        self._ctx = mp.get_context("spawn")
        self._proc: Any = None
        self._ctl: Connection | None = None
        self._lock = threading.Lock()  # the control socket's writers, membership
        self._start_lock = threading.Lock()
        self._ready: Future[dict[str, Any]] = Future()
        self._members: dict[str, HostedProcess] = {}
        self._keys = 0
        self.info: dict[str, Any] = {}

    @property
    def cpu(self) -> int | None:
        return self.settings.cpu

    @property
    def capacity(self) -> int:
        return self.settings.capacity

    @property
    def pid(self) -> int | None:
        return None if self._proc is None else self._proc.pid

    @property
    def exitcode(self) -> int | None:
        return None if self._proc is None else self._proc.exitcode

    def is_alive(self) -> bool:
        return self._proc is not None and self._proc.is_alive()

    def members(self) -> list[str]:
        with self._lock:
            return list(self._members)

    def start(self, timeout_s: float = 60.0) -> dict[str, Any]:
        """Start the group process (once) and wait until its control thread runs."""
        with self._start_lock:
            if self._proc is not None:
                if not self.is_alive():
                    raise RuntimeStartError(f"{self.name}: the group's process has exited")
                return self.info
            ctl, child = self._ctx.Pipe(duplex=True)  # a socket pair (fds travel on it)
            self._ready = Future()
            proc = self._ctx.Process(
                target=group_main,
                args=(self.settings, child),
                name=f"throttlelab-group-{self.name}",
                daemon=True,
            )
            proc.start()
            child.close()
            self._proc, self._ctl = proc, ctl
            threading.Thread(
                target=self._read, args=(ctl, proc), name="group-events", daemon=True
            ).start()
            try:
                self.info = self._ready.result(timeout_s)
            except TimeoutError:
                self.kill()
                raise RuntimeStartError(
                    f"{self.name}: group not ready after {timeout_s} s"
                ) from None
            log.info("%s: worker group pid %s: %s", self.name, proc.pid, self.info["line"])
            return self.info

    def host(
        self, config: RuntimeConfig, segment_name: str, cmd_end: Connection, evt_end: Connection
    ) -> HostedProcess:
        """Hand a unit's pipe ends and configuration to the group; the unit's handle then
        waits for its ``ready`` (or ``startup_error``) on its own event pipe."""
        with self._lock:
            if not self.is_alive() or self._ctl is None:
                raise RuntimeStartError(f"{self.name}: the group's process is not running")
            self._keys += 1
            key = f"{self._keys}"
            member = self._members[key] = HostedProcess(self, key)
            try:
                self._ctl.send(("add", key, config, segment_name))
                pid = self._proc.pid
                send_handle(self._ctl, cmd_end.fileno(), pid)
                send_handle(self._ctl, evt_end.fileno(), pid)
            except (OSError, ValueError) as exc:
                self._members.pop(key, None)
                raise RuntimeStartError(f"{self.name}: cannot hand the unit over: {exc}") from None
        return member

    def close(self, timeout_s: float = 10.0) -> int | None:
        """Stop the group (members still in it stop with it, motor off)."""
        proc = self._proc
        if proc is None:
            return None
        with self._lock, contextlib.suppress(OSError, ValueError):
            if self._ctl is not None:
                self._ctl.send(("close",))
        proc.join(timeout_s)
        if proc.is_alive():
            self.kill()
        return proc.exitcode  # type: ignore[no-any-return]

    def kill(self) -> None:
        proc = self._proc
        if proc is not None and proc.is_alive():
            proc.kill()
            proc.join(5.0)

    def _read(self, conn: Connection, proc: Any) -> None:
        while True:
            try:
                msg = conn.recv()
            except (EOFError, OSError):
                break
            kind = msg[0]
            if kind == "ready":
                self._ready.set_result(msg[1])
            elif kind == "startup_error":
                self._ready.set_exception(RuntimeStartError(f"{self.name}: {msg[1]}"))
            elif kind == "left":
                with self._lock:
                    member = self._members.pop(msg[1], None)
                if member is not None:
                    member._end(msg[2])
        reaped(proc, 5.0)
        if not self._ready.done():
            self._ready.set_exception(
                RuntimeStartError(f"{self.name}: group exited with code {proc.exitcode}")
            )
        with self._lock:
            members = list(self._members.values())
            self._members.clear()
        for member in members:
            member._end(proc.exitcode)
        with contextlib.suppress(OSError):
            conn.close()
