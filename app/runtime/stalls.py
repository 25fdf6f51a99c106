"""Stalls of the realtime loop: what the loop was doing when it woke late, and why.

A *stall* is a wake-up more than ``stall_threshold_s`` after its deadline. The control
thread keeps a cheap snapshot of its own scheduler accounting at every wake (one
``pread`` of ``/proc/thread-self/schedstat``, one ``getrusage(RUSAGE_THREAD)``, the
process CPU clock; ``/proc/stat`` every 64 ticks for the vCPU's steal time). On a stall
it takes a fresh snapshot and writes one row into the stall table in shared memory
(:data:`app.runtime.layout.STALL_SLOTS` rows, the newest win) with the deltas over the
window since the previous wake, the phase of the previous iteration that took the time,
and a :class:`Cause`:

``PREEMPTED``  the control thread was runnable but not running (time on the CPU's run
               queue: another task of equal or higher priority, or RT throttling)
``STOLEN``     the virtual CPU itself did not run (hypervisor steal time)
``COMPUTING``  the control thread was on the CPU, doing its own work
``GIL``        the control thread slept while other threads of the worker ran (it was
               waiting for the GIL they held)
``BLOCKED``    the control thread slept and nothing in the worker ran (a blocking call
               or a late timer)

The app side decodes the table with :func:`read_stalls`.
"""

from __future__ import annotations

import enum
import os
import resource
import time
from dataclasses import dataclass

import numpy as np

from app.runtime import layout as L

# stall table words
(
    S_TICK,  # tick index of the late wake-up
    S_WALL_NS,  # time.time_ns() of the late wake-up
    S_LATE_NS,  # lateness of that wake-up
    S_PHASE,  # Phase that took the time
    S_CAUSE,  # Cause
    S_WINDOW_NS,  # the window the deltas cover (previous wake to this one)
    S_CPU_NS,  # control thread: time on the CPU in the window (schedstat)
    S_WAIT_NS,  # control thread: time runnable on a run queue in the window (schedstat)
    S_VCSW,  # control thread: voluntary context switches in the window
    S_IVCSW,  # control thread: involuntary context switches in the window
    S_POLL_NS,  # previous iteration: command polling
    S_COMMANDS,  # previous iteration: commands handled
    S_TICK_NS,  # previous iteration: the tick body
    S_SLEEP_OVER_NS,  # the sleep returned this long after its target (0: no sleep)
    S_STEAL_NS,  # the control thread's CPU: hypervisor steal (USER_HZ resolution, -1: n/a)
    S_OTHERS_CPU_NS,  # CPU time of the worker's other threads in the window
) = range(L.STALL_WORDS)

_STEAL_EVERY = 64  # ticks between /proc/stat reads


class Phase(enum.IntEnum):
    """Where the time of a stall went."""

    SLEEP = 0  # the sleep before the deadline returned late
    SPIN = 1  # the spin to the deadline (or the time after it) took long
    COMMANDS = 2  # the previous iteration's command polling
    TICK = 3  # the previous iteration's tick body
    ACCOUNTING = 4  # the previous iteration's health bookkeeping


class Cause(enum.IntEnum):
    """Why the control thread did not run (see the module docstring)."""

    UNKNOWN = 0  # no scheduler accounting on this OS
    PREEMPTED = 1
    STOLEN = 2
    COMPUTING = 3
    GIL = 4
    BLOCKED = 5


def classify(
    late_ns: int,
    cpu_ns: int,
    wait_ns: int,
    steal_ns: int,
    others_cpu_ns: int,
    switches: int = -1,
) -> Cause:
    """The cause of a stall of ``late_ns`` from the window's accounting deltas [ns].

    The largest of run-queue wait (``PREEMPTED``), steal (``STOLEN``), the thread's own
    CPU time (``COMPUTING``) and the other threads' CPU time (``GIL``) explains it if it
    covers at least half the stall; otherwise the thread slept (``BLOCKED``). Negative
    values mean "not available"; all of them negative gives ``UNKNOWN``. Time that is
    none of these with no context switch at all in the window (``switches == 0``: the
    thread never left the CPU, yet did not run) is ``STOLEN`` too: the steal counter
    only moves in 10 ms steps.
    """
    if late_ns <= 0:
        raise ValueError(f"late_ns must be > 0, got {late_ns}")
    if cpu_ns < 0 and wait_ns < 0 and steal_ns < 0 and others_cpu_ns < 0:
        return Cause.UNKNOWN
    candidates = (
        (wait_ns, Cause.PREEMPTED),
        (steal_ns, Cause.STOLEN),
        (cpu_ns, Cause.COMPUTING),
        (others_cpu_ns, Cause.GIL),
    )
    amount, cause = max(candidates, key=lambda c: c[0])
    if 2 * amount >= late_ns:
        return cause
    return Cause.STOLEN if switches == 0 else Cause.BLOCKED


def _open(path: str) -> int | None:
    try:
        return os.open(path, os.O_RDONLY)
    except OSError:
        return None


def _steal_ns(stat: bytes, cpu: int | None) -> int:
    """Steal time of ``cpu`` (all CPUs averaged if None) from /proc/stat text [ns]."""
    name = b"cpu " if cpu is None else b"cpu%d " % cpu
    for line in stat.split(b"\n"):
        if line.startswith(name):
            fields = line.split()
            if len(fields) < 9:
                return -1
            ticks = int(fields[8])
            n = 1 if cpu is not None else max(1, len(os.sched_getaffinity(0)))
            return ticks * 1_000_000_000 // (os.sysconf("SC_CLK_TCK") * n)
    return -1


class StallProbe:
    """The control thread's stall recorder (create it on the control thread).

    Parameters
    ----------
    header_mv, table_mv : the segment's header and stall-table int64 views
    threshold_ns : wake-ups later than this are stalls [ns]
    cpu : the CPU the control thread is pinned to (None: not pinned)
    """

    def __init__(
        self, header_mv: memoryview, table_mv: memoryview, threshold_ns: int, cpu: int | None
    ) -> None:
        self._hdr = header_mv
        self._table = table_mv
        self.threshold_ns = threshold_ns
        #: the CPU whose steal time is read (None: all CPUs averaged)
        self.cpu = cpu
        self._sched_fd = _open("/proc/thread-self/schedstat")
        self._stat_fd = _open("/proc/stat")
        self._pread = os.pread
        self._rusage = resource.getrusage
        self._who = getattr(resource, "RUSAGE_THREAD", resource.RUSAGE_SELF)
        self._proc_ns = time.process_time_ns
        self._count = 0
        self._sched = b""
        self._ru = self._rusage(self._who)
        self._proc = 0
        self._stat = b""
        self._steal_ns = -1
        #: the (header, stall table) pairs a stall is written to: this unit's, or every
        #: member's of a worker group (their loops share the control thread)
        self.targets: list[tuple[memoryview, memoryview]] = [(header_mv, table_mv)]
        hdr = header_mv
        hdr[L.H_STALLS] = 0
        for i in range(len(table_mv)):
            table_mv[i] = 0
        self.sample()
        self._read_steal()

    def _read_steal(self) -> None:
        if self._stat_fd is not None:
            self._stat = self._pread(self._stat_fd, 8192, 0)

    def sample(self) -> None:
        """The per-wake snapshot (about 2 µs; bytes and a struct, no parsing)."""
        if self._sched_fd is not None:
            self._sched = self._pread(self._sched_fd, 128, 0)
        self._ru = self._rusage(self._who)
        self._proc = self._proc_ns()
        self._count += 1
        if self._count >= _STEAL_EVERY:
            self._count = 0
            self._read_steal()

    def stall(
        self,
        tick: int,
        late_ns: int,
        window_ns: int,
        phases_ns: tuple[int, int, int, int, int],
        commands: int,
    ) -> Cause:
        """Record a stall (and take the next snapshot); returns its cause.

        ``phases_ns`` are (sleep overshoot, spin, command polling, tick body, accounting)
        of the iteration before the late wake-up.
        """
        old_sched, old_ru, old_proc, old_stat = self._sched, self._ru, self._proc, self._stat
        self.sample()
        self._count = 0
        self._read_steal()
        cpu_ns = wait_ns = -1
        if old_sched and self._sched:
            a, b = old_sched.split(), self._sched.split()
            cpu_ns, wait_ns = int(b[0]) - int(a[0]), int(b[1]) - int(a[1])
        steal_ns = -1
        if old_stat and self._stat:
            s0, s1 = _steal_ns(old_stat, self.cpu), _steal_ns(self._stat, self.cpu)
            if s0 >= 0 and s1 >= 0:
                steal_ns = s1 - s0
        others_ns = -1
        if cpu_ns >= 0:
            others_ns = max(0, self._proc - old_proc - cpu_ns)
        vcsw = self._ru.ru_nvcsw - old_ru.ru_nvcsw
        ivcsw = self._ru.ru_nivcsw - old_ru.ru_nivcsw
        cause = classify(late_ns, cpu_ns, wait_ns, steal_ns, others_ns, vcsw + ivcsw)
        phase = max(range(len(phases_ns)), key=phases_ns.__getitem__)
        rest = (
            time.time_ns(),
            late_ns,
            phase,
            int(cause),
            window_ns,
            cpu_ns,
            wait_ns,
            vcsw,
            ivcsw,
            phases_ns[2],
            commands,
            phases_ns[3],
            phases_ns[0],
            steal_ns,
            others_ns,
        )
        for hdr, table in self.targets:
            # each unit's own tick index (group members joined at different times)
            row = (tick if hdr is self._hdr else int(hdr[L.H_TICKS]), *rest)
            n = int(hdr[L.H_STALLS])
            base = (n % L.STALL_SLOTS) * L.STALL_WORDS
            for i, value in enumerate(row):
                table[base + i] = int(value)
            hdr[L.H_STALLS] = n + 1
        return cause

    def close(self) -> None:
        for fd in (self._sched_fd, self._stat_fd):
            if fd is not None:
                os.close(fd)
        self._sched_fd = self._stat_fd = None


@dataclass(frozen=True)
class StallRecord:
    """One recorded stall (times in seconds; -1 where the OS gave no figure)."""

    tick: int
    wall_time_s: float
    late_s: float
    phase: Phase
    cause: Cause
    window_s: float
    cpu_s: float
    run_queue_wait_s: float
    voluntary_switches: int
    involuntary_switches: int
    poll_s: float
    commands: int
    tick_s: float
    sleep_overshoot_s: float
    steal_s: float
    others_cpu_s: float

    def line(self) -> str:
        return (
            f"tick {self.tick}: {self.late_s * 1e3:.1f} ms late, {self.cause.name.lower()} "
            f"in {self.phase.name.lower()} (cpu {self.cpu_s * 1e3:.1f} ms, run-queue wait "
            f"{self.run_queue_wait_s * 1e3:.1f} ms, steal {self.steal_s * 1e3:.0f} ms, other "
            f"threads {self.others_cpu_s * 1e3:.1f} ms, csw {self.voluntary_switches}v/"
            f"{self.involuntary_switches}i, {self.commands} commands in "
            f"{self.poll_s * 1e3:.2f} ms, tick {self.tick_s * 1e3:.2f} ms)"
        )


def _s(ns: int) -> float:
    return ns * 1e-9 if ns >= 0 else -1.0


def read_stalls(segment: L.TelemetrySegment) -> tuple[int, list[StallRecord]]:
    """(stalls since the worker started, the recorded ones oldest first) of a segment."""
    n = int(segment.header[L.H_STALLS])
    table = np.array(segment.stalls, copy=True)
    first = max(0, n - L.STALL_SLOTS)
    out = []
    for k in range(first, n):
        r = [int(v) for v in table[k % L.STALL_SLOTS]]
        out.append(
            StallRecord(
                tick=r[S_TICK],
                wall_time_s=r[S_WALL_NS] * 1e-9,
                late_s=r[S_LATE_NS] * 1e-9,
                phase=Phase(r[S_PHASE]),
                cause=Cause(r[S_CAUSE]),
                window_s=_s(r[S_WINDOW_NS]),
                cpu_s=_s(r[S_CPU_NS]),
                run_queue_wait_s=_s(r[S_WAIT_NS]),
                voluntary_switches=r[S_VCSW],
                involuntary_switches=r[S_IVCSW],
                poll_s=_s(r[S_POLL_NS]),
                commands=r[S_COMMANDS],
                tick_s=_s(r[S_TICK_NS]),
                sleep_overshoot_s=_s(r[S_SLEEP_OVER_NS]),
                steal_s=_s(r[S_STEAL_NS]),
                others_cpu_s=_s(r[S_OTHERS_CPU_NS]),
            )
        )
    return n, out
