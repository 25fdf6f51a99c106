"""The live view's recorder: a ``recording`` job saves the telemetry from start to stop.

Stop is the job's cancel: for this kind it ends the recording and keeps it (``done``, with
a trace that downloads as MDF4 and as CSV).
"""

from __future__ import annotations

import csv
import io
import time

import numpy as np
from asammdf import MDF

from app.jobs.kinds.recording import CHANNELS
from tests.app.api.conftest import Api, register_unit
from tests.app.jobs.fixtures import lapi, start, wait

__all__ = ["lapi"]


def _download(api: Api, run_id: int, tmp_path) -> tuple[MDF, dict[str, np.ndarray]]:
    url = f"/api/runs/{run_id}/trace"
    mdf_answer = api.client.get(url, headers=api.operator)
    assert mdf_answer.status_code == 200
    path = tmp_path / f"run-{run_id}.mf4"
    path.write_bytes(mdf_answer.content)
    csv_answer = api.client.get(f"{url}?format=csv", headers=api.operator)
    assert csv_answer.status_code == 200
    rows = list(csv.reader(io.StringIO(csv_answer.text)))
    header, body = rows[0], rows[1:]
    columns = {n: np.array([float(r[i]) if r[i] else np.nan for r in body]) for i, n in
               enumerate(header)}  # fmt: skip
    return MDF(path), columns


def test_record_realtime_telemetry_from_start_to_stop(api: Api, tmp_path) -> None:
    unit_id = register_unit(api)
    base = f"/api/units/{unit_id}"
    # not connected: refused up front, nothing queued
    refused = start(api, unit_id, "recording")
    assert refused.status_code == 409 and "not connected" in refused.json()["detail"]
    bad = start(api, unit_id, "recording", max_duration_s=601)
    assert bad.status_code == 422 and "max_duration_s" in bad.text
    assert api.client.post(f"{base}/connect", headers=api.operator).status_code == 200
    try:
        stepped = api.client.post(f"{base}/step", json={"angle_deg": 30.0}, headers=api.operator)
        assert stepped.status_code == 200, stepped.text
        started = start(api, unit_id, "recording", label="bench check")
        assert started.status_code == 202, started.text
        run_id = started.json()["id"]
        time.sleep(0.6)
        stopped = api.client.post(f"/api/jobs/{run_id}/cancel", headers=api.operator)
        assert stopped.status_code == 200, stopped.text
        run = wait(api, run_id)
    finally:
        api.client.post(f"{base}/disconnect", headers=api.operator)
    assert run["status"] == "done" and run["has_trace"], run
    m = run["metrics"]
    assert m["stopped_by"] == "stop" and m["lost"] == 0 and m["label"] == "bench check"
    assert m["sample_interval_s"] == 1e-3
    listed = api.client.get(f"/api/jobs?unit_id={unit_id}", headers=api.operator).json()
    assert [r["id"] for r in listed if r["kind"] == "recording"] == [run_id]
    mdf, columns = _download(api, run_id, tmp_path)
    with mdf:
        assert mdf.version.startswith("4")
        n = len(columns["t_s"])
        assert n == m["samples"] and n > 100  # 0.6 s of a 1 ms loop, minus start-up
        for name in CHANNELS:
            sig = mdf.get(name)
            assert len(sig.samples) == n
            np.testing.assert_array_equal(sig.samples.astype(float), columns[name])
            np.testing.assert_array_equal(sig.timestamps, columns["t_s"])
        assert mdf.get("sensor1_deg").unit == "deg" and mdf.get("voltage_v").unit == "V"
    np.testing.assert_allclose(np.diff(columns["t_s"]), 1e-3)
    assert columns["t_s"][0] == 0.0
    assert np.all(columns["reference_deg"] == 30.0)  # the step's reference, held all along


def test_recording_in_lockstep_stops_at_its_duration(lapi: Api, tmp_path) -> None:
    api = lapi
    unit_id = register_unit(api)
    base = f"/api/units/{unit_id}"
    assert api.client.post(f"{base}/connect", headers=api.operator).status_code == 200
    try:
        run_id = start(api, unit_id, "recording", max_duration_s=0.25).json()["id"]
        runtime = api.app.state.ctx.live.runtime(unit_id)
        # the recorder does not drive a lockstep loop: advance it until the recording ends
        deadline = time.monotonic() + 60
        while api.client.get(f"/api/jobs/{run_id}", headers=api.operator).json()["status"] in (
            "queued",
            "running",
        ):
            assert time.monotonic() < deadline
            runtime.run_ticks(50)
        run = wait(api, run_id)
    finally:
        api.client.post(f"{base}/disconnect", headers=api.operator)
    assert run["status"] == "done", run
    assert run["metrics"]["stopped_by"] == "max_duration_s"
    mdf, columns = _download(api, run_id, tmp_path)
    with mdf:
        assert len(mdf.get("sensor1_deg").samples) == 250
    assert len(columns["t_s"]) == 250 and run["metrics"]["samples"] == 250
    np.testing.assert_allclose(columns["t_s"], np.arange(250) * 1e-3)


def test_a_recording_runs_beside_a_step_job_and_records_it(api: Api, tmp_path) -> None:
    unit_id = register_unit(api)
    base = f"/api/units/{unit_id}"
    assert api.client.post(f"{base}/connect", headers=api.operator).status_code == 200
    try:
        rec = start(api, unit_id, "recording", label="while stepping")
        assert rec.status_code == 202, rec.text
        rec_id = rec.json()["id"]
        # at most one recording per unit
        again = start(api, unit_id, "recording")
        assert again.status_code == 409, again.text
        assert f"job {rec_id} (recording)" in again.json()["detail"]
        # the recording does not hold the unit's job slot: a step runs beside it
        step = start(api, unit_id, "step", from_deg=20, to_deg=30)
        assert step.status_code == 202, step.text
        step_id = step.json()["id"]
        # ...which does: a second exclusive job is refused, naming the step, not the recording
        other = start(api, unit_id, "step", from_deg=30, to_deg=20)
        assert other.status_code == 409 and f"job {step_id} (step)" in other.json()["detail"]
        stepped = wait(api, step_id)
        assert stepped["status"] == "done", stepped["error"]
        running = api.client.get(f"/api/jobs/{rec_id}", headers=api.operator).json()
        assert running["status"] == "running", running
        time.sleep(0.1)
        stopped = api.client.post(f"/api/jobs/{rec_id}/cancel", headers=api.operator)
        assert stopped.status_code == 200, stopped.text
        run = wait(api, rec_id)
    finally:
        api.client.post(f"{base}/disconnect", headers=api.operator)
    assert run["status"] == "done" and run["has_trace"], run
    assert run["metrics"]["lost"] == 0
    _, columns = _download(api, rec_id, tmp_path)
    ref = columns["reference_deg"]
    # the step's reference, played inside the loop while the recorder read the ring: its
    # settle at 20° (600 ms) then its 30° window (400 ms), in that order
    at20 = np.flatnonzero(ref == 20.0)
    at30 = np.flatnonzero(ref == 30.0)
    assert len(at20) >= 590 and len(at30) >= 390, (len(at20), len(at30))
    assert at20[-1] < at30[0]
    # and the plate followed it: it reached near 30° in the recorded sensor
    assert np.nanmax(columns["sensor1_deg"][at30]) > 28.0
