"""An API on a lockstep runtime (jobs tests), and helpers to wait for jobs."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from app.store import SYSTEM, users
from tests.app.api.conftest import PASSWORD, Api, login, make_settings


@pytest.fixture
def lapi(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Api]:
    """Like the ``api`` fixture, with lockstep pacing (jobs advance the loop themselves)."""
    for var in ("THROTTLELAB_DATABASE_URL", "THROTTLELAB_JWT_SECRET", "THROTTLELAB_DATA_DIR"):
        monkeypatch.delenv(var, raising=False)
    app = create_app(make_settings(tmp_path, runtime_pacing="lockstep"))
    ids: dict[str, int] = {}
    with app.state.ctx.store.transaction() as session:
        for name, role in (("ada", "admin"), ("eve", "engineer"), ("emil", "engineer"),
                           ("olga", "operator")):  # fmt: skip
            ids[name] = users.create_user(session, SYSTEM, name, role, PASSWORD).id
    with TestClient(app) as client:
        yield Api(client, app, login(client, "ada"), login(client, "eve"), login(client, "emil"),
                  login(client, "olga"), ids)  # fmt: skip


def start(api: Api, unit_id: int, kind: str, headers: dict[str, str] | None = None,
          **inputs: Any) -> Any:  # fmt: skip
    return api.client.post(
        f"/api/units/{unit_id}/jobs",
        json={"kind": kind, "inputs": inputs},
        headers=headers or api.operator,
    )


def wait(api: Api, run_id: int, timeout_s: float = 120.0) -> dict[str, Any]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        job: dict[str, Any] = api.client.get(f"/api/jobs/{run_id}", headers=api.operator).json()
        if job["status"] not in ("queued", "running"):
            return job
        time.sleep(0.1)
    raise AssertionError(f"job {run_id} still {job['status']} after {timeout_s} s")
