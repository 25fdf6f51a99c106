"""Connected units over REST and WebSocket: a real runtime worker on the simulated unit."""

from __future__ import annotations

import itertools
import time
from typing import Any

import pytest
from starlette.websockets import WebSocketDisconnect

from app.runtime.layout import RECORD_DTYPE
from tests.app.api.conftest import Api, field_named, register_unit
from tests.app.runtime.test_wire_record import generator


def test_connect_step_stream_and_disconnect(api: Api) -> None:
    unit_id = register_unit(api)
    base = f"/api/units/{unit_id}"
    post = api.client.post
    assert post(f"{base}/step", json={"angle_deg": 30}, headers=api.operator).status_code == 409
    status = api.client.get(f"{base}/status", headers=api.operator).json()
    assert status["connected"] is False
    connected = post(f"{base}/connect", headers=api.operator)
    assert connected.status_code == 200, connected.text
    try:
        body = connected.json()
        assert (body["alive"], body["mode"], body["has_law"]) == (True, "off", True)
        again = post(f"{base}/connect", headers=api.operator)
        assert again.status_code == 409 and "already connected" in again.json()["detail"]
        for bad, field in (
            ({"angle_deg": 95}, "angle_deg"),
            ({"angle_deg": "up"}, "angle_deg"),
            ({}, "angle_deg"),
        ):
            answer = post(f"{base}/step", json=bad, headers=api.operator)
            assert answer.status_code == 422 and field_named(answer, field)
        answer = post(f"{base}/mode", json={"mode": "turbo"}, headers=api.operator)
        assert answer.status_code == 422 and field_named(answer, "mode")
        answer = post(f"{base}/voltage", json={"voltage_v": 13}, headers=api.operator)
        assert answer.status_code == 422 and field_named(answer, "voltage_v")

        stepped = post(f"{base}/step", json={"angle_deg": 30.0}, headers=api.operator)
        assert stepped.status_code == 200, stepped.text
        assert (stepped.json()["mode"], stepped.json()["reference_deg"]) == ("closed_loop", 30.0)
        token = api.operator["Authorization"].split()[1]
        angles: list[float] = []
        seqs: list[int] = []
        url = f"/ws/units/{unit_id}/telemetry?decimation=10"
        with api.client.websocket_connect(url) as ws:
            ws.send_json({"type": "auth", "token": token})
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline and not (angles and abs(angles[-1] - 30) < 1):
                batch = ws.receive_json()
                assert batch["type"] == "telemetry" and batch["lost"] == 0
                # the message is what the dashboard's generated TelemetryBatch type says
                assert list(batch) == [key for key, _ in generator().BATCH_KEYS]
                assert batch["fields"] == list(RECORD_DTYPE.names or ())
                i_seq = batch["fields"].index("seq")
                i_angle = batch["fields"].index("sensor1_deg")
                seqs += [row[i_seq] for row in batch["samples"]]
                angles += [row[i_angle] for row in batch["samples"]]
        assert angles and abs(angles[-1] - 30.0) < 1.0, angles[-5:]
        assert all(s % 10 == 0 for s in seqs)
        assert all(b - a == 10 for a, b in itertools.pairwise(seqs))  # no gaps

        status = api.client.get(f"{base}/status", headers=api.operator).json()
        assert status["faults"] == [] and status["health"]["ticks"] > 100
        metrics = api.client.get("/metrics", headers=api.operator).text
        assert f'throttlelab_loop_alive{{unit_id="{unit_id}"}} 1' in metrics
        assert "throttlelab_loop_lateness_p99_seconds" in metrics
        assert (
            post(f"{base}/mode", json={"mode": "off"}, headers=api.operator).json()["mode"] == "off"
        )
        assert post(f"{base}/reset-fault", headers=api.operator).status_code == 200
    finally:
        stopped = post(f"{base}/disconnect", headers=api.operator)
    assert stopped.status_code == 200 and stopped.json()["connected"] is False
    assert post(f"{base}/disconnect", headers=api.operator).status_code == 409


def test_live_refusals_without_a_worker(api: Api) -> None:
    unit_id = register_unit(api)
    post = api.client.post
    assert post("/api/units/999/connect", headers=api.operator).status_code == 404
    assert post(f"/api/units/{unit_id}/connect").status_code == 401
    for path, body in (("mode", {"mode": "off"}), ("reset-fault", None), ("disconnect", None)):
        answer = post(f"/api/units/{unit_id}/{path}", json=body, headers=api.operator)
        assert answer.status_code == 409 and "not connected" in answer.json()["detail"]
    assert api.client.get("/api/units/999/status", headers=api.eng).status_code == 404
    url = f"/ws/units/{unit_id}/telemetry"
    token = api.eng["Authorization"].split()[1]

    def closed(first: object | None = None, path: str = url, **headers: str) -> Any:
        with pytest.raises(WebSocketDisconnect) as refused:
            with api.client.websocket_connect(path, headers=headers) as ws:
                if first is not None:
                    ws.send_json(first)
                ws.receive_json()
        return refused.value

    assert closed({"type": "auth", "token": "bad"}).code == 4401
    assert closed({"token": token}).code == 4401  # not an auth message
    in_url = closed(path=f"{url}?token={token}")
    assert in_url.code == 4401 and "URL" in in_url.reason
    foreign = closed({"type": "auth", "token": token}, origin="https://evil.example")
    assert foreign.code == 4403
    # the page's own origin, a first-message token: authenticated, then "not connected"
    own = closed({"type": "auth", "token": token}, origin="http://testserver")
    assert own.code == 4409 and "not connected" in own.reason
    header = closed(authorization=f"Bearer {token}")  # non-browser clients: the header
    assert header.code == 4409


@pytest.mark.slow
def test_an_overrun_fault_says_when_and_why_the_loop_stalled(api: Api) -> None:
    import os
    import signal

    unit_id = register_unit(api)
    base = f"/api/units/{unit_id}"
    connected = api.client.post(f"{base}/connect", headers=api.operator)
    assert connected.status_code == 200, connected.text
    try:
        pid = connected.json()["pid"]
        time.sleep(0.5)
        os.kill(pid, signal.SIGSTOP)  # the loop stalls: the watchdog and the overrun count trip
        time.sleep(0.05)
        os.kill(pid, signal.SIGCONT)
        deadline = time.monotonic() + 10
        status = api.client.get(f"{base}/status", headers=api.operator).json()
        while time.monotonic() < deadline and not status["last_stall"]:
            time.sleep(0.1)
            status = api.client.get(f"{base}/status", headers=api.operator).json()
        assert {"OVERRUN", "WATCHDOG"} & set(status["faults"]), status
        assert "ms late" in status["last_stall"] and status["last_stall_at"] is not None
        if status["responding"] and status["fault_message"]:  # the loop's own latch: its time
            assert status["fault_at"] is not None
        reset = api.client.post(f"{base}/reset-fault", headers=api.operator).json()
        assert reset["faults"] == [] and reset["last_stall"] is None and reset["fault_at"] is None
    finally:
        api.client.post(f"{base}/disconnect", headers=api.operator)
