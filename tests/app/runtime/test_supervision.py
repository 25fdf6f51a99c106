"""Supervision: crash and restart, realtime pacing health, the watchdog on a stalled worker."""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pytest

from app.runtime import (
    DriverSpec,
    HealthSnapshot,
    Mode,
    RuntimeCommandError,
    RuntimeConfig,
    RuntimeFault,
    UnitRuntime,
    WorkerDiedError,
)
from hardware.base import FaultFlag

from .conftest import lockstep_config


def _wait_for(predicate, timeout_s: float = 10.0) -> None:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError("condition not reached in time")
        time.sleep(0.005)


def test_a_killed_worker_is_reported_and_restart_works() -> None:
    events: list[tuple[str, object]] = []
    rt = UnitRuntime(lockstep_config(), on_event=lambda k, p: events.append((k, p)))
    rt.start()
    try:
        rt.run_ticks(100)
        first_pid = rt.pid
        assert first_pid is not None
        os.kill(first_pid, signal.SIGKILL)
        _wait_for(lambda: rt.crash is not None)
        assert rt.crash is not None and rt.crash.exitcode == -signal.SIGKILL
        assert not rt.is_alive() and rt.faulted
        assert ("crash", rt.crash) in events
        with pytest.raises(WorkerDiedError, match="not running"):
            rt.status()
        rt.restart()
        assert rt.is_alive() and rt.pid != first_pid and rt.crash is None
        rt.run_ticks(50)
        recs, nxt, gaps = rt.reader().read_since(0)
        # the ring outlives the worker: sequence numbers continue, ticks restart at 0
        assert nxt == 150 and gaps == 0
        assert np.array_equal(recs["seq"], np.arange(150))
        assert np.array_equal(recs["tick"][100:], np.arange(50))
        assert rt.health().generation == 2
        assert rt.stop() == 0  # a clean stop exits 0 and is not a crash
        assert rt.crash is None
    finally:
        rt.close()


def _realtime_config(**kwargs: object) -> RuntimeConfig:
    return RuntimeConfig(
        driver=DriverSpec("simulated", {"seed": 5}),
        pacing="realtime",
        ring_capacity=1 << 14,
        **kwargs,  # type: ignore[arg-type]
    )


#: idle attempts the machine may spoil with a stall of its own (see _idle_in_voltage_mode)
IDLE_ATTEMPTS = 3


def _idle_in_voltage_mode(rt: UnitRuntime) -> HealthSnapshot:
    """Two seconds at 1.5 V in voltage mode; the health after them.

    This host pauses a CPU for several ms now and then; a pause longer than the
    watchdog limit trips it, which is the runtime doing its job. An attempt that
    faulted counts as the machine's only when the worker recorded a stall in it;
    then the fault is reset and the idle run repeated. A fault without a stall fails.
    """
    for _ in range(IDLE_ATTEMPTS):
        rt.set_voltage(1.5)
        rt.set_mode("voltage")
        before = rt.health()
        time.sleep(2.0)
        h = rt.health()
        p50, p99, n = h.since(before)
        print(
            f"realtime idle 2 s: {n} ticks, lateness p50 {p50 * 1e6:.0f} µs, "
            f"p99 {p99 * 1e6:.0f} µs, max {h.lateness_max_s * 1e6:.0f} µs, "
            f"overruns {h.overruns}, longest run {h.longest_overrun_run}, "
            f"compute last {h.compute_last_s * 1e6:.0f} µs, stalls {h.stalls - before.stalls}"
        )
        assert 1500 <= n <= 2100  # about 1 kHz of wall clock
        if h.faults == RuntimeFault.NONE:
            assert p99 < 5e-3  # generous: shared machines are noisy
            return h
        assert h.stalls > before.stalls, f"faulted without a recorded stall: {h.faults!r}"
        rt.reset_fault()
    raise AssertionError(f"the machine stalled the worker in all {IDLE_ATTEMPTS} idle runs")


@pytest.mark.slow
def test_realtime_idle_lateness_and_the_watchdog_on_sigstop() -> None:
    rt = UnitRuntime(_realtime_config(watchdog_limit_s=5e-3))
    rt.start()
    try:
        print("\n" + rt.ready_info["line"])
        with pytest.raises(RuntimeCommandError, match="lockstep"):
            rt.run_ticks(10)
        h = _idle_in_voltage_mode(rt)
        assert h.mode == Mode.VOLTAGE and h.faults == RuntimeFault.NONE

        # stall the worker: the watchdog must force the motor off by itself
        pid = rt.pid
        assert pid is not None
        t_stop = time.perf_counter_ns()
        os.kill(pid, signal.SIGSTOP)
        try:
            _wait_for(lambda: rt.watchdog_trip is not None, 2.0)
            trip = rt.watchdog_trip
            assert trip is not None
            reaction_s = (trip.t_ns - t_stop) * 1e-9
            print(f"watchdog reaction {reaction_s * 1e3:.2f} ms (limit 5 ms)")
            assert rt.health().force_disable and rt.faulted
            assert 5e-3 - 1.1e-3 <= reaction_s <= 5e-3 + 20e-3
        finally:
            os.kill(pid, signal.SIGCONT)
        head_at_resume = rt.reader().head
        _wait_for(lambda: rt.health().faults & RuntimeFault.WATCHDOG)
        h = rt.health()
        assert h.mode == Mode.OFF and h.longest_overrun_run > 3
        assert h.faults & RuntimeFault.OVERRUN  # SPEC: > 3 missed deadlines → motor off
        _wait_for(lambda: rt.reader().head > head_at_resume + 20)
        recs, _, _ = rt.reader().read_since(head_at_resume)
        assert np.all(recs["applied_v"] == 0.0)
        assert np.all(recs["driver_faults"][1:] & FaultFlag.DRIVER_DISABLED)
        with pytest.raises(RuntimeCommandError, match="reset_fault"):
            rt.set_mode("voltage")
        rt.reset_fault()
        assert not rt.health().force_disable and rt.watchdog_trip is None
        rt.set_mode("voltage")
        assert rt.health().faults == RuntimeFault.NONE
    finally:
        rt.close()
