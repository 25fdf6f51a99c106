"""API fixtures: an app on a fresh SQLite store, users of every role, their bearer headers."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app
from app.store import SYSTEM, users

PASSWORD = "correct-horse-battery"


@pytest.fixture(autouse=True)
def cheap_password_hashing(monkeypatch: pytest.MonkeyPatch) -> None:
    """Argon2 at minimal cost: these tests are about the API, not key stretching."""
    from pwdlib import PasswordHash
    from pwdlib.hashers.argon2 import Argon2Hasher

    from app import security

    cheap = PasswordHash((Argon2Hasher(time_cost=1, memory_cost=1024, parallelism=1),))
    monkeypatch.setattr(security, "_hasher", cheap)


def make_settings(tmp_path: Path, **overrides: object) -> Settings:
    """Settings for a test app: data in ``tmp_path``, no frontend build, env ignored."""
    values: dict[str, object] = {
        "data_dir": tmp_path / "data",
        "database_url": None,
        "jwt_secret": "test-secret-" + "x" * 40,
        "frontend_dir": tmp_path / "no-frontend",
    }
    values.update(overrides)
    return Settings(**values)  # type: ignore[arg-type]


@dataclass
class Api:
    """A test client and the bearer headers of admin, two engineers and an operator."""

    client: TestClient
    app: FastAPI
    admin: dict[str, str]
    eng: dict[str, str]
    eng2: dict[str, str]
    operator: dict[str, str]
    ids: dict[str, int]


def login(client: TestClient, name: str, password: str = PASSWORD) -> dict[str, str]:
    answer = client.post("/api/auth/login", json={"name": name, "password": password})
    assert answer.status_code == 200, answer.text
    return {"Authorization": f"Bearer {answer.json()['access_token']}"}


@pytest.fixture
def api(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Api]:
    for var in ("THROTTLELAB_DATABASE_URL", "THROTTLELAB_JWT_SECRET", "THROTTLELAB_DATA_DIR"):
        monkeypatch.delenv(var, raising=False)
    app = create_app(make_settings(tmp_path))
    store = app.state.ctx.store
    ids: dict[str, int] = {}
    with store.transaction() as session:
        for name, role in (
            ("ada", "admin"),
            ("eve", "engineer"),
            ("emil", "engineer"),
            ("olga", "operator"),
        ):
            ids[name] = users.create_user(session, SYSTEM, name, role, PASSWORD).id
    with TestClient(app) as client:
        yield Api(
            client=client,
            app=app,
            admin=login(client, "ada"),
            eng=login(client, "eve"),
            eng2=login(client, "emil"),
            operator=login(client, "olga"),
            ids=ids,
        )


def register_unit(api: Api, serial: str = "ETB-0001", **settings: object) -> int:
    body = {"serial": serial, "connection_settings": settings or {"address": "nominal"}}
    answer = api.client.post("/api/units", json=body, headers=api.eng)
    assert answer.status_code == 201, answer.text
    unit_id: int = answer.json()["id"]
    return unit_id


def field_named(answer: object, name: str) -> bool:
    """Whether a 4xx body names the field ``name`` (FastAPI's loc list or our ``field``)."""
    body = answer.json()  # type: ignore[attr-defined]
    if isinstance(body.get("detail"), list):
        return any(name in [str(p) for p in item.get("loc", [])] for item in body["detail"])
    return body.get("field") == name or name in str(body.get("detail"))
