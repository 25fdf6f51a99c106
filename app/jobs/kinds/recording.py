"""``recording``: the connected unit's telemetry from start to stop, saved as the run's trace.

The recorder of the live view. It reads the unit's telemetry ring (every record the loop
publishes, at its decimation) from the moment the job starts until it is stopped — a
cancel request, which for this kind ends the recording and keeps it (the run is
``done`` with its trace) — or until ``max_duration_s`` of telemetry is recorded. It does
not drive the loop: in ``lockstep`` pacing only what others advance is recorded, and a
wall-clock guard ends a recording that nothing feeds.

Time in the trace is the loop's tick count times its period since the first recorded
sample, so it increases strictly even across lost records (counted in ``lost``).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from pydantic import Field

from app.jobs.base import JobContext, JobInputs, JobKind, JobOutcome, UnitInfo
from app.runtime.layout import RECORD_DTYPE, trace_channels
from app.traces import Trace

#: the channels saved: everything the loop publishes except the ring's bookkeeping
CHANNELS = trace_channels()
#: the longest recording [s] (600 k records at 1 ms: ~70 MB while it runs)
MAX_DURATION_S = 600.0
#: how often the ring is read [s] (the ring holds 65 s at 1 ms: far more than this)
POLL_S = 0.05
#: wall-clock time beyond max_duration_s after which a recording nothing feeds ends [s]
WALL_GRACE_S = 10.0


class RecordingInputs(JobInputs):
    max_duration_s: float = Field(
        default=60.0,
        gt=0.0,
        le=MAX_DURATION_S,
        description="the recording stops by itself after this much telemetry [s]",
    )
    label: str = Field(default="", max_length=200, description="a note saved with the trace")


def _prepare(app: Any, unit: UnitInfo, inputs: RecordingInputs) -> None:
    from app.services.runtime import NotConnected

    if unit.id not in app.live.connected_ids():
        raise NotConnected(
            f"unit {unit.id} is not connected; a recording reads its live telemetry "
            f"(POST /api/units/{unit.id}/connect first)"
        )


def run_recording(job: JobContext, inputs: RecordingInputs) -> JobOutcome:
    runtime = job.app.live.runtime(job.unit.id)
    reader = runtime.reader()
    health = reader.health()
    period_s = health.period_s
    generation = health.generation
    first_seq = seq = reader.head
    chunks: list[np.ndarray] = []
    n = 0
    lost = 0
    tick0: int | None = None
    max_ticks = round(inputs.max_duration_s / period_s)
    wall_deadline = time.monotonic() + inputs.max_duration_s + WALL_GRACE_S
    stopped_by = "stop"
    while True:
        stop = job.cancelled  # read once more after a stop: everything up to it is kept
        if reader.health().generation != generation:
            stopped_by = "the unit's worker restarted"
            break
        recs, seq, gap = reader.read_since(seq)
        lost += gap
        if len(recs):
            if tick0 is None:
                tick0 = int(recs["tick"][0])
            keep = recs[recs["tick"] - tick0 < max_ticks]
            if len(keep):
                chunks.append(keep)
                n += len(keep)
            if len(keep) < len(recs):
                stopped_by = "max_duration_s"
                break
            job.progress(100.0 * (int(recs["tick"][-1]) - tick0) / max_ticks)
        if stop:
            break
        if time.monotonic() > wall_deadline:
            stopped_by = "max_duration_s (wall clock)"
            break
        time.sleep(POLL_S)
    recs = np.concatenate(chunks) if chunks else np.empty(0, dtype=RECORD_DTYPE)
    ticks = recs["tick"].astype(np.int64)
    t_s = (ticks - (ticks[0] if len(ticks) else 0)) * period_s
    comment = f"recording on unit {job.unit.serial}"
    if inputs.label:
        comment += f": {inputs.label}"
    trace = Trace(
        t_s=t_s,
        channels={name: np.asarray(recs[name]).copy() for name in CHANNELS},
        comment=comment,
    )
    duration = float(t_s[-1] + period_s) if len(t_s) else 0.0
    metrics = {
        "samples": n,
        "duration_s": duration,
        "sample_interval_s": period_s * (int(ticks[1] - ticks[0]) if len(ticks) > 1 else 1),
        "lost": lost,
        "first_seq": first_seq,
        "stopped_by": stopped_by,
    }
    if inputs.label:
        metrics["label"] = inputs.label
    return JobOutcome(metrics=metrics, result=None, trace=trace if n else None)


KIND = JobKind(
    name="recording",
    summary="record the connected unit's live telemetry from start to stop (trace: MDF4, CSV)",
    inputs=RecordingInputs,
    run=run_recording,
    prepare=_prepare,
    target="runtime",
    keeps_on_cancel=True,
    concurrent=True,
)
