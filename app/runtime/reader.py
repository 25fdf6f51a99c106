"""App-side readers of a unit's shared memory: telemetry since a sequence, and health."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.runtime import layout as L
from app.runtime.protocol import Granted, Mode, RuntimeFault
from app.runtime.stalls import StallRecord, read_stalls


def lateness_percentiles_s(hist: np.ndarray, quantiles: tuple[float, ...]) -> tuple[float, ...]:
    """Percentiles of the lateness from a 1 µs-bin histogram (upper bin edge) [s].

    The last bin holds everything >= its lower edge; NaN for an empty histogram.
    """
    counts = np.asarray(hist, dtype=np.int64)
    total = int(counts.sum())
    if total == 0:
        return tuple(float("nan") for _ in quantiles)
    cum = np.cumsum(counts)
    out = []
    for q in quantiles:
        if not 0.0 <= q <= 1.0:
            raise ValueError(f"quantile must be in [0, 1], got {q}")
        idx = int(np.searchsorted(cum, max(1, int(np.ceil(q * total)))))
        out.append((idx + 1) * L.HIST_BIN_NS * 1e-9)
    return tuple(out)


@dataclass(frozen=True)
class HealthSnapshot:
    """The loop's health as published in the header (all times in seconds).

    ``lateness_hist`` is the cumulative 1 µs-bin histogram; :meth:`since` gives the
    health of the interval between two snapshots of the same worker generation.
    """

    generation: int
    pid: int
    pacing: str
    period_s: float
    ticks: int
    heartbeat: int
    lateness_p50_s: float
    lateness_p99_s: float
    lateness_max_s: float
    lateness_last_s: float
    overruns: int
    overrun_run: int
    longest_overrun_run: int
    compute_last_s: float
    compute_max_s: float
    mode: Mode
    faults: RuntimeFault
    driver_faults: int
    force_disable: bool
    granted: Granted
    decimation: int
    running: bool
    watchdog_trips: int
    lateness_hist: np.ndarray
    #: realtime wake-ups later than the stall threshold (see :mod:`app.runtime.stalls`)
    stalls: int = 0
    #: garbage collections in the worker's loop (gc is disabled there: 0 expected)
    gc_runs: int = 0

    @property
    def lateness_samples(self) -> int:
        return int(self.lateness_hist.sum())

    def since(self, earlier: HealthSnapshot) -> tuple[float, float, int]:
        """(p50, p99, samples) of the lateness between ``earlier`` and this snapshot."""
        if earlier.generation != self.generation:
            raise ValueError("snapshots come from different worker generations")
        diff = self.lateness_hist - earlier.lateness_hist
        p50, p99 = lateness_percentiles_s(diff, (0.5, 0.99))
        return p50, p99, int(diff.sum())


class TelemetryReader:
    """Reads new telemetry records and health from a unit's segment (app side).

    Parameters
    ----------
    segment : the unit's :class:`~app.runtime.layout.TelemetrySegment`
    """

    def __init__(self, segment: L.TelemetrySegment) -> None:
        self._seg = segment
        self.capacity = segment.capacity

    @property
    def head(self) -> int:
        """Sequence number the writer will publish next (= records written)."""
        return int(self._seg.header[L.H_HEAD])

    def read_since(self, seq: int, max_records: int | None = None) -> tuple[np.ndarray, int, int]:
        """Records with sequence numbers >= ``seq``.

        Returns ``(records, next_seq, gap_count)``: a copy of the records in order
        (:data:`~app.runtime.layout.RECORD_DTYPE`), the sequence to pass next time,
        and how many records between ``seq`` and the first returned one were lost
        (overwritten before this read). ``max_records`` keeps the oldest ones.
        """
        if seq < 0:
            raise ValueError(f"seq must be >= 0, got {seq}")
        seg = self._seg
        cap = self.capacity
        head = int(seg.header[L.H_HEAD])
        if seq > head:
            raise ValueError(f"seq={seq} is ahead of the writer (head={head})")
        start = max(seq, head - cap)
        stop = head if max_records is None else min(head, start + max(0, int(max_records)))
        if stop <= start:
            return np.empty(0, dtype=L.RECORD_DTYPE), seq, 0
        i0, i1 = start % cap, (stop - 1) % cap + 1
        if i0 < i1:
            recs = seg.ring[i0:i1].copy()
        else:
            recs = np.concatenate((seg.ring[i0:], seg.ring[:i1]))
        # per-slot seqlock: the writer sets a slot's seq to -1, writes the record, then
        # stores its seq; a slot that changed while it was copied shows a different seq
        if i0 < i1:
            seq_again = seg.ring["seq"][i0:i1].copy()
        else:
            seq_again = np.concatenate((seg.ring["seq"][i0:], seg.ring["seq"][:i1]))
        expected = np.arange(start, stop, dtype=np.int64)
        ok = (recs["seq"] == expected) & (seq_again == expected)
        if not ok.all():
            # keep the valid tail (overwrites only ever hit the oldest records)
            keep_from = int(np.nonzero(~ok)[0].max()) + 1
            recs = recs[keep_from:]
            start += keep_from
        return recs, stop, start - seq

    def latest(self, n: int) -> tuple[np.ndarray, int]:
        """The last ``n`` records (fewer at start) and the next sequence number."""
        head = self.head
        recs, nxt, _ = self.read_since(max(0, head - n))
        return recs, nxt

    def stalls(self) -> tuple[int, list[StallRecord]]:
        """(stalls since the worker started, the last recorded ones, oldest first)."""
        return read_stalls(self._seg)

    def health(self) -> HealthSnapshot:
        """A snapshot of the loop's health block."""
        seg = self._seg
        h = seg.header.copy()
        hist = seg.hist.copy()
        p50, p99 = lateness_percentiles_s(hist, (0.5, 0.99))
        return HealthSnapshot(
            generation=int(h[L.H_GENERATION]),
            pid=int(h[L.H_PID]),
            pacing="realtime" if h[L.H_PACING] == 1 else "lockstep",
            period_s=int(h[L.H_PERIOD_NS]) * 1e-9,
            ticks=int(h[L.H_TICKS]),
            heartbeat=int(h[L.H_HEARTBEAT]),
            lateness_p50_s=p50,
            lateness_p99_s=p99,
            lateness_max_s=int(h[L.H_LATE_MAX_NS]) * 1e-9,
            lateness_last_s=int(h[L.H_LATE_LAST_NS]) * 1e-9,
            overruns=int(h[L.H_OVERRUNS]),
            overrun_run=int(h[L.H_OVERRUN_RUN]),
            longest_overrun_run=int(h[L.H_LONGEST_RUN]),
            compute_last_s=int(h[L.H_COMPUTE_LAST_NS]) * 1e-9,
            compute_max_s=int(h[L.H_COMPUTE_MAX_NS]) * 1e-9,
            mode=Mode(int(h[L.H_MODE])),
            faults=RuntimeFault(int(h[L.H_FAULTS])),
            driver_faults=int(h[L.H_DRIVER_FAULTS]),
            force_disable=bool(h[L.H_FORCE_DISABLE]),
            granted=Granted(int(h[L.H_GRANTED])),
            decimation=int(h[L.H_DECIMATION]),
            running=int(h[L.H_STATE]) == L.STATE_RUNNING,
            watchdog_trips=int(h[L.H_WATCHDOG_TRIPS]),
            lateness_hist=hist,
            stalls=int(h[L.H_STALLS]),
            gc_runs=int(h[L.H_GC_RUNS]),
        )
