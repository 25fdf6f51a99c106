"""Store fixtures: every store test runs on SQLite, and on PostgreSQL when
``THROTTLELAB_TEST_POSTGRES_URL`` is set (``scripts/postgres.sh`` prints one).

PostgreSQL: one scratch database per test session (created and dropped here, so parallel
runs do not collide); each test gets an empty ``public`` schema.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import pytest
from sqlalchemy import create_engine, text

from app.store import SYSTEM, Actor, Store, open_store, sqlite_url, units, users
from tests.scratch_pg import PG_URL, scratch_database

BACKENDS = [
    "sqlite",
    pytest.param(
        "postgresql",
        marks=pytest.mark.skipif(not PG_URL, reason="THROTTLELAB_TEST_POSTGRES_URL not set"),
    ),
]


@pytest.fixture(autouse=True)
def cheap_password_hashing(monkeypatch: pytest.MonkeyPatch) -> None:
    """Argon2 at minimal cost: the tests are about the store, not about key stretching."""
    from pwdlib import PasswordHash
    from pwdlib.hashers.argon2 import Argon2Hasher

    from app import security

    cheap = PasswordHash((Argon2Hasher(time_cost=1, memory_cost=1024, parallelism=1),))
    monkeypatch.setattr(security, "_hasher", cheap)


@pytest.fixture(scope="session")
def pg_database_url() -> Iterator[str]:
    """A scratch PostgreSQL database for this session."""
    with scratch_database("throttlelab_t") as url:
        yield url


@pytest.fixture(params=BACKENDS)
def store_url(request: pytest.FixtureRequest, tmp_path: object) -> str:
    """The URL of an empty database on the parametrised backend."""
    if request.param == "sqlite":
        return sqlite_url(tmp_path)  # type: ignore[arg-type]
    url: str = request.getfixturevalue("pg_database_url")
    engine = create_engine(url, isolation_level="AUTOCOMMIT")
    with engine.connect() as conn:
        conn.execute(text("DROP SCHEMA public CASCADE"))
        conn.execute(text("CREATE SCHEMA public"))
    engine.dispose()
    return url


@pytest.fixture
def store(store_url: str) -> Iterator[Store]:
    """A freshly migrated store."""
    opened = open_store(store_url)
    yield opened
    opened.dispose()


@dataclass(frozen=True)
class People:
    """Users of every role plus a second engineer."""

    admin: Actor
    engineer: Actor
    engineer2: Actor
    operator: Actor


def uid(actor: Actor) -> int:
    """The user id of a stored user's actor."""
    assert actor.user_id is not None
    return actor.user_id


@pytest.fixture
def people(store: Store) -> People:
    with store.transaction() as s:
        made = {
            name: Actor.of(users.create_user(s, SYSTEM, name, role, f"{name}-password"))
            for name, role in (
                ("ada", "admin"),
                ("eve", "engineer"),
                ("emil", "engineer"),
                ("olga", "operator"),
            )
        }
    return People(made["ada"], made["eve"], made["emil"], made["olga"])


@pytest.fixture
def unit_id(store: Store, people: People) -> int:
    with store.transaction() as s:
        return units.register_unit(s, people.engineer, "ETB-0001", "etb-sim", "simulated").id
