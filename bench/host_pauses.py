"""The machine's own pauses on the realtime CPU: a 1 ms loop that does nothing.

A process pinned to the runtime's realtime CPU at the workers' SCHED_FIFO priority
paces itself as the runtime does (sleep until ``spin_s`` before each 1 ms deadline, then
spin to it) and records how late each frame began; nothing else runs in it (no
simulator, no law, no telemetry, garbage collection off). What it sees late is the
host's: a virtual machine whose CPU is paused, an interrupt storm, another realtime
thread. Its counts are the baseline of ``bench/loop_jitter.py``: a wake-up 4 ms late
misses more than 3 deadlines in a row whatever the loop does, so SPEC's "> 3 missed
deadlines → motor off" trips on such a pause in any runtime on this CPU.

    .venv/bin/python bench/host_pauses.py [--duration-s 20] [--cpu N]
"""

from __future__ import annotations

import argparse
import gc
import multiprocessing as mp
import os
import time
from dataclasses import dataclass

PERIOD_NS = 1_000_000
#: lateness thresholds counted [ms]; 4 ms and more is a run of more than 3 misses
THRESHOLDS_MS = (0.2, 1.0, 2.0, 4.0)
#: the workers' priority (app.runtime: SCHED_FIFO 10)
FIFO_PRIORITY = 10


@dataclass(frozen=True)
class HostPauses:
    """What a do-nothing 1 ms loop saw on one CPU."""

    cpu: int
    duration_s: float
    frames: int
    scheduling: str
    late_counts: tuple[int, ...]  # wake-ups later than each of THRESHOLDS_MS
    longest_ms: float
    p99_us: float

    def line(self) -> str:
        counts = ", ".join(
            f"> {t:g} ms: {n}" for t, n in zip(THRESHOLDS_MS, self.late_counts, strict=True)
        )
        return (
            f"host baseline (a 1 ms loop doing nothing on CPU {self.cpu}, {self.scheduling}, "
            f"{self.duration_s:.0f} s, {self.frames} frames): p99 {self.p99_us:.0f} µs; "
            f"late {counts}; longest {self.longest_ms:.1f} ms"
        )


def _take_cpu(cpu: int) -> str:
    os.sched_setaffinity(0, {cpu})
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(FIFO_PRIORITY))
        return f"SCHED_FIFO {FIFO_PRIORITY}"
    except (PermissionError, OSError):
        return "SCHED_OTHER (FIFO refused)"


def _null_loop(cpu: int, duration_s: float, out: mp.Queue) -> None:  # type: ignore[type-arg]
    from app.runtime import RuntimeConfig

    spin_ns = round(RuntimeConfig().spin_s * 1e9)
    scheduling = _take_cpu(cpu)
    gc.disable()
    lateness: list[int] = []
    clock = time.monotonic_ns
    deadline = clock() + PERIOD_NS
    end = deadline + int(duration_s * 1e9)
    while deadline < end:
        time.sleep(max(0, deadline - spin_ns - clock()) * 1e-9)
        while (now := clock()) < deadline:
            pass
        late = now - deadline
        lateness.append(late)
        # the next deadline after a long pause is the next one ahead, as the pacer does
        deadline += PERIOD_NS * (1 + late // PERIOD_NS)
    out.put((scheduling, lateness))


def measure_host_pauses(cpu: int, duration_s: float) -> HostPauses:
    """Run the do-nothing loop in its own process on ``cpu`` for ``duration_s``."""
    ctx = mp.get_context("spawn")
    out: mp.Queue = ctx.Queue()  # type: ignore[type-arg]
    proc = ctx.Process(target=_null_loop, args=(cpu, duration_s, out), daemon=True)
    proc.start()
    scheduling, lateness = out.get(timeout=duration_s + 60)
    proc.join(10)
    ordered = sorted(lateness)
    counts = tuple(sum(1 for v in lateness if v > t * 1e6) for t in THRESHOLDS_MS)
    return HostPauses(
        cpu=cpu,
        duration_s=duration_s,
        frames=len(lateness),
        scheduling=scheduling,
        late_counts=counts,
        longest_ms=ordered[-1] * 1e-6,
        p99_us=ordered[int(0.99 * (len(ordered) - 1))] * 1e-3,
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=20.0, help="seconds (default 20)")
    parser.add_argument("--cpu", type=int, default=None, help="CPU (default: the runtime's)")
    args = parser.parse_args(argv)
    if not args.duration_s > 0:
        parser.error(f"--duration-s must be > 0, got {args.duration_s}")
    if args.cpu is None:
        from app.services.runtime import realtime_cpus

        args.cpu = realtime_cpus()[0]
    print(measure_host_pauses(args.cpu, args.duration_s).line())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
