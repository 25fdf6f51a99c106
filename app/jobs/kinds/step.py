"""``step``: a reference step on the connected unit's runtime, scored against SPEC §2.

The step runs inside the unit's 1 ms loop as an experiment (a reference signal played
sample by sample: hold ``from_deg`` for ``settle_s``, then ``to_deg`` for ``window_s``), so
its timing is the loop's. In ``realtime`` pacing the job waits for the record; in
``lockstep`` pacing it advances the loop itself with ``run`` commands. A cancel sends
``cancel_experiment`` to the loop.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from pydantic import Field, model_validator

from app.jobs.base import JobCancelled, JobContext, JobInputs, JobKind, JobOutcome, UnitInfo
from app.jobs.base import json_clean as clean
from app.runtime.layout import trace_channels
from app.traces import Trace

H_S = 1e-3
#: the trace's channels: the telemetry record's fields but the fault bits
CHANNELS = trace_channels("driver_faults", "runtime_faults")


class StepInputs(JobInputs):
    from_deg: float = Field(ge=0.0, le=90.0, description="settled start angle [deg]")
    to_deg: float = Field(ge=0.0, le=90.0, description="step target angle [deg]")
    settle_s: float = Field(default=0.6, ge=0.05, le=10.0, description="hold at from_deg [s]")
    window_s: float = Field(default=0.4, ge=0.1, le=10.0, description="step window [s]")

    @model_validator(mode="after")
    def _distinct(self) -> StepInputs:
        if self.from_deg == self.to_deg:
            raise ValueError("to_deg must differ from from_deg")
        return self


def _prepare(app: Any, unit: UnitInfo, inputs: StepInputs) -> None:
    from app.services.runtime import NotConnected

    if unit.id not in app.live.connected_ids():
        raise NotConnected(
            f"unit {unit.id} is not connected; the step job runs on its runtime "
            f"(POST /api/units/{unit.id}/connect first)"
        )


def _wait(job: JobContext, runtime: Any, handle: Any, n: int, lockstep: bool) -> Any:
    done_ticks = 0
    chunk = 50
    while not handle.done():
        if job.cancelled:
            try:
                runtime.request("cancel_experiment")
            except Exception:
                pass  # it finished meanwhile
            if lockstep:
                runtime.run_ticks(1)
            handle.result(30.0)
            raise JobCancelled(f"run {job.run_id} cancelled")
        if lockstep:
            runtime.run_ticks(min(chunk, max(n - done_ticks, 1)))
            done_ticks += chunk
            job.progress(100.0 * min(done_ticks, n) / n)
        else:
            time.sleep(0.05)
            status = runtime.request("status")
            exp = status.get("experiment") or {}
            if exp.get("n_samples"):
                job.progress(100.0 * exp["k"] / exp["n_samples"])
    return handle.result(30.0)


def run_step(job: JobContext, inputs: StepInputs) -> JobOutcome:
    from core.identification.signals import steps
    from core.metrics import step_metrics

    runtime = job.app.live.runtime(job.unit.id)
    lockstep = runtime.config.pacing == "lockstep"
    signal = steps([inputs.from_deg, inputs.to_deg], [inputs.settle_s, inputs.window_s], H_S)
    handle = runtime.start_experiment(signal, target="reference")
    record = _wait(job, runtime, handle, handle.n_samples, lockstep)
    if not record.completed:
        raise RuntimeError(f"the step experiment stopped early: {record.error}")
    recs = record.records
    n_settle = round(inputs.settle_s / H_S)
    window = recs[n_settle:]
    t_win = np.arange(window.shape[0]) * H_S
    metrics = step_metrics(t_win, window["sensor1_deg"], inputs.from_deg, inputs.to_deg,
                           inputs.window_s)  # fmt: skip
    t_s = np.arange(recs.shape[0]) * H_S
    trace = Trace(
        t_s=t_s,
        channels={name: np.asarray(recs[name]).copy() for name in CHANNELS},
        comment=f"step {inputs.from_deg} -> {inputs.to_deg} deg on unit {job.unit.serial}",
    )
    m = clean(metrics.to_dict())
    m.update({"from_deg": inputs.from_deg, "to_deg": inputs.to_deg, "samples": len(recs)})
    return JobOutcome(metrics=m, result={"evidence": {"step": m}}, trace=trace)


KIND = JobKind(
    name="step",
    summary="a reference step on the connected unit's loop, scored against SPEC §2",
    inputs=StepInputs,
    run=run_step,
    prepare=_prepare,
    target="runtime",
)
