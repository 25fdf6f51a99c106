"""Loop jitter of the real-time runtime: a simulated unit in ``realtime`` pacing.

Runs one simulated unit (open loop at a constant voltage, the telemetry ring read by
the app side as a WebSocket streamer would) for ``--duration-s`` seconds and prints
lateness p50/p99/max, overruns and the longest run of consecutive overruns, plus the
tick compute time. Lateness is wake time minus deadline, histogrammed in 1 µs bins
(p50/p99 are bin upper edges).

Idle:   .venv/bin/python bench/loop_jitter.py [--duration-s 60]
Units:  .venv/bin/python bench/loop_jitter.py --units 1,4,16 [--duration-s 20]
        for each N: N simulated units in one worker group of N slots (one SCHED_FIFO
        process on one realtime CPU; every other unit in closed loop on the thesis law,
        the rest open loop), every ring read at 20 Hz as a streamer would; a table of
        lateness p50/p99/max, overruns and the longest run of consecutive overruns per
        unit and overall, after the tick budget: the share of a unit's tick taken by the
        simulator's step, the law and the ring write, checked against the slot a unit
        has at the configured units per core (``Settings.runtime_units_per_core``), and
        the machine's own pauses on that CPU as the baseline of the same run
        (``bench/host_pauses.py``: a 1 ms loop that does nothing).
Loaded: .venv/bin/python bench/loop_jitter.py --loaded [--duration-s 60]
        starts the app (uvicorn, loopback, temp data dir, realtime pacing) with one
        simulated unit connected, measures that unit's worker idle, then while a load
        generator in a separate process sends REST requests in a bounded loop and 10
        WebSocket clients stream its telemetry; prints both and the ratio loaded/idle.
        The generator stops by itself after ``duration + 30 s`` or its request budget.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.runtime import (
    DriverSpec,
    RuntimeCommandError,
    RuntimeConfig,
    RuntimeFault,
    TelemetrySegment,
    UnitRuntime,
)
from app.runtime.pacing import SLOT_SPREAD_SHARE
from app.runtime.stalls import StallRecord
from bench.host_pauses import measure_host_pauses

STALL_THRESHOLD_S = RuntimeConfig().stall_threshold_s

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
    stalls: tuple[StallRecord, ...] = ()
    n_stalls: int = 0
    faults: str = ""
    gc_runs: int = 0
    steal_s: float = -1.0

    def causes(self) -> str:
        """Stalls by cause, e.g. ``preempted 3, blocked 1`` (``none`` without stalls)."""
        counts = Counter(r.cause.name.lower() for r in self.stalls)
        lost = self.n_stalls - len(self.stalls)  # older than the table holds
        parts = [f"{name} {k}" for name, k in counts.most_common()]
        if lost > 0:
            parts.append(f"unrecorded {lost}")
        return ", ".join(parts) or "none"

    def stall_lines(self, limit: int = 12) -> list[str]:
        over = [r for r in self.stalls if r.late_s * 1e3 > 4.0]
        head = (
            f"  {self.label} stalls > {STALL_THRESHOLD_S * 1e3:.0f} ms: {self.n_stalls} "
            f"({self.causes()}); {len(over)} over 4 ms (more than 3 missed deadlines); "
            f"latched faults: {self.faults or 'none'}; gc runs in the loop {self.gc_runs}; "
            f"hypervisor steal on all CPUs {self.steal_s * 1e3:.0f} ms"
        )
        return [head] + [f"    {r.line()}" for r in self.stalls[-limit:]]

    def line(self) -> str:
        return (
            f"{self.label:>7}: {self.duration_s:.0f} s, {self.ticks} ticks, lateness "
            f"p50 {self.lateness_p50_s * 1e6:.0f} µs, p99 {self.lateness_p99_s * 1e6:.0f} µs, "
            f"max {self.lateness_max_s * 1e6:.0f} µs; overruns {self.overruns}, longest run "
            f"{self.longest_overrun_run} (worker's lifetime); "
            f"compute max {self.compute_max_s * 1e6:.0f} µs; "
            f"ring read {self.records_read} records, {self.gaps} gaps"
        )


def _steal_s() -> float:
    """Hypervisor steal time summed over all CPUs since boot (/proc/stat) [s]."""
    try:
        with open("/proc/stat") as f:
            fields = f.readline().split()
        return int(fields[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return float("nan")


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
        steal0 = _steal_s()
        seq = reader.head
        n_read = n_gaps = 0
        t_end = time.monotonic() + duration_s
        while time.monotonic() < t_end:  # the app side reads the ring at ~20 Hz
            time.sleep(0.05)
            recs, seq, gaps = reader.read_since(seq)
            n_read += recs.size
            n_gaps += gaps
        after = rt.health()
        _, records = reader.stalls()
        new = after.stalls - before.stalls
        stalls = tuple(records[len(records) - min(new, len(records)) :]) if new > 0 else ()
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
            stalls=stalls,
            n_stalls=new,
            faults=", ".join(str(f.name) for f in RuntimeFault if f and after.faults & f),
            gc_runs=after.gc_runs - before.gc_runs,
            steal_s=_steal_s() - steal0,
        )
    finally:
        stop.set()
        if loader is not None:
            loader.join(10)
        if own:
            with contextlib.suppress(Exception):
                rt.close()


def report(*results: JitterResult) -> None:
    """Print each result's line, then its stalls with their cause."""
    for r in results:
        print(r.line())
    for r in results:
        print("\n".join(r.stall_lines()))


def compare(duration_s: float, load: Load) -> tuple[JitterResult, JitterResult]:
    """Idle, then loaded; prints both and the loaded/idle ratios."""
    idle = measure(duration_s, label="idle")
    loaded = measure(duration_s, label="loaded", load=load)
    report(idle, loaded)

    def ratio(a: float, b: float) -> str:
        return f"{a / b:.2f}" if b > 0 else "n/a"

    print(
        f"  ratio loaded/idle: p50 {ratio(loaded.lateness_p50_s, idle.lateness_p50_s)}, "
        f"p99 {ratio(loaded.lateness_p99_s, idle.lateness_p99_s)}, "
        f"max {ratio(loaded.lateness_max_s, idle.lateness_max_s)}"
    )
    return idle, loaded


# --- the loaded variant: the app on loopback, REST + 10 WebSocket clients --------------
N_WS_CLIENTS = 10
MAX_REQUESTS = 200_000  # the REST loop's budget (it also stops on time)


def _generator(base: str, token: str, unit_id: int, limit_s: float, stop: Any) -> None:
    """The load (a separate process): REST requests in a bounded loop + 10 WS clients."""
    import asyncio

    import httpx
    import websockets

    auth = {"Authorization": f"Bearer {token}"}
    paths = (f"/api/units/{unit_id}/status", "/metrics", "/api/runs", "/healthz",
             f"/api/units/{unit_id}")  # fmt: skip
    t_end = time.monotonic() + limit_s

    def done() -> bool:
        return stop.is_set() or time.monotonic() > t_end

    async def rest(counts: dict[str, int]) -> None:
        async with httpx.AsyncClient(base_url=base, headers=auth, timeout=10) as client:
            for i in range(MAX_REQUESTS):
                if done():
                    break
                answer = await client.get(paths[i % len(paths)])
                counts["rest"] += 1
                counts["rest_errors"] += answer.status_code != 200

    async def ws(counts: dict[str, int]) -> None:
        url = base.replace("http", "ws") + f"/ws/units/{unit_id}/telemetry"
        async with websockets.connect(url, max_size=None) as sock:
            await sock.send(f'{{"type": "auth", "token": "{token}"}}')
            while not done():
                try:
                    await asyncio.wait_for(sock.recv(), 1.0)
                    counts["ws_batches"] += 1
                except TimeoutError:
                    continue

    async def run() -> None:
        counts = {"rest": 0, "rest_errors": 0, "ws_batches": 0}
        await asyncio.gather(rest(counts), *(ws(counts) for _ in range(N_WS_CLIENTS)))
        print(
            f"  load: {counts['rest']} REST requests ({counts['rest_errors']} not 200), "
            f"{counts['ws_batches']} WebSocket batches on {N_WS_CLIENTS} clients",
            flush=True,
        )

    asyncio.run(run())


def run_loaded(duration_s: float) -> tuple[JitterResult, JitterResult]:
    """Serve the app on a free loopback port; measure its unit idle, then under load."""
    import multiprocessing as mp
    import socket
    import tempfile
    from pathlib import Path

    import uvicorn

    from app.config import Settings
    from app.main import create_app
    from app.store import SYSTEM, units, users

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    data = Path(tempfile.mkdtemp(prefix="jitter-"))
    app = create_app(Settings(data_dir=data, database_url=None, jwt_secret="b" * 48,
                              frontend_dir=data / "none", runtime_pacing="realtime"))  # fmt: skip
    ctx = app.state.ctx
    with ctx.store.transaction() as session:
        users.create_user(session, SYSTEM, "bench", "engineer", "bench-password-1")
        unit_id = units.register_unit(session, SYSTEM, "BENCH-1", "etb-sim", "simulated",
                                      {"address": "nominal", "seed": 0}).id  # fmt: skip
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    while not server.started:
        time.sleep(0.05)
    base = f"http://127.0.0.1:{port}"
    import httpx

    login = {"name": "bench", "password": "bench-password-1"}
    token = httpx.post(f"{base}/api/auth/login", json=login).json()["access_token"]
    try:
        ctx.live.connect(unit_id)
        rt = ctx.live.runtime(unit_id)
        rt.set_voltage(1.5)
        rt.set_mode("voltage")
        time.sleep(0.5)
        spawn = mp.get_context("spawn")
        stop = spawn.Event()

        def load(_rt: UnitRuntime, stop_local: threading.Event) -> None:
            proc = spawn.Process(target=_generator,
                                 args=(base, token, unit_id, duration_s + 30.0, stop))  # fmt: skip
            proc.start()
            stop_local.wait(duration_s + 60.0)
            stop.set()
            proc.join(15)
            if proc.is_alive():
                proc.terminate()

        print(rt.ready_info.get("line", ""))
        idle = measure(duration_s, label="idle", runtime=rt)
        if rt.health().faults:  # a stall latched OVERRUN: the loaded run starts driven too
            rt.reset_fault()
            rt.set_mode("voltage")
        loaded = measure(duration_s, label="loaded", load=load, runtime=rt)
        report(idle, loaded)

        def ratio(a: float, b: float) -> str:
            return f"{a / b:.2f}" if b > 0 else "n/a"

        print(f"  ratio loaded/idle: p50 {ratio(loaded.lateness_p50_s, idle.lateness_p50_s)}, "
              f"p99 {ratio(loaded.lateness_p99_s, idle.lateness_p99_s)}, "
              f"max {ratio(loaded.lateness_max_s, idle.lateness_max_s)}")  # fmt: skip
        return idle, loaded
    finally:
        ctx.live.close_all()
        server.should_exit = True
        thread.join(10)


# --- several units in one worker group ------------------------------------------------
#: the p99 lateness a unit of a full group may see [s] (the target with 16 units)
LATENESS_TARGET_S = 200e-6
#: the closed-loop units' reference [deg]
REFERENCE_DEG = 30.0


def _median_ns(fn: Callable[[], object], n: int = 5000) -> float:
    """The median time of one call of ``fn`` over ``n`` calls, in blocks of 100 [ns]."""
    import statistics

    perf = time.perf_counter_ns
    blocks = []
    for _ in range(n // 100):
        t0 = perf()
        for _ in range(100):
            fn()
        blocks.append((perf() - t0) / 100)
    return statistics.median(blocks)


@dataclass(frozen=True)
class TickBudget:
    """A unit's share of a group tick, measured in this process [s]."""

    sim_step_s: float  # the simulator: read + step
    law_s: float  # the thesis law's update
    ring_write_s: float  # the rest of an open-loop tick: supervisor check, record, ring
    tick_open_s: float  # a whole open-loop tick
    tick_closed_s: float  # a whole closed-loop tick

    def lines(self, units_per_core: int) -> list[str]:
        per_unit = max(self.tick_open_s, self.tick_closed_s)
        slot = slot_width_s(units_per_core)
        verdict = "fits" if per_unit <= slot else "OVERRUNS"
        fits = max(1, int(RuntimeConfig().period_s * SLOT_SPREAD_SHARE // per_unit))
        return [
            f"tick budget per unit: simulator step {self.sim_step_s * 1e6:.1f} µs, law "
            f"{self.law_s * 1e6:.1f} µs, ring write + supervisor "
            f"{self.ring_write_s * 1e6:.1f} µs; whole tick open loop "
            f"{self.tick_open_s * 1e6:.1f} µs, closed loop {self.tick_closed_s * 1e6:.1f} µs "
            f"(the simulator's share of an open-loop tick "
            f"{self.sim_step_s / self.tick_open_s:.0%})",
            f"units per core {units_per_core}: a slot of {slot * 1e6:.1f} µs per unit "
            f"({SLOT_SPREAD_SHARE:.0%} of the period over {units_per_core} slots); a "
            f"{per_unit * 1e6:.1f} µs tick {verdict} it (at this cost the slots allow "
            f"{fits} unit(s) per core without a member delaying the next)",
        ]


def slot_width_s(units: int) -> float:
    """The slot a member of a group of ``units`` has for its tick [s]."""
    return RuntimeConfig().period_s * SLOT_SPREAD_SHARE / units


def tick_budget(cpu: int | None = None) -> TickBudget:
    """Time the parts of a unit's tick in this thread, pinned to ``cpu`` at SCHED_FIFO
    as a group's control thread runs them (what the OS refuses is left as is)."""
    from app.runtime.pacing import apply_realtime_privileges, drop_realtime_privileges

    before = os.sched_getaffinity(0)
    apply_realtime_privileges(RuntimeConfig(pacing="realtime", cpu=cpu))
    try:
        return _tick_budget()
    finally:
        drop_realtime_privileges()
        os.sched_setaffinity(0, before)


def _pause() -> None:
    time.sleep(0.2)  # leave the CPU to others between two timings (no RT throttling)


def _tick_budget() -> TickBudget:
    from app.runtime.loop import GuardedDriver, UnitLoop
    from app.services.laws import unit_law
    from hardware.simulated import SimulatedThrottle

    seg = TelemetrySegment.create(1 << 12)
    try:
        sim = SimulatedThrottle(seed=0)
        sim.enable()
        sim.write(1.5)

        def sim_step() -> None:
            sim.read()
            sim.step()

        law = unit_law()
        angle = sim.read().sensor1_deg
        law.reset(angle)

        def law_update() -> None:
            law.update(angle, REFERENCE_DEG)

        cfg = RuntimeConfig(pacing="realtime", ring_capacity=1 << 12)
        loop = UnitLoop(
            GuardedDriver(SimulatedThrottle(seed=1), seg.header_mv), unit_law(), cfg, seg,
            lambda _e: None,
        )  # fmt: skip
        loop.handle(0, "set_voltage", {"voltage_v": 1.5})
        loop.handle(0, "set_mode", {"mode": "voltage"})
        for _ in range(500):
            sim_step(), law_update(), loop.tick()  # warm the caches and compiled code
        _pause()
        sim_s = _median_ns(sim_step) * 1e-9
        _pause()
        law_s = _median_ns(law_update) * 1e-9
        _pause()
        open_s = _median_ns(loop.tick) * 1e-9
        loop.handle(0, "set_reference", {"reference_deg": REFERENCE_DEG, "enter": True})
        for _ in range(500):
            loop.tick()
        _pause()
        closed_s = _median_ns(loop.tick) * 1e-9
        del loop
    finally:
        seg.close()
    return TickBudget(sim_s, law_s, max(0.0, open_s - sim_s), open_s, closed_s)


@dataclass(frozen=True)
class UnitRow:
    label: str
    mode: str
    ticks: int
    p50_s: float
    p99_s: float
    max_s: float
    overruns: int
    longest_run: int
    faults: str

    def line(self) -> str:
        return (
            f"{self.label:>9} {self.mode:>11} {self.ticks:>8} {self.p50_s * 1e6:>8.0f} "
            f"{self.p99_s * 1e6:>8.0f} {self.max_s * 1e6:>8.0f} {self.overruns:>8} "
            f"{self.longest_run:>8}  {self.faults or '-'}"
        )


HEADER = (
    f"{'unit':>9} {'mode':>11} {'ticks':>8} {'p50 µs':>8} {'p99 µs':>8} {'max µs':>8} "
    f"{'overruns':>8} {'run':>8}  faults"
)


def _row(label: str, mode: str, hist: Any, overruns: int, run: int, faults: str) -> UnitRow:
    import numpy as np

    from app.runtime import lateness_percentiles_s
    from app.runtime import layout as L

    p50, p99 = lateness_percentiles_s(hist, (0.5, 0.99))
    nonzero = np.nonzero(hist)[0]
    top = (int(nonzero[-1]) + 1) * L.HIST_BIN_NS * 1e-9 if nonzero.size else float("nan")
    return UnitRow(label, mode, int(hist.sum()), p50, p99, top, overruns, run, faults)


def measure_units(n: int, duration_s: float) -> list[UnitRow]:
    """N simulated units in one worker group for ``duration_s``: a row per unit, then
    the overall row (lateness over every unit's ticks; max is the top histogram bin)."""
    from app.runtime import GroupConfig, LawSpec, WorkerGroup
    from app.services.activation import warm_laws
    from app.services.runtime import LAW_FACTORY, realtime_cpus

    cpu = realtime_cpus()[0]

    def config(seed: int) -> RuntimeConfig:
        return RuntimeConfig(
            driver=DriverSpec("simulated", {"seed": seed}),
            law=LawSpec(LAW_FACTORY, {}),
            pacing="realtime",
            cpu=cpu,
            warm_laws=warm_laws(),
        )

    group = WorkerGroup(GroupConfig(config(0), cpu, n), name=f"bench-{n}")
    group.start()
    units: list[UnitRuntime] = []
    closed = [i % 2 == 1 for i in range(n)]
    try:
        for i in range(n):
            rt = UnitRuntime(config(i), name=f"u{i}", group=group)
            units.append(rt)
            rt.start()
        time.sleep(0.5)  # settle past the joins

        def drive(rt: UnitRuntime, is_closed: bool) -> None:
            if is_closed:
                rt.request("set_reference", reference_deg=REFERENCE_DEG, enter=True)
            else:
                rt.request("set_voltage", voltage_v=1.5, enter=True)

        for rt, is_closed in zip(units, closed, strict=True):
            for attempt in (1, 2):  # a stall during the joins may have latched a fault
                try:
                    drive(rt, is_closed)
                    break
                except RuntimeCommandError as exc:
                    print(f"  {rt.name}: {exc}" + ("; reset, driven again" if attempt == 1 else
                                                  "; measured with the motor off"))  # fmt: skip
                    rt.reset_fault()
        time.sleep(0.5)
        readers = [rt.reader() for rt in units]
        before = [rt.health() for rt in units]
        seqs = [r.head for r in readers]
        t_end = time.monotonic() + duration_s
        while time.monotonic() < t_end:  # the app side reads every ring at ~20 Hz
            time.sleep(0.05)
            for k, reader in enumerate(readers):
                _, seqs[k], _ = reader.read_since(seqs[k])
        after = [rt.health() for rt in units]
        _, records = readers[0].stalls()  # a group's stalls are in every member's table
        new = after[0].stalls - before[0].stalls
        stalls = records[len(records) - min(new, len(records)) :] if new > 0 else []
    finally:
        for rt in units:
            with contextlib.suppress(Exception):
                rt.close()
        group.close()
    rows = []
    total = None
    for i, (b, a) in enumerate(zip(before, after, strict=True)):
        hist = a.lateness_hist - b.lateness_hist
        total = hist if total is None else total + hist
        faults = ", ".join(str(f.name) for f in RuntimeFault if f and a.faults & f)
        mode = "closed_loop" if closed[i] else "voltage"
        rows.append(
            _row(f"u{i}", mode, hist, a.overruns - b.overruns, a.longest_overrun_run, faults)
        )
    assert total is not None
    print_stalls(f"{n} unit(s)", new, stalls)
    rows.append(
        _row(
            f"all {n}",
            "mix" if n > 1 else rows[0].mode,
            total,
            max(r.overruns for r in rows),
            max(r.longest_run for r in rows),
            ", ".join(sorted({name for r in rows if r.faults for name in r.faults.split(", ")})),
        )
    )
    return rows


def print_stalls(label: str, n_stalls: int, stalls: list[StallRecord], limit: int = 6) -> None:
    """The group's stalls over the measurement, by cause, and the last few."""
    counts = Counter(r.cause.name.lower() for r in stalls)
    causes = ", ".join(f"{name} {k}" for name, k in counts.most_common()) or "none"
    print(f"  {label}: stalls > {STALL_THRESHOLD_S * 1e3:.0f} ms during the measurement: "
          f"{n_stalls} ({causes})")  # fmt: skip
    for r in stalls[-limit:]:
        print(f"    {r.line()}")


def run_units(counts: list[int], duration_s: float) -> dict[int, list[UnitRow]]:
    """The tick budget, then a table per N; returns the rows by N."""
    from app.config import Settings

    load = os.getloadavg()
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; {os.cpu_count()} CPUs")
    from app.services.runtime import realtime_cpus

    budget = tick_budget(realtime_cpus()[0])
    for line in budget.lines(Settings().runtime_units_per_core):
        print(line)
    host = measure_host_pauses(realtime_cpus()[0], duration_s)
    print(host.line())
    print(f"  {host.late_counts[-1]} pause(s) of more than 4 ms: each one is a run of more "
          "than 3 missed deadlines in any loop on this CPU")  # fmt: skip
    out = {}
    for n in counts:
        rows = measure_units(n, duration_s)
        out[n] = rows
        print(f"\n{n} unit(s), one worker group, {duration_s:.0f} s "
              f"(run = longest run of consecutive overruns since the unit started)")  # fmt: skip
        print(HEADER)
        for row in rows if n > 1 else rows[-1:]:
            print(row.line())
        if n > 1:
            worst = max(rows[:-1], key=lambda r: r.p99_s)
            verdict = "meets" if rows[-1].p99_s <= LATENESS_TARGET_S else "MISSES"
            print(f"  each unit in its own slot of {slot_width_s(n) * 1e6:.1f} µs; the worst "
                  f"unit's p99 {worst.p99_s * 1e6:.0f} µs ({worst.label}); all units' p99 "
                  f"{rows[-1].p99_s * 1e6:.0f} µs {verdict} the "
                  f"{LATENESS_TARGET_S * 1e6:.0f} µs target")  # fmt: skip
    print("\nsummary (all units):")
    print(f"{'N':>4} {'p50 µs':>8} {'p99 µs':>8} {'max µs':>8} {'overruns':>8} {'run':>4}")
    for n, rows in out.items():
        r = rows[-1]
        print(f"{n:>4} {r.p50_s * 1e6:>8.0f} {r.p99_s * 1e6:>8.0f} {r.max_s * 1e6:>8.0f} "
              f"{r.overruns:>8} {r.longest_run:>4}")  # fmt: skip
    load = os.getloadavg()
    print(f"load average at the end {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=60.0, help="seconds (default 60)")
    parser.add_argument("--loaded", action="store_true", help="idle, then REST + 10 WS load")
    parser.add_argument(
        "--units", default=None, metavar="N[,N...]",
        help="N simulated units in one worker group, e.g. 1,4,16 (a table per N)",
    )  # fmt: skip
    args = parser.parse_args(argv)
    if not args.duration_s > 0:
        parser.error(f"--duration-s must be > 0, got {args.duration_s}")
    if args.units is not None:
        try:
            counts = [int(part) for part in args.units.split(",")]
        except ValueError:
            parser.error(f"--units must be counts separated by commas, got {args.units!r}")
        if not counts or min(counts) < 1:
            parser.error(f"--units counts must be >= 1, got {args.units!r}")
        run_units(counts, args.duration_s)
        return 0
    if args.loaded:
        run_loaded(args.duration_s)
        return 0
    result = measure(args.duration_s)
    print(result.granted)
    report(result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
