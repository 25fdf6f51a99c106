"""Loop health in realtime pacing, on a scripted clock: SPEC §6 "more than 3 consecutive
missed deadlines → motor off", skipping (not bursting) after a stall, and the stall table.

The real :meth:`Runner.run_realtime` runs in-process with ``perf_counter_ns`` and
``sleep`` replaced by a fake clock, so a stall is an exact number of periods and nothing
depends on the machine's timing.
"""

from __future__ import annotations

import types
from collections.abc import Iterator
from multiprocessing import Pipe
from typing import Any

import numpy as np
import pytest

from app.runtime import Mode, RuntimeConfig, RuntimeFault, TelemetryReader, TelemetrySegment, pacing
from app.runtime import layout as L
from app.runtime.inbox import CommandInbox
from app.runtime.loop import GuardedDriver, UnitLoop
from app.runtime.pacing import Runner
from app.runtime.stalls import Cause, Phase, classify
from hardware.base import FaultFlag
from hardware.simulated import SimulatedThrottle

PERIOD_NS = 1_000_000


class ScriptedClock:
    """perf_counter_ns advancing 1 µs per call; sleep advancing exactly, plus a scripted
    extra delay when the loop sleeps before a given tick; stops the runner at the end."""

    def __init__(self, stalls_ns: dict[int, int], stop_at_tick: int) -> None:
        self.now_ns = 10**12
        self.stalls_ns = stalls_ns
        self.stop_at_tick = stop_at_tick
        self.runner: Runner | None = None

    def perf_counter_ns(self) -> int:
        self.now_ns += 1_000
        return self.now_ns

    def sleep(self, seconds: float) -> None:
        assert self.runner is not None
        tick = self.runner.loop.tick_index
        self.now_ns += round(seconds * 1e9) + self.stalls_ns.pop(tick, 0)
        if tick >= self.stop_at_tick:
            self.runner.stopping = True


@pytest.fixture
def rig() -> Iterator[tuple[TelemetrySegment, UnitLoop, Any]]:
    seg = TelemetrySegment.create(1024)
    cfg = RuntimeConfig(pacing="realtime", ring_capacity=1024)
    driver = GuardedDriver(SimulatedThrottle(seed=2), seg.header_mv)
    events: list[tuple[object, ...]] = []
    loop = UnitLoop(driver, None, cfg, seg, events.append)
    app_end, worker_end = Pipe()
    yield seg, loop, worker_end
    app_end.close()
    worker_end.close()
    del loop
    seg.close()


def _run(rig: Any, monkeypatch: pytest.MonkeyPatch, clock: ScriptedClock) -> Runner:
    seg, loop, conn = rig
    runner = Runner(loop, CommandInbox(conn), lambda *_: None, seg.hist_mv, seg.stalls_mv)
    clock.runner = runner
    monkeypatch.setattr(pacing, "_perf_ns", clock.perf_counter_ns)
    monkeypatch.setattr(pacing, "time", types.SimpleNamespace(sleep=clock.sleep))
    loop.handle(0, "set_voltage", {"voltage_v": 1.5})
    loop.handle(0, "set_mode", {"mode": "voltage"})
    runner.run_realtime()
    return runner


def test_three_missed_deadlines_keep_driving_four_turn_the_motor_off(
    rig: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    seg, loop, _ = rig
    # before tick 100 the sleep returns 3.5 ms late (the wake-up is 3.3 ms late, as the
    # sleep ends 0.2 ms before the deadline: 3 missed deadlines), before tick 300 4.5 ms
    # late (4 missed: more than 3)
    clock = ScriptedClock({100: 3_500_000, 300: 4_500_000}, stop_at_tick=400)
    _run(rig, monkeypatch, clock)
    h = seg.header
    assert int(h[L.H_OVERRUNS]) == 3 + 4
    assert int(h[L.H_LONGEST_RUN]) == 4
    assert loop.faults == int(RuntimeFault.OVERRUN)
    assert loop.mode == Mode.OFF and not loop.driver.enabled
    recs, _, _ = TelemetryReader(seg).read_since(0)
    ticks = recs["tick"]
    # ticks before the 4-period stall were driven (the 3-period one did not latch) ...
    driven = recs[(ticks >= 1) & (ticks < 300)]
    assert np.all(driven["applied_v"] == 1.5) and np.all(driven["runtime_faults"] == 0)
    # ... and from the tick after it on, the motor is off and the fault latched
    after = recs[ticks >= 300]
    assert after.size > 0 and np.all(after["applied_v"] == 0.0)
    assert np.all(after["runtime_faults"] & RuntimeFault.OVERRUN)
    assert np.all(after["driver_faults"][1:] & FaultFlag.DRIVER_DISABLED)


def test_a_stall_is_skipped_not_burst_and_recorded(
    rig: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    seg, loop, _ = rig
    clock = ScriptedClock({50: 2_500_000}, stop_at_tick=120)
    _run(rig, monkeypatch, clock)
    hist = seg.hist
    # the sleep ends spin_s (0.2 ms) before the deadline: the wake-up is 2.3 ms late. The
    # next deadline is the next future slot, so no other
    # wake-up is late by as much as a period (a burst would give a series of late ones)
    late_bins = np.nonzero(hist)[0]
    assert int(hist[1000:].sum()) == 1 and 2300 <= late_bins.max() < 2400
    assert int(seg.header[L.H_OVERRUNS]) == 2 and loop.faults == 0
    n, stalls = TelemetryReader(seg).stalls()
    assert n == 1 and len(stalls) == 1
    (stall,) = stalls
    assert stall.tick == 50 and 2.3e-3 <= stall.late_s < 2.4e-3
    assert stall.phase == Phase.SLEEP and stall.sleep_overshoot_s >= 2.5e-3
    # the thread did not run, wait on a run queue or leave the CPU for those 2.5 ms (the
    # scripted clock "slept"): unexplained time without a context switch reads as stolen
    assert stall.cause in (Cause.STOLEN, Cause.BLOCKED, Cause.UNKNOWN)


@pytest.mark.parametrize(
    ("deltas_ns", "cause"),
    [
        # (cpu, run-queue wait, steal, other threads) over a 10 ms stall
        ((300_000, 9_500_000, 0, 0), Cause.PREEMPTED),
        ((300_000, 0, 10_000_000, 0), Cause.STOLEN),
        ((9_800_000, 100_000, 0, 0), Cause.COMPUTING),
        ((300_000, 100_000, 0, 9_000_000), Cause.GIL),
        ((300_000, 100_000, 0, 200_000), Cause.BLOCKED),
        ((-1, -1, -1, -1), Cause.UNKNOWN),
    ],
)
def test_classify_names_what_covers_the_stall(
    deltas_ns: tuple[int, int, int, int], cause: Cause
) -> None:
    cpu, wait, steal, others = deltas_ns
    assert classify(10_000_000, cpu, wait, steal, others) == cause


def test_unexplained_time_without_a_context_switch_is_stolen() -> None:
    # 3 ms in the tick body, 0.8 ms of it on the CPU, no switch: the vCPU did not run
    assert classify(3_000_000, 800_000, 0, 0, 0, switches=0) == Cause.STOLEN
    assert classify(3_000_000, 800_000, 0, 0, 0, switches=1) == Cause.BLOCKED


def test_classify_refuses_a_stall_that_is_not_late() -> None:
    with pytest.raises(ValueError, match="late_ns"):
        classify(0, 0, 0, 0, 0)
