"""Worker groups: several units ticked by one control thread (app.runtime.group).

In-process on a scripted clock (app.runtime.pacing.GroupPacer with fake time, nothing
depends on the machine's timing): a fault or an exception in one member leaves the
others ticking with their setpoints and modes; a member that stops leaves without a
missed deadline for the others; a stall of the group counts as overruns for every
member. Then a real group process (slow): three simulated units in realtime pacing, one
faulted, one stopped, and the whole group killed.
"""

from __future__ import annotations

import os
import pickle
import signal
import time
import types
from collections.abc import Callable, Iterator
from multiprocessing import Pipe
from typing import Any

import pytest

from app.runtime import (
    DriverSpec,
    GroupConfig,
    Mode,
    RuntimeConfig,
    RuntimeFault,
    TelemetrySegment,
    UnitRuntime,
    WorkerGroup,
    pacing,
)
from app.runtime import layout as L
from app.runtime.inbox import CommandInbox
from app.runtime.loop import GuardedDriver, UnitLoop
from app.runtime.pacing import GroupPacer, Runner
from hardware.simulated import SimulatedThrottle

PERIOD_NS = 1_000_000


class GroupClock:
    """perf_counter_ns advancing 1 µs per call; sleep advancing exactly (plus a scripted
    delay before a given tick of the first member); ``at`` runs actions before ticks."""

    def __init__(self, pacer: GroupPacer, lead: Runner, stop_at_tick: int) -> None:
        self.now_ns = 10**12
        self.pacer = pacer
        self.lead = lead
        self.stop_at_tick = stop_at_tick
        self.stalls_ns: dict[int, int] = {}
        self.actions: dict[int, Callable[[], None]] = {}
        self.naps: list[int] = []  # every sleep [ns]

    def perf_counter_ns(self) -> int:
        self.now_ns += 1_000
        return self.now_ns

    def sleep(self, seconds: float) -> None:
        self.naps.append(round(seconds * 1e9))
        tick = self.lead.loop.tick_index
        self.now_ns += round(seconds * 1e9) + self.stalls_ns.pop(tick, 0)
        action = self.actions.pop(tick, None)
        if action is not None:
            action()
        if tick >= self.stop_at_tick:
            self.pacer.close()


class Member:
    """One in-process unit: segment, loop, runner and the app's end of its pipe."""

    def __init__(self, seed: int) -> None:
        self.segment = TelemetrySegment.create(1024)
        cfg = RuntimeConfig(pacing="realtime", ring_capacity=1024)
        driver = GuardedDriver(SimulatedThrottle(seed=seed), self.segment.header_mv)
        self.events: list[tuple[object, ...]] = []
        self.loop = UnitLoop(driver, None, cfg, self.segment, self.events.append)
        self.app_end, worker_end = Pipe()
        self.replies: list[tuple[int, bool, Any]] = []
        self.runner = Runner(
            self.loop,
            CommandInbox(worker_end),
            lambda *reply: self.replies.append(reply),
            self.segment.hist_mv,
            self.segment.stalls_mv,
        )
        self._worker_end = worker_end

    def drive(self, voltage_v: float) -> None:
        self.loop.handle(0, "set_voltage", {"voltage_v": voltage_v})
        self.loop.handle(0, "set_mode", {"mode": "voltage"})

    def close(self) -> None:
        self.app_end.close()
        self._worker_end.close()
        del self.loop, self.runner
        self.segment.close()


@pytest.fixture
def members() -> Iterator[list[Member]]:
    group = [Member(seed) for seed in (1, 2, 3)]
    yield group
    for m in group:
        m.close()


def _run_group(
    members: list[Member],
    monkeypatch: pytest.MonkeyPatch,
    stop_at_tick: int,
    script: Callable[[GroupClock], None] = lambda _clock: None,
    slots: int = 1,
) -> tuple[GroupPacer, list[Runner]]:
    left: list[Runner] = []
    pacer = GroupPacer(PERIOD_NS, 200_000, 500_000, on_leave=left.append, slots=slots)
    clock = GroupClock(pacer, members[0].runner, stop_at_tick)
    script(clock)
    monkeypatch.setattr(pacing, "_perf_ns", clock.perf_counter_ns)
    monkeypatch.setattr(pacing, "time", types.SimpleNamespace(sleep=clock.sleep))
    for i, m in enumerate(members):
        m.drive(1.0 + 0.5 * i)
        pacer.members.append(m.runner)
    pacer.run()
    return pacer, left


def _untouched(m: Member, voltage_v: float, ticks: int) -> None:
    """Still driving at ``voltage_v`` with no fault, every tick run, no deadline missed."""
    assert m.loop.mode == Mode.VOLTAGE and m.loop.voltage_v == voltage_v
    assert m.loop.faults == 0 and m.loop.driver.enabled
    assert m.loop.tick_index == ticks
    assert int(m.segment.header[L.H_OVERRUNS]) == 0


def test_a_fault_in_one_member_turns_only_its_motor_off(
    members: list[Member], monkeypatch: pytest.MonkeyPatch
) -> None:
    faulty = members[1]

    def break_sensor() -> None:
        faulty.loop.driver.inner.inject_sensor_fault(1, "open")  # type: ignore[attr-defined]

    pacer, left = _run_group(
        members, monkeypatch, 400, lambda c: c.actions.update({100: break_sensor})
    )
    assert faulty.loop.faults & (RuntimeFault.SENSOR_RANGE | RuntimeFault.PLAUSIBILITY)
    assert faulty.loop.mode == Mode.OFF and not faulty.loop.driver.enabled
    assert faulty.loop.tick_index == 401  # a faulted member keeps ticking, motor off
    _untouched(members[0], 1.0, 401)
    _untouched(members[2], 2.0, 401)
    assert not left and len(pacer.members) == 3


def test_an_exception_escaping_one_members_tick_latches_on_it_alone(
    members: list[Member], monkeypatch: pytest.MonkeyPatch
) -> None:
    broken = members[2]
    calls = {"n": 0}
    real_poll = broken.runner.poll_commands

    def poll(*args: Any, **kwargs: Any) -> int:
        calls["n"] += 1
        if calls["n"] == 50:
            raise RuntimeError("a bug outside the tick body")
        return real_poll(*args, **kwargs)

    monkeypatch.setattr(broken.runner, "poll_commands", poll)
    _run_group(members, monkeypatch, 200)
    assert broken.loop.faults == int(RuntimeFault.EXCEPTION)
    assert "a bug outside the tick body" in str(broken.loop.fault_message)
    assert broken.loop.mode == Mode.OFF and not broken.loop.driver.enabled
    assert ("fault", int(RuntimeFault.EXCEPTION), broken.loop.fault_message) in broken.events
    _untouched(members[0], 1.0, 201)
    _untouched(members[1], 1.5, 201)


def test_a_member_that_stops_leaves_and_the_others_miss_no_deadline(
    members: list[Member], monkeypatch: pytest.MonkeyPatch
) -> None:
    leaving = members[1]

    def stop() -> None:
        leaving.app_end.send_bytes(pickle.dumps((7, "stop", {})))
        time.sleep(0.05)  # the inbox's receiver thread queues it (real time)

    pacer, left = _run_group(members, monkeypatch, 300, lambda c: c.actions.update({120: stop}))
    assert left == [leaving.runner] and pacer.members == [members[0].runner, members[2].runner]
    assert (7, True, {"stopped": True}) in leaving.replies
    assert not leaving.loop.driver.enabled  # motor off on the way out
    assert leaving.loop.tick_index == 121
    _untouched(members[0], 1.0, 301)
    _untouched(members[2], 2.0, 301)
    # every member's lateness stayed below a period (the scripted clock: a few µs)
    for m in (members[0], members[2]):
        assert int(m.segment.header[L.H_LATE_MAX_NS]) < PERIOD_NS


def test_a_stall_of_the_group_is_an_overrun_of_every_member(
    members: list[Member], monkeypatch: pytest.MonkeyPatch
) -> None:
    _run_group(members, monkeypatch, 200, lambda c: c.stalls_ns.update({100: 4_500_000}))
    for m in members:
        assert int(m.segment.header[L.H_OVERRUNS]) == 4
        assert m.loop.faults == int(RuntimeFault.OVERRUN) and m.loop.mode == Mode.OFF
        assert int(m.segment.header[L.H_STALLS]) == 1  # the group's stall, in every table


def _costly_ticks(
    members: list[Member], cost_ns: int, wakes: dict[int, list[tuple[int, int]]]
) -> Callable[[GroupClock], None]:
    """A script making every member's tick take ``cost_ns`` on the scripted clock and
    recording each member's (wake time, lateness)."""

    def script(clock: GroupClock) -> None:
        for k, m in enumerate(members):
            real = m.runner.hosted_tick

            def tick(now: int, late: int, missed: int, real: Any = real, k: int = k) -> int:
                wakes.setdefault(k, []).append((now, late))
                out = real(now, late, missed)
                clock.now_ns += cost_ns
                return int(out)

            m.runner.hosted_tick = tick  # type: ignore[method-assign]

    return script


def test_each_member_ticks_in_a_slot_of_its_own_so_lateness_does_not_add_up(
    members: list[Member], monkeypatch: pytest.MonkeyPatch
) -> None:
    cost_ns = 100_000  # each member's tick: 100 µs
    shared: dict[int, list[tuple[int, int]]] = {}
    _run_group(members, monkeypatch, 100, _costly_ticks(members, cost_ns, shared))
    # one shared deadline: the third member waits for the two ticks before it
    assert min(late for _, late in shared[2][10:]) >= 2 * cost_ns
    for m in members:
        m.runner.__dict__.pop("hosted_tick")
    slotted: dict[int, list[tuple[int, int]]] = {}
    pacer, _ = _run_group(
        members, monkeypatch, 200, _costly_ticks(members, cost_ns, slotted), slots=4
    )
    spacing = pacer.slot_offsets_ns[1]
    assert spacing == round(pacing.SLOT_SPREAD_SHARE * PERIOD_NS / 4) > cost_ns
    assert [pacer.slot_of(m.runner) for m in members] == [0, 1, 2]
    for k in range(3):
        assert max(late for _, late in slotted[k][10:]) < 10_000  # its own wake-up's only
    for (a, _), (b, _) in zip(slotted[0][10:], slotted[1][10:], strict=False):
        assert abs((b - a) - spacing) < 10_000
    for m in members:
        _untouched(m, m.loop.voltage_v, m.loop.tick_index)


def test_the_control_thread_sleeps_every_frame_even_when_the_frame_runs_long(
    members: list[Member], monkeypatch: pytest.MonkeyPatch
) -> None:
    wakes: dict[int, list[tuple[int, int]]] = {}
    holder: list[GroupClock] = []

    def script(clock: GroupClock) -> None:
        holder.append(clock)
        _costly_ticks(members, 400_000, wakes)(clock)  # 3 x 400 µs: every frame too long
        lead = members[0].runner
        real = lead.hosted_tick

        def tick(now: int, late: int, missed: int) -> int:
            if lead.loop.tick_index >= 100:  # stop here too: a pacer that never sleeps
                clock.pacer.close()  # never reaches the clock's sleep, which stops it
            return int(real(now, late, missed))

        lead.hosted_tick = tick  # type: ignore[method-assign]

    _run_group(members, monkeypatch, 100, script, slots=4)
    naps = holder[0].naps
    # one sleep per frame, never shorter than the rest the kernel's RT limit needs
    assert len(naps) >= 90 and min(naps) >= pacing.MIN_REST_NS
    for m in members:  # and the overload shows as missed deadlines
        assert int(m.segment.header[L.H_OVERRUNS]) > 0


def test_a_joining_member_takes_the_slot_a_leaving_one_freed(
    members: list[Member], monkeypatch: pytest.MonkeyPatch
) -> None:
    leaving, joining = members[0], Member(9)
    try:

        def script(clock: GroupClock) -> None:
            def stop() -> None:
                leaving.app_end.send_bytes(pickle.dumps((7, "stop", {})))
                time.sleep(0.05)  # the inbox's receiver thread queues it (real time)

            def join() -> None:
                joining.drive(3.0)
                clock.pacer.join(joining.runner)

            clock.actions.update({50: stop, 120: join})

        order = [members[1], members[2], leaving]  # the leaving member holds slot 2
        pacer, left = _run_group(order, monkeypatch, 300, script, slots=4)
        assert left == [leaving.runner]
        assert pacer.slot_of(joining.runner) == 2  # the slot the leaving member had
        assert [pacer.slot_of(r) for r in pacer.members] == [0, 1, 2]
        assert joining.loop.tick_index > 100 and joining.loop.faults == 0
    finally:
        joining.close()


# --- a real group process (realtime pacing) ----------------------------------------------
def _config(seed: int) -> RuntimeConfig:
    # the machine's load must not fault a unit here (this checks isolation, not timing):
    # a lenient watchdog and overrun limit, so only the injected fault latches
    return RuntimeConfig(
        driver=DriverSpec("simulated", {"seed": seed}),
        pacing="realtime",
        ring_capacity=1 << 14,
        cpu=max(os.sched_getaffinity(0)),
        watchdog_limit_s=2.0,
        max_consecutive_overruns=10_000,
    )


def _wait_for(predicate: Callable[[], object], timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError("condition not reached in time")
        time.sleep(0.01)


def _ticking(rt: UnitRuntime) -> bool:
    before = rt.health().ticks
    time.sleep(0.1)
    return rt.health().ticks > before


@pytest.mark.slow
def test_a_group_of_units_in_realtime_fault_stop_and_crash() -> None:
    group = WorkerGroup(GroupConfig(_config(0), _config(0).cpu, 4), name="test-group")
    units = [UnitRuntime(_config(seed), name=f"u{seed}", group=group) for seed in range(3)]
    try:
        for rt in units:
            rt.start()
        assert {rt.pid for rt in units} == {group.pid} and len(group.members()) == 3
        for i, rt in enumerate(units):
            rt.request("set_voltage", voltage_v=1.0 + 0.5 * i, enter=True)
        # one unit faults: its motor goes off, the others keep their setpoints and modes
        units[0].request("inject", method="inject_sensor_fault", args=[1, "open"])
        _wait_for(lambda: units[0].health().faults)
        faulted = units[0].status()
        assert faulted["mode"] == "off" and faulted["fault_names"] != []
        assert {"SENSOR_RANGE", "PLAUSIBILITY"} & set(faulted["fault_names"])
        for i in (1, 2):
            status = units[i].status()
            assert status["mode"] == "voltage" and status["faults"] == 0
            assert status["voltage_v"] == 1.0 + 0.5 * i
            assert _ticking(units[i])
        # one unit stops: it leaves the group, the others keep running
        assert units[1].stop() == 0 and not units[1].is_alive()
        assert len(group.members()) == 2 and group.is_alive()
        assert units[2].status()["mode"] == "voltage" and _ticking(units[2])
        assert _ticking(units[0])  # faulted, motor off, still ticking
        # the whole group dies: every unit it hosted reports the crash and is faulted
        assert group.pid is not None
        os.kill(group.pid, signal.SIGKILL)
        _wait_for(lambda: units[0].crash is not None and units[2].crash is not None)
        for rt in (units[0], units[2]):
            assert rt.crash is not None and rt.crash.exitcode == -signal.SIGKILL
            assert rt.faulted and not rt.is_alive()
        assert units[1].crash is None  # it had left before
    finally:
        for rt in units:
            rt.close()
        group.close()
