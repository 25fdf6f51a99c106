"""GET /api/viz/3d says where the viser view runs; PUT …/unit picks the unit it shows."""

from __future__ import annotations

import urllib.request
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from app.store import SYSTEM, users
from tests.app.api.conftest import PASSWORD, login, make_settings

pytest.importorskip("viser")


def _client(tmp_path: Path, **overrides: object) -> TestClient:
    app = create_app(make_settings(tmp_path, **overrides))
    with app.state.ctx.store.transaction() as session:
        users.create_user(session, SYSTEM, "olga", "operator", PASSWORD)
    return TestClient(app)


def test_view_runs_on_its_port_and_selects_units(tmp_path: Path) -> None:
    with _client(tmp_path, viser_port=0) as client:
        assert client.get("/api/viz/3d").status_code == 401
        auth = login(client, "olga")
        out = client.get("/api/viz/3d", headers=auth).json()
        assert out["enabled"] is True and out["port"] > 0, out
        assert out["url"] == f"http://127.0.0.1:{out['port']}/"
        with urllib.request.urlopen(out["url"], timeout=10) as r:
            assert r.status == 200
        missing = client.put("/api/viz/3d/unit", json={"unit_id": 999}, headers=auth)
        assert missing.status_code == 404, missing.text
        back = client.put("/api/viz/3d/unit", json={"unit_id": None}, headers=auth)
        assert back.status_code == 200 and back.json()["unit_id"] is None
    # the lifespan's end stopped the viewer: its port no longer answers
    with pytest.raises(OSError):
        urllib.request.urlopen(out["url"], timeout=2)


def test_view_off_by_setting(tmp_path: Path) -> None:
    with _client(tmp_path, viser_enabled=False) as client:
        out = client.get("/api/viz/3d", headers=login(client, "olga")).json()
        assert out["enabled"] is False and out["url"] is None
        assert "settings" in out["reason"]
