"""A killed worker: SIGKILL a connected unit's runtime worker in a live app (realtime)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from tests.app.api.conftest import PASSWORD, login, make_settings
from tests.reliability.worker_kill import kill_worker_through_api

pytestmark = pytest.mark.slow


@pytest.fixture
def live(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> Iterator[tuple[TestClient, dict[str, str], int]]:
    from app.main import create_app
    from app.store import SYSTEM, users

    for var in ("THROTTLELAB_DATABASE_URL", "THROTTLELAB_JWT_SECRET", "THROTTLELAB_DATA_DIR"):
        monkeypatch.delenv(var, raising=False)
    app = create_app(make_settings(tmp_path, runtime_pacing="realtime"))
    with app.state.ctx.store.transaction() as session:
        users.create_user(session, SYSTEM, "eve", "engineer", PASSWORD)
    with TestClient(app) as client:
        heads = login(client, "eve")
        made = client.post(
            "/api/units",
            json={"serial": "ETB-KILL-1", "connection_settings": {"address": "nominal"}},
            headers=heads,
        )
        assert made.status_code == 201, made.text
        yield client, heads, made.json()["id"]


def test_killed_worker_is_reported_safe_and_reconnects(
    live: tuple[TestClient, dict[str, str], int],
) -> None:
    client, heads, unit_id = live
    token = heads["Authorization"].removeprefix("Bearer ")

    def read_seq() -> int:
        with client.websocket_connect(f"/ws/units/{unit_id}/telemetry?token={token}") as sock:
            sock.receive_json()  # the first batch starts at the ring's head
            batch = sock.receive_json()
            assert batch["type"] == "telemetry"
            seq: int = batch["next_seq"]
            return seq

    out = kill_worker_through_api(client, heads, unit_id, read_seq)
    # reported: dead with SIGKILL's exit code, within a second, in status and metrics
    assert out.reported_after_ms is not None and out.reported_after_ms < 1000, out
    assert out.crash is not None and "-9" in out.crash, out
    assert out.metrics_alive == 0.0, out
    # safe: nothing can drive the unit (a dead worker's plant is gone; motor commands 409)
    assert out.refused_status == 409, out
    # the API stayed up, and a reconnect starts a fresh worker with the motor off
    assert out.healthz_during == 200 and out.http_5xx == 0, out
    assert out.reconnect_status == 200 and out.new_pid not in (None, out.old_pid), out
    assert out.reconnected_mode == "off" and out.reconnected_faults == [], out
    # the telemetry continues (sequence numbers keep increasing) and commands work
    assert out.seq_after > out.seq_before, out
    assert out.voltage_after_status == 200, out
    assert out.ok
