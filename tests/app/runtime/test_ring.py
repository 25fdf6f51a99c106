"""The telemetry ring: readers see no gaps when fast, count them when they fall behind."""

from __future__ import annotations

import threading
from collections.abc import Iterator

import numpy as np
import pytest

from app.runtime import DriverSpec, RuntimeConfig, TelemetryReader, TelemetrySegment, UnitRuntime
from app.runtime.layout import RECORD_DTYPE
from app.runtime.loop import GuardedDriver, UnitLoop
from app.runtime.reader import lateness_percentiles_s
from hardware.simulated import SimulatedThrottle


@pytest.fixture
def in_process() -> Iterator[tuple[UnitLoop, TelemetryReader]]:
    """The loop body without a process: a 64-record ring written by real ticks."""
    seg = TelemetrySegment.create(64)
    cfg = RuntimeConfig(ring_capacity=64)
    events: list[tuple[object, ...]] = []
    driver = GuardedDriver(SimulatedThrottle(seed=1), seg.header_mv)
    loop = UnitLoop(driver, None, cfg, seg, events.append)
    yield loop, TelemetryReader(seg)
    del loop
    seg.close()


def test_a_fast_reader_sees_every_record(in_process: tuple[UnitLoop, TelemetryReader]) -> None:
    loop, reader = in_process
    seq, got = 0, []
    rng = np.random.default_rng(0)
    for _ in range(100):
        for _ in range(int(rng.integers(0, 64))):  # never more than the ring holds
            loop.tick()
        recs, seq, gaps = reader.read_since(seq)
        assert gaps == 0
        got.append(recs)
    allrecs = np.concatenate(got)
    assert allrecs.size == seq == loop.seq > 1000
    assert np.array_equal(allrecs["seq"], np.arange(seq))
    assert np.array_equal(allrecs["tick"], np.arange(seq))
    assert np.all(np.diff(allrecs["t_s"]) > 0)


def test_a_slow_reader_counts_the_overwritten_records(
    in_process: tuple[UnitLoop, TelemetryReader],
) -> None:
    loop, reader = in_process
    seq, total_gaps, n_read = 0, 0, 0
    for burst in (10, 200, 64, 65, 1000, 3):
        for _ in range(burst):
            loop.tick()
        recs, nxt, gaps = reader.read_since(seq)
        assert gaps == max(0, burst - 64)
        assert recs.size == min(burst, 64)
        assert recs["seq"][0] == seq + gaps and nxt == loop.seq
        total_gaps += gaps
        n_read += recs.size
        seq = nxt
    assert n_read + total_gaps == loop.seq
    recs, nxt, gaps = reader.read_since(seq)
    assert recs.size == 0 and gaps == 0 and nxt == seq
    with pytest.raises(ValueError, match="ahead of the writer"):
        reader.read_since(seq + 1)


def test_concurrent_reader_across_processes_never_returns_torn_or_stale_records() -> None:
    cfg = RuntimeConfig(driver=DriverSpec("simulated", {"seed": 2}), ring_capacity=32)
    with UnitRuntime(cfg) as rt:
        reader = rt.reader()
        done = threading.Event()
        result: dict[str, object] = {}

        def run() -> None:
            result["run"] = rt.run_ticks(20_000)
            done.set()

        threading.Thread(target=run, daemon=True).start()
        seq, n_read, n_gaps, chunks = 0, 0, 0, []
        while not done.is_set() or seq < reader.head:
            recs, seq_next, gaps = reader.read_since(seq)
            if recs.size:
                # a record is whole: its seq is where it belongs and it is the tick it says
                assert np.array_equal(recs["seq"], np.arange(seq + gaps, seq_next))
                assert np.array_equal(recs["tick"], recs["seq"])
                chunks.append(recs["t_s"])
            n_read += recs.size
            n_gaps += gaps
            seq = seq_next
        assert n_read + n_gaps == 20_000 == seq
        assert n_read > 0
        t = np.concatenate(chunks)
        assert np.all(np.diff(t) > 0)


def test_percentiles_from_the_histogram() -> None:
    hist = np.zeros(10_001, dtype=np.int64)
    hist[3] = 98  # 98 samples in [3, 4) µs
    hist[40] = 1  # one in [40, 41) µs
    hist[-1] = 1  # one beyond 10 ms
    p50, p99, p100 = lateness_percentiles_s(hist, (0.5, 0.99, 1.0))
    assert p50 == pytest.approx(4e-6) and p99 == pytest.approx(41e-6)
    assert p100 == pytest.approx(10.001e-3)
    assert all(np.isnan(lateness_percentiles_s(np.zeros(5), (0.5,))))
    assert RECORD_DTYPE.itemsize % 8 == 0
