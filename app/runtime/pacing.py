"""Pacing of the loop: ``realtime`` (absolute 1 ms deadlines) and ``lockstep`` (on demand).

Realtime: the control thread sleeps until ``spin_s`` before the deadline, then spins on
``perf_counter_ns``. Lateness (wake time - deadline) goes into a 1 µs histogram in shared
memory (percentiles are computed by readers, never here). When a deadline is missed by
more than a period, the skipped slots are counted as overruns and the next deadline
moves to the next future slot: the loop skips, it never bursts to catch up. More than
``max_consecutive_overruns`` skipped slots in a row latch ``OVERRUN`` (motor off).

Lockstep: the loop waits for commands; ``run {ticks: N}`` runs N ticks as fast as
possible (polling commands between ticks) and then replies, so tests never sleep.
"""

from __future__ import annotations

import contextlib
import os
import queue
import threading
import time
from collections.abc import Callable
from typing import Any

from app.runtime import layout as L
from app.runtime.inbox import EMPTY, CommandInbox
from app.runtime.laws import LawPreparer
from app.runtime.loop import UnitLoop
from app.runtime.protocol import (
    Granted,
    LawSpec,
    RuntimeCommandError,
    RuntimeConfig,
    RuntimeFault,
)
from app.runtime.stalls import StallProbe

Reply = Callable[[int, bool, Any], None]
_perf_ns = time.perf_counter_ns


def drop_realtime_privileges() -> None:
    """Back to SCHED_OTHER (the worker's shutdown must not starve other realtime loops)."""
    if hasattr(os, "sched_setscheduler"):
        with contextlib.suppress(OSError):
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))


def apply_realtime_privileges(config: RuntimeConfig) -> tuple[Granted, str]:
    """Pin the calling thread to a CPU and ask for SCHED_FIFO; returns what was granted.

    Both apply to the calling thread only (Linux semantics of pid 0), so threads the
    worker started before (the event sender) stay unpinned and SCHED_OTHER.
    """
    granted = Granted.NONE
    parts = []
    if hasattr(os, "sched_setaffinity"):
        try:
            allowed = sorted(os.sched_getaffinity(0))
            cpu = allowed[-1] if config.cpu is None else int(config.cpu)
            os.sched_setaffinity(0, {cpu})
            granted |= Granted.AFFINITY
            parts.append(f"affinity cpu {cpu}: granted")
        except (OSError, ValueError) as exc:
            parts.append(f"affinity: refused ({exc})")
    else:
        parts.append("affinity: not supported by this OS")
    if config.realtime_priority is None:
        parts.append("SCHED_FIFO: not requested")
    elif hasattr(os, "sched_setscheduler"):
        try:
            prio = int(config.realtime_priority)
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(prio))
            granted |= Granted.SCHED_FIFO
            parts.append(f"SCHED_FIFO priority {prio}: granted")
        except (OSError, ValueError) as exc:
            parts.append(f"SCHED_FIFO: refused ({exc})")
    else:
        parts.append("SCHED_FIFO: not supported by this OS")
    return granted, "; ".join(parts)


class Runner:
    """Runs a :class:`UnitLoop` with commands from ``inbox`` and health in the header."""

    def __init__(
        self,
        loop: UnitLoop,
        inbox: CommandInbox,
        reply: Reply,
        hist_mv: memoryview,
        stalls_mv: memoryview,
        laws: LawPreparer | None = None,
    ) -> None:
        self.loop = loop
        #: builds the laws ``set_law`` installs, beside the control thread
        self.laws = LawPreparer() if laws is None else laws
        self._stalls_mv = stalls_mv
        for i in range(len(hist_mv)):  # health restarts with each worker
            hist_mv[i] = 0
        self._hist = hist_mv
        self.inbox = inbox
        self._primed = False
        #: the time the last :meth:`hosted_tick` spent polling commands [ns]
        self.poll_ns = 0
        self.reply = reply
        self.config = loop.config
        self.stopping = False
        self._run_rid: int | None = None
        self._run_left = 0
        seg_hdr = loop.header
        self._hdr = seg_hdr
        self.period_ns = round(self.config.period_s * 1e9)
        self.max_run = self.config.max_consecutive_overruns
        seg_hdr[L.H_PERIOD_NS] = self.period_ns
        for slot in (
            L.H_HEARTBEAT,
            L.H_TICKS,
            L.H_OVERRUNS,
            L.H_OVERRUN_RUN,
            L.H_LONGEST_RUN,
            L.H_LATE_MAX_NS,
            L.H_LATE_LAST_NS,
            L.H_COMPUTE_LAST_NS,
            L.H_COMPUTE_MAX_NS,
        ):
            seg_hdr[slot] = 0

    # --- commands -------------------------------------------------------------------
    def _dispatch(self, msg: Any) -> None:
        try:
            rid, name, args = msg
        except (TypeError, ValueError):
            return  # not a command tuple; nobody to answer
        try:
            # a command the app stopped waiting for is refused, not applied late (a
            # reset_fault answered 503 to a stalled worker must not clear the fault when
            # the worker resumes)
            not_after_ns = args.get("not_after_ns") if isinstance(args, dict) else None
            if name != "stop" and not_after_ns is not None and time.monotonic_ns() > not_after_ns:
                raise RuntimeCommandError(f"{name!r} arrived after the app stopped waiting")
            if name == "stop":
                self.stopping = True
                self.reply(rid, True, {"stopped": True})
            elif name == "run":
                if self.config.pacing != "lockstep":
                    raise RuntimeCommandError("run is for lockstep pacing only")
                if self._run_rid is not None:
                    raise RuntimeCommandError("a run is already in progress")
                ticks = int(args.get("ticks", 0))
                if ticks < 0:
                    raise RuntimeCommandError(f"ticks must be >= 0, got {args.get('ticks')}")
                self._run_rid, self._run_left = rid, ticks
            elif name == "set_law":
                self._submit_law(rid, args or {})
            else:
                self.reply(rid, True, self.loop.handle(rid, name, args or {}))
        except (RuntimeCommandError, ValueError, TypeError) as exc:
            self.reply(rid, False, str(exc))
        except Exception as exc:
            self.reply(rid, False, f"{type(exc).__name__}: {exc}")

    def _submit_law(self, rid: int, args: dict[str, Any]) -> None:
        """Start preparing a law off the control thread; :meth:`_install_prepared`
        answers ``rid`` once it is built."""
        self.loop.check_law_change()
        if self.laws.pending is not None:
            raise RuntimeCommandError("set_law: another law is still being prepared")
        self.laws.submit(rid, LawSpec(str(args.get("factory")), args.get("kwargs") or {}))

    def _install_prepared(self) -> None:
        """Install a law the preparer finished, and answer its ``set_law``."""
        done = self.laws.finished()
        if done is None:
            return
        if done.law is None:
            self.reply(done.rid, False, done.error)
            return
        try:
            self.reply(done.rid, True, self.loop.install_law(done.law, done.factory))
        except RuntimeCommandError as exc:
            self.reply(done.rid, False, str(exc))

    def poll_commands(self, timeout_s: float = 0.0, limit: int = 8) -> int:
        """Handle up to ``limit`` pending commands (waits up to ``timeout_s`` for one).

        Returns how many were handled. Never blocks on the pipe itself (the inbox's
        receiver thread does).
        """
        self._install_prepared()
        inbox = self.inbox
        n = 0
        while n < limit:
            try:
                msg = inbox.get(timeout_s if n == 0 else 0.0)
            except EOFError:
                self.stopping = True  # the app is gone: stop (the motor goes off)
                return n
            if msg is EMPTY:
                return n
            self._dispatch(msg)
            n += 1
        return n

    # --- pacings --------------------------------------------------------------------
    def _tick_accounting(self, t0: int) -> None:
        hdr = self._hdr
        dt = _perf_ns() - t0
        hdr[L.H_COMPUTE_LAST_NS] = dt
        if dt > hdr[L.H_COMPUTE_MAX_NS]:
            hdr[L.H_COMPUTE_MAX_NS] = dt
        hdr[L.H_TICKS] = self.loop.tick_index
        hdr[L.H_HEARTBEAT] += 1

    def run_lockstep(self) -> None:
        """Idle on commands; run ticks while a ``run`` is pending."""
        loop = self.loop
        while not self.stopping:
            if self._run_rid is None:
                self.poll_commands(timeout_s=0.05)
                continue
            if self._run_left > 0:
                t0 = _perf_ns()
                self.poll_commands()
                loop.tick()
                self._run_left -= 1
                self._tick_accounting(t0)
            else:
                rid, self._run_rid = self._run_rid, None
                self.reply(rid, True, {"tick": loop.tick_index, "seq": loop.seq})

    def prime(self) -> None:
        """The realtime loop's start-up work, to run *before* taking SCHED_FIFO.

        A priming tick outside the schedule (first calls load numba-compiled code and
        fill caches: tens of milliseconds). Done at SCHED_FIFO, it starved every other
        realtime loop on the same CPU for as long (a 52 ms stall of a running unit each
        time another unit started). In a worker group it runs on the group's helper
        thread before the unit joins.
        """
        t0 = _perf_ns()
        self.poll_commands()
        self.loop.tick()
        self._tick_accounting(t0)
        self._hdr[L.H_COMPUTE_MAX_NS] = 0  # the priming tick's compile time is not a tick cost
        self._primed = True

    def run_realtime(self) -> None:
        """Absolute-deadline pacing until ``stop`` (a group of this one unit)."""
        if not self._primed:
            self.prime()
        group = GroupPacer(
            self.period_ns,
            round(self.config.spin_s * 1e9),
            round(self.config.stall_threshold_s * 1e9),
        )
        group.members.append(self)
        group.run()

    # --- one unit's share of a group's tick ---------------------------------------------
    @property
    def stall_target(self) -> tuple[memoryview, memoryview]:
        """(header, stall table): where a stall of the control thread is written."""
        return self._hdr, self._stalls_mv

    def join_group(self) -> None:
        """Ready this runner to be ticked by a :class:`GroupPacer` (its stall table
        restarts; the group's probe writes a stall into every member's table)."""
        self._hdr[L.H_STALLS] = 0
        for i in range(len(self._stalls_mv)):
            self._stalls_mv[i] = 0

    def hosted_tick(self, now: int, late: int, missed: int) -> int:
        """This unit's part of a group tick: its lateness and overruns, its commands, its
        tick. ``late`` is this unit's own (wake-up plus the members ticked before it);
        ``missed`` the periods the group's wake-up skipped. Returns commands handled."""
        hdr = self._hdr
        hist = self._hist
        hist[min(late // L.HIST_BIN_NS, L.HIST_BINS - 1)] += 1
        hdr[L.H_LATE_LAST_NS] = late
        if late > hdr[L.H_LATE_MAX_NS]:
            hdr[L.H_LATE_MAX_NS] = late
        loop = self.loop
        if missed:
            hdr[L.H_OVERRUNS] += missed
            run = hdr[L.H_OVERRUN_RUN] + missed
            hdr[L.H_OVERRUN_RUN] = run
            if run > hdr[L.H_LONGEST_RUN]:
                hdr[L.H_LONGEST_RUN] = run
            if (
                run > self.config.max_consecutive_overruns
                and not loop.faults & RuntimeFault.OVERRUN
            ):
                loop.report_overruns(run)  # the supervisor confirms and latches
        elif hdr[L.H_OVERRUN_RUN]:
            hdr[L.H_OVERRUN_RUN] = 0
        commands = self.poll_commands()
        self.poll_ns = _perf_ns() - now
        loop.tick()
        self._tick_accounting(now)
        return commands

    def fail_hosted(self, exc: BaseException) -> None:
        """An exception escaped this unit's part of a group tick: latch it on this unit
        (motor off); if even that fails, the unit leaves the group (its driver is
        disabled on the way out)."""
        try:
            self.loop.fail(f"{type(exc).__name__}: {exc}")
        except Exception:
            self.stopping = True


#: the share of the period over which a group's slots are spread (see :class:`GroupPacer`);
#: the rest of the period the control thread sleeps: a SCHED_FIFO thread that never
#: sleeps is throttled by the kernel (``sched_rt_runtime_us``), every member with it
SLOT_SPREAD_SHARE = 0.6
#: the least the control thread sleeps before a frame, even after one that ran long [ns]:
#: once a CPU's SCHED_FIFO threads have used 95 % of a second (``sched_rt_runtime_us``),
#: the kernel stops them for the rest of it, ~50 ms without a tick for every member,
#: where a first slot this much late costs tens of microseconds
MIN_REST_NS = 100_000


class GroupPacer:
    """Ticks a group of units' runners on one control thread, each once per period.

    Each member has a slot: its deadline is the frame's start plus the slot's offset,
    the slots spread evenly over :data:`SLOT_SPREAD_SHARE` of the period. So a member's
    lateness is its own wake-up's plus whatever the member before it overran its slot
    by, not the sum of every tick before it. One slot (a one-unit worker) is the plain
    absolute deadline. A member keeps its slot while it stays; a joining one takes the
    lowest free slot. The group skips (never bursts) after a missed deadline and every
    member counts the skipped frames as its overruns. A member whose runner is
    ``stopping`` leaves after its tick (``on_leave`` tears it down elsewhere); members
    join between two frames through :meth:`join` from another thread. A fault in one
    member (its loop latches it, or :meth:`Runner.fail_hosted` for anything that
    escapes) turns only that member's motor off.

    Parameters
    ----------
    period_ns, spin_ns, stall_threshold_ns : the pacing (see :class:`RuntimeConfig`)
    hold_open : keep running without members (a worker group waiting for units);
        otherwise :meth:`run` returns once the last member has left
    on_leave : called on the control thread with a runner that left (must not block)
    slots : the slots a frame has (a worker group's capacity)
    """

    def __init__(
        self,
        period_ns: int,
        spin_ns: int,
        stall_threshold_ns: int,
        *,
        hold_open: bool = False,
        on_leave: Callable[[Runner], None] | None = None,
        slots: int = 1,
    ) -> None:
        if slots < 1:
            raise ValueError(f"slots must be >= 1, got {slots}")
        self.period_ns = period_ns
        self.spin_ns = spin_ns
        self.stall_threshold_ns = stall_threshold_ns
        self.hold_open = hold_open
        self.on_leave = on_leave
        self.slots = slots
        #: each slot's deadline after the frame's start [ns]
        self.slot_offsets_ns = [
            round(k * SLOT_SPREAD_SHARE * period_ns / slots) for k in range(slots)
        ]
        self.members: list[Runner] = []
        self._slot_of: dict[int, int] = {}  # by id(runner)
        self._offsets: list[int] = []  # the members' slot offsets, in member order
        self.closing = False
        self._joining: queue.SimpleQueue[Runner] = queue.SimpleQueue()
        self._wake = threading.Event()

    def join(self, runner: Runner) -> None:
        """Admit ``runner`` before the group's next frame (any thread)."""
        runner.join_group()
        self._joining.put(runner)
        self._wake.set()

    def close(self) -> None:
        """Stop the group after its current frame (any thread)."""
        self.closing = True
        self._wake.set()

    def slot_of(self, runner: Runner) -> int | None:
        """The slot ``runner`` ticks in (None: not scheduled yet)."""
        return self._slot_of.get(id(runner))

    def _schedule(self) -> None:
        """Give every member without a slot the lowest free one (the least shared when
        all are taken) and order the members by slot."""
        keep = {id(r) for r in self.members}
        self._slot_of = {k: v for k, v in self._slot_of.items() if k in keep}
        for runner in self.members:
            if id(runner) not in self._slot_of:
                used = list(self._slot_of.values())
                self._slot_of[id(runner)] = min(range(self.slots), key=used.count)
        self.members.sort(key=lambda r: self._slot_of[id(r)])
        self._offsets = [self.slot_offsets_ns[self._slot_of[id(r)]] for r in self.members]

    def _admit(self) -> bool:
        changed = False
        while True:
            try:
                runner = self._joining.get_nowait()
            except queue.Empty:
                break
            self.members.append(runner)
            changed = True
        if changed:
            self._schedule()
        return changed

    def _leave(self, leaving: list[Runner]) -> None:
        self.members = [r for r in self.members if r not in leaving]
        self._schedule()
        for runner in leaving:
            with contextlib.suppress(Exception):
                runner.loop.driver.disable()  # motor off before anything else
            if self.on_leave is not None:
                self.on_leave(runner)

    def _idle(self) -> None:
        """No members: wait (not spin) until one joins or the group closes."""
        self._wake.wait(0.05)
        self._wake.clear()

    def run(self) -> None:
        """Slotted absolute-deadline pacing of the members until the group closes (or,
        without ``hold_open``, empties)."""
        period = self.period_ns
        spin = self.spin_ns
        sleep = time.sleep
        perf = _perf_ns
        self._admit()
        while not self.members and self.hold_open and not self.closing:
            self._idle()
            self._admit()
        if not self.members:
            return
        self._schedule()
        first = self.members[0]
        probe = StallProbe(*first.stall_target, self.stall_threshold_ns, None)
        probe.targets = [r.stall_target for r in self.members]
        affinity = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else set()
        probe.cpu = next(iter(affinity)) if len(affinity) == 1 else None
        stall_ns = probe.threshold_ns
        frame = perf() + period
        # the phases since the last frame's first wake-up, for the stall table
        woke = frame - period
        poll_ns = tick_ns = waited_ns = 0
        commands = 0
        try:
            while not self.closing:
                if self._admit():
                    probe.targets = [r.stall_target for r in self.members]
                members = self.members
                offsets = self._offsets
                if not members:
                    if not self.hold_open:
                        return
                    self._idle()
                    frame = perf() + period
                    continue
                missed = 0
                leaving: list[Runner] | None = None
                for i, runner in enumerate(members):
                    deadline = frame + offsets[i]
                    done = perf()
                    slept = done
                    target = deadline - spin
                    nap = target - done
                    if i == 0 and nap < MIN_REST_NS:
                        nap = MIN_REST_NS  # never a frame without a sleep
                    if nap > 0:
                        sleep(nap * 1e-9)
                        slept = perf()
                        target = done + nap  # the planned wake-up (overshoot from here)
                    now = slept
                    while now < deadline:
                        now = perf()
                    late = now - deadline
                    # a later slot records a stall of its own wait only: lateness it
                    # inherits from the slots before it is theirs (or their ticks')
                    if late > stall_ns and (i == 0 or done < deadline):
                        probe.stall(
                            runner.loop.tick_index,
                            late,
                            now - woke,
                            (
                                slept - target if slept != done else 0,
                                now - max(slept, deadline) if late else 0,
                                poll_ns,
                                tick_ns,
                                max(0, done - woke - poll_ns - tick_ns - waited_ns),
                            ),
                            commands,
                        )
                    elif i == 0:
                        probe.sample()
                    if i == 0:
                        if late > period:
                            missed = late // period
                        woke = now
                        commands = 0
                        poll_ns = tick_ns = waited_ns = 0
                    else:
                        waited_ns += now - done
                    try:
                        commands += runner.hosted_tick(now, late, missed)
                        poll_ns += runner.poll_ns
                    except BaseException as exc:
                        runner.fail_hosted(exc)
                    if runner.stopping:
                        leaving = [runner] if leaving is None else [*leaving, runner]
                    tick_ns += perf() - now - runner.poll_ns
                if leaving is not None:
                    self._leave(leaving)
                    probe.targets = [r.stall_target for r in self.members]
                frame += (missed + 1) * period
        finally:
            probe.close()
