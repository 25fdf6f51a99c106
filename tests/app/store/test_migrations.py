"""Migrations from an empty database, idempotent re-open, models == migrated schema."""

from __future__ import annotations

from alembic.autogenerate import compare_metadata
from alembic.config import Config
from alembic.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import inspect, text

from app.store import open_store
from app.store.engine import MIGRATIONS_DIR, current_revision, make_engine
from app.store.models import Base

TABLES = {"app_user", "api_token", "unit", "parameter_set", "experiment_run", "audit_event"}


def _head() -> str:
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS_DIR))
    head = ScriptDirectory.from_config(config).get_current_head()
    assert head is not None
    return head


def test_empty_database_is_migrated_to_head(store_url: str) -> None:
    engine = make_engine(store_url)
    assert current_revision(engine) is None
    assert not TABLES & set(inspect(engine).get_table_names())
    store = open_store(store_url)
    assert current_revision(store.engine) == _head()
    assert TABLES <= set(inspect(store.engine).get_table_names())
    store.dispose()
    again = open_store(store_url)  # re-opening an up-to-date database changes nothing
    assert current_revision(again.engine) == _head()
    again.dispose()
    engine.dispose()


def test_models_match_the_migrated_schema(store_url: str) -> None:
    store = open_store(store_url)
    with store.engine.connect() as conn:
        diffs = compare_metadata(MigrationContext.configure(conn), Base.metadata)
    store.dispose()
    assert diffs == []


def test_sqlite_connections_use_wal_full_sync_and_foreign_keys(tmp_path: object) -> None:
    from app.store import sqlite_url

    store = open_store(sqlite_url(tmp_path))  # type: ignore[arg-type]
    with store.engine.connect() as conn:
        assert conn.execute(text("PRAGMA journal_mode")).scalar() == "wal"
        assert conn.execute(text("PRAGMA synchronous")).scalar() == 2  # FULL
        assert conn.execute(text("PRAGMA foreign_keys")).scalar() == 1
    store.dispose()
