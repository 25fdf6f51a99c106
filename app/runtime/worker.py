"""The worker process: opens the unit, builds the law, runs the paced loop.

Started by :class:`app.runtime.supervisor.UnitRuntime` with the ``spawn`` start method,
so it has its own interpreter (and GIL). Replies and events go back through a sender
thread, so a slow app (or a large experiment record) never blocks the control thread.
"""

from __future__ import annotations

import contextlib
import gc
import importlib
import os
import queue
import signal
import sys
import threading
import traceback
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any

import numpy as np

from app.runtime import layout as L
from app.runtime.inbox import CommandInbox
from app.runtime.laws import prepare_law
from app.runtime.loop import GuardedDriver, UnitLoop
from app.runtime.pacing import Runner, apply_realtime_privileges, drop_realtime_privileges
from app.runtime.protocol import (
    ControlLaw,
    DriverSpec,
    ExperimentRecord,
    Granted,
    LawSpec,
    RuntimeConfig,
)
from app.runtime.selftest import run_limp_home_self_test
from app.threads import limit_blas_threads
from hardware.base import ThrottleDriver

#: modules of the objects that arrive pickled in commands (experiment signals, laws):
#: imported before the loop starts, so that unpickling a command on the control thread
#: never imports a module there (tens of milliseconds)
COMMAND_MODULES = ("core.identification.signals", "core.control.law", "core.control.trajectory")

#: the worker's GIL switch interval in realtime pacing [s]
GIL_SWITCH_INTERVAL_S = 1e-4


def open_driver(spec: DriverSpec) -> ThrottleDriver:
    """Open a registered driver by name (importing :mod:`hardware` registers them all,
    the CAN drivers included).

    A name of the form ``package.module:Class`` imports that driver class instead (test
    doubles and drivers outside the registry).
    """
    import hardware

    if ":" in spec.name:
        from app.runtime.loop import import_object

        cls = import_object(spec.name)
        if not (isinstance(cls, type) and issubclass(cls, ThrottleDriver)):
            raise ValueError(f"driver {spec.name!r} is not a ThrottleDriver class")
        return cls(**spec.kwargs)  # type: ignore[no-any-return]
    return hardware.driver_class(spec.name)(**spec.kwargs)


class _Sender:
    """A thread that sends queued events to the app; ``put`` never blocks."""

    def __init__(self, conn: Connection) -> None:
        self._conn = conn
        self._q: queue.SimpleQueue[tuple[Any, ...] | None] = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._run, name="runtime-sender", daemon=True)
        self._thread.start()

    def put(self, event: tuple[Any, ...]) -> None:
        self._q.put(event)

    def reply(self, rid: int, ok: bool, payload: Any) -> None:
        self._q.put(("reply", rid, ok, payload))

    def _run(self) -> None:
        while True:
            event = self._q.get()
            if event is None:
                return
            try:
                if event[0] == "experiment":
                    self._send_experiment(event[1], event[2])
                else:
                    self._conn.send(event)
            except (OSError, EOFError, ValueError):
                return  # the app is gone

    def _send_experiment(self, rid: int, rec: ExperimentRecord) -> None:
        """A small header, then the records as raw bytes.

        Pickling a record (megabytes for a long experiment) would hold the GIL for
        milliseconds in one C call and stall the control thread; ``send_bytes`` writes
        the buffer with the GIL released.
        """
        records = np.ascontiguousarray(rec.records)
        header = (rec.target, rec.n_samples, rec.completed, rec.error, int(records.size))
        self._conn.send(("experiment_raw", rid, header))
        self._conn.send_bytes(records.view(np.uint8).data)

    def close(self, timeout_s: float = 5.0) -> None:
        self._q.put(None)
        self._thread.join(timeout_s)


def _gc_counter(hdr: memoryview) -> Any:
    """A gc callback counting collections in the header (0 expected: gc is disabled)."""

    def count(phase: str, _info: dict[str, Any]) -> None:
        if phase == "start":
            hdr[L.H_GC_RUNS] += 1

    hdr[L.H_GC_RUNS] = 0
    return count


def release_driver(driver: ThrottleDriver) -> None:
    """Motor off, then close the driver (neither may keep the other from running)."""
    with contextlib.suppress(Exception):
        driver.disable()
    with contextlib.suppress(Exception):
        driver.close()


class UnitRefused(Exception):
    """A unit that cannot run: its driver, law or limp-home self-test refused it."""


def build_unit(
    config: RuntimeConfig,
    segment: L.TelemetrySegment,
    cmd_conn: Connection,
    sender: _Sender,
    opened: list[ThrottleDriver],
    make_law: Callable[[LawSpec], ControlLaw] = prepare_law,
) -> tuple[Runner, dict[str, Any] | None]:
    """Open the unit's driver, build its law (with ``make_law``) and loop, run its
    self-test.

    Returns the runner and the self-test's report (None when it does not run); raises
    :class:`UnitRefused` with the reason. The opened driver is appended to ``opened`` as
    soon as it exists, so the caller disables and closes it whatever happens next.
    """
    hdr = segment.header_mv
    try:
        driver = open_driver(config.driver)
        opened.append(driver)
        guarded = GuardedDriver(driver, hdr)
        law = make_law(config.law) if config.law is not None else None
        for spec in config.warm_laws:
            prepare_law(spec)
        loop = UnitLoop(guarded, law, config, segment, sender.put)
        runner = Runner(
            loop, CommandInbox(cmd_conn), sender.reply, segment.hist_mv, segment.stalls_mv
        )
    except Exception as exc:
        raise UnitRefused(f"{type(exc).__name__}: {exc}") from None
    self_test = None
    if config.runs_self_test:
        try:
            result = run_limp_home_self_test(config, guarded)
        except Exception as exc:
            raise UnitRefused(f"limp-home self-test: {type(exc).__name__}: {exc}") from None
        hdr[L.H_SELF_TEST] = 1 if result.passed else 2
        hdr[L.H_SELF_TEST_US] = round(result.time_s * 1e6)
        if not result.passed:
            raise UnitRefused(f"unit refused: {result.reason}")
        self_test = {"passed": True, "time_s": result.time_s, "reason": result.reason}
    else:
        hdr[L.H_SELF_TEST] = 0
    return runner, self_test


def mark_running(hdr: memoryview, config: RuntimeConfig, granted: Granted) -> None:
    """The header words a running unit's readers check (pid, generation, state)."""
    hdr[L.H_GRANTED] = int(granted)
    hdr[L.H_PACING] = 1 if config.pacing == "realtime" else 0
    hdr[L.H_PID] = os.getpid()
    hdr[L.H_GENERATION] += 1
    hdr[L.H_STATE] = L.STATE_RUNNING


def worker_main(
    config: RuntimeConfig, segment_name: str, cmd_conn: Connection, evt_conn: Connection
) -> None:
    """Entry point of a one-unit worker process (lockstep pacing; realtime units run in
    a worker group, :func:`app.runtime.group.group_main`, though this runs them too)."""
    limit_blas_threads()  # before any law runs a matrix routine (see app.threads)
    for module in COMMAND_MODULES:
        importlib.import_module(module)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the app stops us, not the terminal
    segment = L.TelemetrySegment.attach(segment_name)
    hdr = segment.header_mv
    sender = _Sender(evt_conn)
    opened: list[ThrottleDriver] = []
    try:
        try:
            runner, self_test = build_unit(config, segment, cmd_conn, sender, opened)
        except UnitRefused as exc:
            sender.put(("startup_error", str(exc)))
            raise SystemExit(1) from None
        realtime = config.pacing == "realtime"
        if realtime:
            # a control thread waking up while another thread of the worker holds the GIL
            # in bytecode waits this long before it asks for it (default 5 ms: a stall
            # of 5 missed deadlines); the helper threads only hold it for microseconds
            sys.setswitchinterval(GIL_SWITCH_INTERVAL_S)
            runner.prime()  # start-up work before SCHED_FIFO (see Runner.prime)
        gc.collect()
        gc.freeze()
        gc.disable()
        gc_counter = _gc_counter(hdr)
        gc.callbacks.append(gc_counter)
        granted, line = Granted.NONE, "lockstep pacing: no affinity, no SCHED_FIFO"
        if realtime:
            granted, line = apply_realtime_privileges(config)
        mark_running(hdr, config, granted)
        sender.put(
            (
                "ready",
                {"pid": os.getpid(), "granted": int(granted), "line": line, "self_test": self_test},
            )
        )
        try:
            if realtime:
                runner.run_realtime()
            else:
                runner.run_lockstep()
        except BaseException:
            sender.put(("crash", traceback.format_exc()))
            raise
        finally:
            if realtime:
                drop_realtime_privileges()  # the shutdown runs as an ordinary thread
            gc.callbacks.remove(gc_counter)
            gc.enable()
        hdr[L.H_STATE] = L.STATE_STOPPED
    finally:
        for driver in opened:
            release_driver(driver)
        sender.close()
        del hdr
        segment.close()
