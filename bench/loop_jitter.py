"""Loop jitter of the real-time runtime: a simulated unit in ``realtime`` pacing.

Runs one simulated unit (open loop at a constant voltage, the telemetry ring read by
the app side as a WebSocket streamer would) for ``--duration-s`` seconds and prints
lateness p50/p99/max, overruns and the longest run of consecutive overruns, plus the
tick compute time. Lateness is wake time minus deadline, histogrammed in 1 µs bins
(p50/p99 are bin upper edges).

Idle:   .venv/bin/python bench/loop_jitter.py [--duration-s 60]
Loaded: :func:`measure` takes a ``load`` callable that runs beside the loop for the
same interval (the lead plugs in the REST + WebSocket load generator there), and
:func:`compare` prints idle, loaded and their ratio.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from app.runtime import DriverSpec, RuntimeConfig, UnitRuntime

#: a load generator: runs until the event is set (e.g. REST requests + 10 WS clients)
Load = Callable[[UnitRuntime, threading.Event], None]


@dataclass(frozen=True)
class JitterResult:
    label: str
    duration_s: float
    ticks: int
    lateness_p50_s: float
    lateness_p99_s: float
    lateness_max_s: float
    overruns: int
    longest_overrun_run: int
    compute_max_s: float
    records_read: int
    gaps: int
    granted: str

    def line(self) -> str:
        return (
            f"{self.label:>7}: {self.duration_s:.0f} s, {self.ticks} ticks, lateness "
            f"p50 {self.lateness_p50_s * 1e6:.0f} µs, p99 {self.lateness_p99_s * 1e6:.0f} µs, "
            f"max {self.lateness_max_s * 1e6:.0f} µs; overruns {self.overruns}, longest run "
            f"{self.longest_overrun_run}; compute max {self.compute_max_s * 1e6:.0f} µs; "
            f"ring read {self.records_read} records, {self.gaps} gaps"
        )


def measure(
    duration_s: float = 60.0,
    *,
    label: str = "idle",
    load: Load | None = None,
    runtime: UnitRuntime | None = None,
) -> JitterResult:
    """Run a realtime simulated unit for ``duration_s`` (with ``load`` beside it).

    Pass ``runtime`` to measure a unit the app already started (its health is
    differenced over the interval); otherwise a fresh one is started and closed.
    """
    own = runtime is None
    rt = runtime or UnitRuntime(
        RuntimeConfig(driver=DriverSpec("simulated", {"seed": 0}), pacing="realtime")
    )
    if own:
        rt.start()
    stop = threading.Event()
    loader = None
    try:
        if own:
            rt.set_voltage(1.5)
            rt.set_mode("voltage")
            time.sleep(0.5)  # settle past the start-up
        if load is not None:
            loader = threading.Thread(target=load, args=(rt, stop), daemon=True)
            loader.start()
        reader = rt.reader()
        before = rt.health()
        seq = reader.head
        n_read = n_gaps = 0
        t_end = time.monotonic() + duration_s
        while time.monotonic() < t_end:  # the app side reads the ring at ~20 Hz
            time.sleep(0.05)
            recs, seq, gaps = reader.read_since(seq)
            n_read += recs.size
            n_gaps += gaps
        after = rt.health()
        p50, p99, n = after.since(before)
        return JitterResult(
            label=label,
            duration_s=duration_s,
            ticks=n,
            lateness_p50_s=p50,
            lateness_p99_s=p99,
            lateness_max_s=after.lateness_max_s,
            overruns=after.overruns - before.overruns,
            longest_overrun_run=after.longest_overrun_run,
            compute_max_s=after.compute_max_s,
            records_read=n_read,
            gaps=n_gaps,
            granted=rt.ready_info.get("line", ""),
        )
    finally:
        stop.set()
        if loader is not None:
            loader.join(10)
        if own:
            with contextlib.suppress(Exception):
                rt.close()


def compare(duration_s: float, load: Load) -> tuple[JitterResult, JitterResult]:
    """Idle, then loaded; prints both and the loaded/idle ratios."""
    idle = measure(duration_s, label="idle")
    loaded = measure(duration_s, label="loaded", load=load)
    print(idle.line())
    print(loaded.line())

    def ratio(a: float, b: float) -> str:
        return f"{a / b:.2f}" if b > 0 else "n/a"

    print(
        f"  ratio loaded/idle: p50 {ratio(loaded.lateness_p50_s, idle.lateness_p50_s)}, "
        f"p99 {ratio(loaded.lateness_p99_s, idle.lateness_p99_s)}, "
        f"max {ratio(loaded.lateness_max_s, idle.lateness_max_s)}"
    )
    return idle, loaded


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=60.0, help="seconds (default 60)")
    args = parser.parse_args(argv)
    if not args.duration_s > 0:
        parser.error(f"--duration-s must be > 0, got {args.duration_s}")
    result = measure(args.duration_s)
    print(result.granted)
    print(result.line())
    # TODO(lead): the loaded variant, once the REST API exists:
    #   compare(args.duration_s, load=rest_and_websocket_load)
    # where rest_and_websocket_load(runtime, stop_event) drives REST requests and 10
    # WebSocket telemetry clients on loopback until stop_event is set.
    return 0


if __name__ == "__main__":
    sys.exit(main())
