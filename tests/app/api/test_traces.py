"""Trace download: the MDF4 file opens with asammdf and holds the same samples as the CSV."""

from __future__ import annotations

import numpy as np
from asammdf import MDF

from tests.app.api.conftest import Api, register_unit
from tests.app.jobs.fixtures import lapi, start, wait

__all__ = ["lapi"]


def test_battery_trace_as_mdf4_and_csv(lapi: Api, tmp_path) -> None:
    api = lapi
    unit_id = register_unit(api)
    run = wait(api, start(api, unit_id, "battery", groups=["below"]).json()["id"])
    assert run["status"] == "done" and run["has_trace"], run["error"]
    url = f"/api/runs/{run['id']}/trace"
    mdf_answer = api.client.get(url, headers=api.operator)
    assert mdf_answer.status_code == 200
    path = tmp_path / "run.mf4"
    path.write_bytes(mdf_answer.content)
    csv_answer = api.client.get(f"{url}?format=csv", headers=api.operator)
    assert csv_answer.status_code == 200 and csv_answer.headers["content-type"].startswith(
        "text/csv"
    )
    rows = [line.split(",") for line in csv_answer.text.splitlines()]
    header, body = rows[0], rows[1:]
    columns = {n: np.array([float(r[i]) if r[i] else np.nan for r in body]) for i, n in
               enumerate(header)}  # fmt: skip
    assert len(body) == 4 * 1000  # four steps of 0.6 s settle + 0.4 s window at 1 ms
    with MDF(path) as mdf:
        assert mdf.version.startswith("4")
        for name in header[1:]:
            sig = mdf.get(name)
            np.testing.assert_array_equal(sig.samples.astype(float), columns[name])
            np.testing.assert_array_equal(sig.timestamps, columns["t_s"])
        assert mdf.get("sensor1_deg").unit == "deg" and mdf.get("applied_v").unit == "V"
        assert mdf.get("current_a").unit == "A" and mdf.get("step_index").unit == ""
    np.testing.assert_allclose(np.diff(columns["t_s"]), 1e-3)
    # the samples are the battery's: the reference follows SPEC §3's "below" steps and the
    # plate ends each window near its target wherever the step passed its metrics
    steps = run["result"]["evidence"]["battery"]["steps"]
    for i, step in enumerate(steps):
        window = slice(i * 1000 + 600, (i + 1) * 1000)
        assert np.all(columns["reference_deg"][window] == step["to_deg"])
        assert np.all(columns["step_index"][window] == i)
        if step["pass"]:
            assert abs(columns["sensor1_deg"][window][-1] - step["to_deg"]) < 0.2


def test_trace_errors(lapi: Api) -> None:
    api = lapi
    unit_id = register_unit(api)
    assert api.client.get("/api/runs/999/trace", headers=api.operator).status_code == 404
    assert api.client.get("/api/runs/1/trace").status_code == 401
    ident = start(api, unit_id, "identification")
    run_id = ident.json()["id"]
    api.client.post(f"/api/jobs/{run_id}/cancel", headers=api.operator)
    answer = api.client.get(f"/api/runs/{run_id}/trace", headers=api.operator)
    assert answer.status_code == 404 and "no trace" in answer.json()["detail"]
    answer = api.client.get(f"/api/runs/{run_id}/trace?format=xls", headers=api.operator)
    assert answer.status_code == 422
    assert api.client.get("/api/runs/0/trace", headers=api.operator).status_code == 422
