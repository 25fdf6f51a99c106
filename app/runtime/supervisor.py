"""App side of a unit's runtime: the :class:`UnitRuntime` handle and its watchdog.

The handle owns the shared-memory segment (it outlives worker restarts, so sequence
numbers keep increasing), starts the worker (``spawn``; in realtime pacing it joins a
worker group instead, :mod:`app.runtime.group`), sends commands with request ids and
waits for their replies, and reports a crashed worker with its exit code. The app never
goes down with a worker.

The watchdog is a thread in the app process. If the worker's heartbeat does not advance
for ``watchdog_limit_s`` (realtime pacing only), it puts the unit in the safe state
without the worker's help: it sets the force-disable word in shared memory (the
worker's :class:`~app.runtime.loop.GuardedDriver` disables the motor before anything
else when it runs again, and the loop latches ``WATCHDOG``), marks the unit faulted and
calls ``on_watchdog`` (the hook for an app-side action, e.g. a disable frame on a CAN
bus). For the simulated unit the plant lives in the stalled process and does not move
while it is stalled. For a real CAN bench box the box itself goes to motor off when
no valid command frame arrives for 3 periods (SPEC §6), so a stalled worker is a
safe worker there too; the force-disable word keeps it off when the worker resumes.
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import multiprocessing as mp
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass
from multiprocessing.reduction import ForkingPickler
from typing import Any

import numpy as np

from app.runtime import layout as L
from app.runtime.group import GroupConfig, WorkerGroup
from app.runtime.group import reaped as _reaped
from app.runtime.protocol import (
    MAX_COMMAND_BYTES,
    ExperimentRecord,
    RuntimeCommandError,
    RuntimeConfig,
    RuntimeStartError,
    WorkerDiedError,
)
from app.runtime.reader import HealthSnapshot, TelemetryReader
from app.runtime.worker import worker_main

log = logging.getLogger("app.runtime")


@dataclass(frozen=True)
class CrashReport:
    """A worker that exited without being asked to."""

    exitcode: int | None
    t_s: float  # time.time() when the app noticed
    detail: str | None = None  # the worker's traceback if it could send one


@dataclass(frozen=True)
class WatchdogTrip:
    """The watchdog saw the heartbeat stall and forced the motor off."""

    stalled_s: float  # time since the last heartbeat advance when it tripped
    t_ns: int  # time.perf_counter_ns() of the trip
    heartbeat: int


class Watchdog(threading.Thread):
    """Trips when the heartbeat in ``segment`` stops advancing for ``limit_s``."""

    def __init__(
        self,
        segment: L.TelemetrySegment,
        limit_s: float,
        on_trip: Callable[[WatchdogTrip], None],
        poll_s: float = 0.5e-3,
    ) -> None:
        super().__init__(name="runtime-watchdog", daemon=True)
        self._hdr = segment.header
        self.limit_ns = round(limit_s * 1e9)
        self.poll_s = poll_s
        self._on_trip = on_trip
        self._stop_event = threading.Event()
        self.tripped = False

    def rearm(self) -> None:
        self.tripped = False

    def stop(self) -> None:
        self._stop_event.set()

    def run(self) -> None:
        hdr = self._hdr
        last = int(hdr[L.H_HEARTBEAT])
        last_change = time.perf_counter_ns()
        armed = False  # armed by the first advance: the worker's start-up is not a stall
        while not self._stop_event.wait(self.poll_s):
            hb = int(hdr[L.H_HEARTBEAT])
            now = time.perf_counter_ns()
            if hb != last:
                last, last_change, armed = hb, now, True
                continue
            if armed and not self.tripped and now - last_change > self.limit_ns:
                self.tripped = True
                hdr[L.H_FORCE_DISABLE] = 1  # the safe state, without the worker
                hdr[L.H_WATCHDOG_TRIPS] += 1
                self._on_trip(WatchdogTrip((now - last_change) * 1e-9, now, hb))


class ExperimentHandle:
    """An experiment the worker accepted; :meth:`result` waits for its record."""

    def __init__(self, request_id: int, n_samples: int, future: Future[ExperimentRecord]):
        self.request_id = request_id
        self.n_samples = n_samples
        self._future = future

    def done(self) -> bool:
        return self._future.done()

    def result(self, timeout_s: float | None = None) -> ExperimentRecord:
        return self._future.result(timeout_s)


class UnitRuntime:
    """Supervises one unit's loop: in realtime pacing a member of a worker group
    (:mod:`app.runtime.group`), in lockstep a worker process of its own.

    Parameters
    ----------
    config : the runtime configuration (driver, law, pacing, ...)
    name : a label for logs
    on_event : called from a background thread with ``(kind, payload)`` for
        ``fault``, ``crash`` and ``watchdog`` events
    on_watchdog : extra app-side safe-state action when the watchdog trips
    group : realtime pacing: the worker group (one process per core, several units) to
        run in; None: a group of its own, started and stopped with the unit. Lockstep
        units always have a worker process of their own.
    """

    def __init__(
        self,
        config: RuntimeConfig,
        *,
        name: str = "unit",
        on_event: Callable[[str, Any], None] | None = None,
        on_watchdog: Callable[[WatchdogTrip], None] | None = None,
        group: WorkerGroup | None = None,
    ) -> None:
        self.config = config
        self.name = name
        self.group = group
        self._own_group: WorkerGroup | None = None
        self._on_event = on_event
        self._on_watchdog = on_watchdog
        self.segment = L.TelemetrySegment.create(config.ring_capacity)
        self._ctx = mp.get_context("spawn")
        self._proc: Any = None
        self._cmd: Any = None
        self._evt: Any = None
        self._reader_thread: threading.Thread | None = None
        self._watchdog: Watchdog | None = None
        self._ids = itertools.count(1)
        self._lock = threading.Lock()
        self._pending: dict[int, Future[Any]] = {}
        self._experiments: dict[int, Future[ExperimentRecord]] = {}
        self._ready: Future[dict[str, Any]] = Future()
        self._stopping = False
        self._crash_detail: str | None = None
        self.crash: CrashReport | None = None
        self.watchdog_trip: WatchdogTrip | None = None
        self.ready_info: dict[str, Any] = {}
        self.last_fault: tuple[int, str] | None = None

    # --- life cycle -----------------------------------------------------------------
    def start(self, timeout_s: float = 60.0) -> dict[str, Any]:
        """Start the worker and wait until it runs; returns its ready info."""
        if self.is_alive():
            raise RuntimeError(f"{self.name}: the worker is already running")
        self._cleanup_process()
        self.segment.header[L.H_FORCE_DISABLE] = 0
        self.segment.header[L.H_STATE] = L.STATE_IDLE
        cmd_r, cmd_w = self._ctx.Pipe(duplex=False)
        evt_r, evt_w = self._ctx.Pipe(duplex=False)
        self._ready = Future()
        self._stopping = False
        self.crash = None
        self._crash_detail = None
        self.watchdog_trip = None
        proc: Any
        if self.config.pacing == "realtime":
            try:
                proc = self._worker_group().host(self.config, self.segment.name, cmd_r, evt_w)
            except RuntimeStartError:
                for conn in (cmd_r, cmd_w, evt_r, evt_w):
                    conn.close()
                self._close_own_group()
                raise
        else:
            proc = self._ctx.Process(
                target=worker_main,
                args=(self.config, self.segment.name, cmd_r, evt_w),
                name=f"throttlelab-runtime-{self.name}",
                daemon=True,
            )
            proc.start()
        cmd_r.close()
        evt_w.close()
        self._proc, self._cmd, self._evt = proc, cmd_w, evt_r
        self._reader_thread = threading.Thread(
            target=self._read_events, args=(evt_r, proc), name="runtime-events", daemon=True
        )
        self._reader_thread.start()
        try:
            info = self._ready.result(timeout_s)
        except RuntimeStartError:
            # a refused worker must not linger: give it 5 s to exit by itself, then kill it
            # and wait for it (a loaded machine can take seconds to tear a process down)
            if not _reaped(proc, 5.0):
                proc.kill()
                _reaped(proc, 30.0)
            raise
        except TimeoutError:
            self._kill()
            raise RuntimeStartError(f"{self.name}: worker not ready after {timeout_s} s") from None
        self.ready_info = info
        log.info(
            "%s: runtime worker pid %s (%s): %s",
            self.name,
            info["pid"],
            self.config.pacing,
            info["line"],
        )
        if self.config.pacing == "realtime":
            self._watchdog = Watchdog(
                self.segment, self.config.watchdog_limit_s, self._watchdog_tripped
            )
            self._watchdog.start()
        return info

    def stop(self, timeout_s: float = 10.0) -> int | None:
        """Stop the worker (motor off); kills it if it does not stop. Returns the exit code."""
        self._stopping = True
        self._stop_watchdog()
        proc = self._proc
        if proc is None:
            return None
        if proc.is_alive():
            with contextlib.suppress(Exception):
                self.request("stop", timeout_s=min(timeout_s, 5.0))
            proc.join(timeout_s)
            if proc.is_alive():
                self._kill()
        self._cleanup_process()
        return proc.exitcode  # type: ignore[no-any-return]

    def restart(self, timeout_s: float = 60.0) -> dict[str, Any]:
        """Stop the worker if it still runs, then start a fresh one."""
        self.stop()
        return self.start(timeout_s)

    def close(self) -> None:
        """Stop the worker and free the shared memory."""
        self.stop()
        self.segment.close()

    def __enter__(self) -> UnitRuntime:
        try:
            self.start()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def is_alive(self) -> bool:
        return self._proc is not None and self._proc.is_alive()

    def _worker_group(self) -> WorkerGroup:
        """The running group this unit joins: the one given, else a new one of its own."""
        if self.group is not None:
            self.group.start()
            return self.group
        self._close_own_group()
        own = self._own_group = WorkerGroup(
            GroupConfig(self.config, self.config.cpu, 1), name=self.name
        )
        own.start()
        return own

    def _close_own_group(self) -> None:
        own, self._own_group = self._own_group, None
        if own is not None:
            own.close()

    @property
    def pid(self) -> int | None:
        return None if self._proc is None else self._proc.pid

    @property
    def exitcode(self) -> int | None:
        return None if self._proc is None else self._proc.exitcode

    @property
    def faulted(self) -> bool:
        """True when the loop latched a fault, the watchdog tripped or the worker crashed."""
        return bool(self.segment.header[L.H_FAULTS] or self.watchdog_trip is not None or self.crash)

    # --- commands -------------------------------------------------------------------
    def request(self, name: str, timeout_s: float = 10.0, **args: Any) -> Any:
        """Send a command and wait for its reply; refusals raise RuntimeCommandError.

        The command carries the time the wait ends: a worker that reads it later (it was
        stalled) refuses it instead of applying what the caller was told failed.
        """
        not_after_ns = time.monotonic_ns() + int(timeout_s * 1e9)
        return self.send(name, not_after_ns=not_after_ns, **args).result(timeout_s)

    def send(self, name: str, **args: Any) -> Future[Any]:
        """Send a command; the future resolves with the reply payload."""
        if not self.is_alive() or self._cmd is None:
            raise WorkerDiedError(f"{self.name}: the worker is not running ({self._state()})")
        rid = next(self._ids)
        # pickled here, so the worker's control thread only ever unpickles a bounded
        # message (its receiver thread reads the pipe; see app.runtime.inbox)
        data = ForkingPickler.dumps((rid, name, args))
        if len(data) > MAX_COMMAND_BYTES:
            raise RuntimeCommandError(
                f"command {name!r} is {len(data)} bytes pickled, more than the "
                f"{MAX_COMMAND_BYTES} a command may carry (a shorter signal?)"
            )
        fut: Future[Any] = Future()
        with self._lock:
            self._pending[rid] = fut
            if name == "start_experiment":
                # the record's future travels with the reply's: a fault may end the
                # experiment (and pop it here) before the caller has read the ack
                fut.experiment = self._experiments[rid] = Future()  # type: ignore[attr-defined]
        try:
            with self._lock:
                self._cmd.send_bytes(data)
        except (OSError, ValueError) as exc:
            with self._lock:
                self._pending.pop(rid, None)
                self._experiments.pop(rid, None)
            raise WorkerDiedError(f"{self.name}: cannot send {name!r}: {exc}") from None
        fut.request_id = rid  # type: ignore[attr-defined]
        return fut

    def set_mode(self, mode: str) -> Any:
        return self.request("set_mode", mode=mode)

    def set_voltage(self, voltage_v: float) -> Any:
        return self.request("set_voltage", voltage_v=voltage_v)

    def set_reference(self, reference_deg: float) -> Any:
        return self.request("set_reference", reference_deg=reference_deg)

    def set_decimation(self, decimation: int) -> Any:
        return self.request("set_decimation", decimation=decimation)

    def status(self) -> dict[str, Any]:
        return self.request("status")  # type: ignore[no-any-return]

    def run_ticks(self, ticks: int, timeout_s: float = 120.0) -> dict[str, Any]:
        """Lockstep: run ``ticks`` samples, return when they are done."""
        return self.request("run", timeout_s=timeout_s, ticks=ticks)  # type: ignore[no-any-return]

    def reset_fault(self, timeout_s: float = 10.0) -> Any:
        """Clear the watchdog's force-disable word and the loop's latched faults."""
        result = self.request("reset_fault", timeout_s=timeout_s, clear_force=True)
        self.watchdog_trip = None
        if self._watchdog is not None:
            self._watchdog.rearm()
        return result

    def start_experiment(self, signal: Any, target: str = "voltage") -> ExperimentHandle:
        """Queue an experiment (a picklable signal with n_samples and next() or (k))."""
        fut = self.send("start_experiment", signal=signal, target=target)
        rid: int = fut.request_id  # type: ignore[attr-defined]
        try:
            ack = fut.result(30.0)
        except BaseException:
            with self._lock:
                self._experiments.pop(rid, None)
            raise
        return ExperimentHandle(rid, int(ack["n_samples"]), fut.experiment)  # type: ignore[attr-defined]

    # --- telemetry and health -------------------------------------------------------
    def reader(self) -> TelemetryReader:
        return TelemetryReader(self.segment)

    def health(self) -> HealthSnapshot:
        return TelemetryReader(self.segment).health()

    # --- internals ------------------------------------------------------------------
    def _state(self) -> str:
        if self._proc is None:
            return "never started"
        code = self._proc.exitcode
        return "running" if code is None else f"exit code {code}"

    def _emit(self, kind: str, payload: Any) -> None:
        if self._on_event is not None:
            try:
                self._on_event(kind, payload)
            except Exception:
                log.exception("%s: on_event callback failed", self.name)

    def _watchdog_tripped(self, trip: WatchdogTrip) -> None:
        self.watchdog_trip = trip
        log.error(
            "%s: watchdog: heartbeat stalled %.1f ms; motor forced off",
            self.name,
            trip.stalled_s * 1e3,
        )
        if self._on_watchdog is not None:
            try:
                self._on_watchdog(trip)
            except Exception:
                log.exception("%s: on_watchdog callback failed", self.name)
        self._emit("watchdog", trip)

    def _read_events(self, conn: Any, proc: Any) -> None:
        while True:
            try:
                msg = conn.recv()
            except (EOFError, OSError):
                break
            kind = msg[0]
            if kind == "reply":
                _, rid, ok, payload = msg
                with self._lock:
                    fut = self._pending.pop(rid, None)
                    if not ok:
                        exp = self._experiments.pop(rid, None)
                        if exp is not None:
                            exp.cancel()
                if fut is not None:
                    if ok:
                        fut.set_result(payload)
                    else:
                        fut.set_exception(RuntimeCommandError(payload))
            elif kind == "experiment_raw":  # a header, then the records as raw bytes
                _, rid, (target, n_samples, completed, error, count) = msg
                try:
                    data = conn.recv_bytes()
                except (EOFError, OSError):
                    break
                records = np.frombuffer(bytearray(data), dtype=L.RECORD_DTYPE, count=count)
                record = ExperimentRecord(target, n_samples, records, completed, error)
                with self._lock:
                    exp = self._experiments.pop(rid, None)
                if exp is not None:
                    exp.set_result(record)
            elif kind == "fault":
                self.last_fault = (msg[1], msg[2])
                log.warning("%s: fault latched: %s", self.name, msg[2])
                self._emit("fault", self.last_fault)
            elif kind == "ready":
                self._ready.set_result(msg[1])
            elif kind == "startup_error":
                self._ready.set_exception(RuntimeStartError(f"{self.name}: {msg[1]}"))
            elif kind == "crash":
                self._crash_detail = msg[1]
        proc.join(5)
        err = WorkerDiedError(f"{self.name}: worker exited with code {proc.exitcode}")
        with self._lock:
            pending = list(self._pending.values()) + list(self._experiments.values())
            self._pending.clear()
            self._experiments.clear()
        for fut in pending:
            if not fut.done():
                fut.set_exception(err)
        if not self._ready.done():
            self._ready.set_exception(RuntimeStartError(str(err)))
        if not self._stopping:
            self.crash = CrashReport(proc.exitcode, time.time(), self._crash_detail)
            self._stop_watchdog()
            log.error("%s: runtime worker crashed (exit code %s)", self.name, proc.exitcode)
            self._emit("crash", self.crash)

    def _stop_watchdog(self) -> None:
        wd, self._watchdog = self._watchdog, None
        if wd is not None:
            wd.stop()
            if wd is not threading.current_thread():
                wd.join(1.0)

    def _kill(self) -> None:
        proc = self._proc
        if proc is not None and proc.is_alive():
            proc.kill()
            _reaped(proc, 5.0)

    def _cleanup_process(self) -> None:
        thread = self._reader_thread
        if thread is not None and thread is not threading.current_thread():
            thread.join(5)
        for conn in (self._cmd, self._evt):
            if conn is not None:
                with contextlib.suppress(OSError):
                    conn.close()
        self._cmd = self._evt = None
        self._reader_thread = None
        self._close_own_group()
