"""Opening the store: engine, SQLite pragmas, migrations, sessions and transactions.

``open_store(url)`` creates the engine, applies ``alembic upgrade head`` programmatically
and returns a :class:`Store`. Services take a :class:`~sqlalchemy.orm.Session`; a request
that changes data runs them inside ``with store.transaction() as session:`` (commit on
success, rollback on error); read-only requests may use ``with store.session() as s:``.

SQLite: every connection gets ``journal_mode=WAL``, ``synchronous=FULL``,
``foreign_keys=ON`` and a busy timeout, and write transactions start with
``BEGIN IMMEDIATE``, so concurrent writers queue instead of failing on a stale snapshot.
PostgreSQL: ``postgresql+psycopg://user@host:port/db``; writers serialise on row locks.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from alembic import command
from alembic.config import Config
from sqlalchemy import Engine, create_engine, event, text
from sqlalchemy.exc import DBAPIError, IntegrityError, OperationalError
from sqlalchemy.orm import Session, sessionmaker
from sqlalchemy.orm.exc import StaleDataError

from app.store.errors import Conflict

MIGRATIONS_DIR = Path(__file__).resolve().parent / "migrations"
DATABASE_FILE = "throttlelab.db"
SQLITE_BUSY_TIMEOUT_MS = 15000
_IMMEDIATE = "throttlelab_immediate"
_MIGRATION_LOCK_KEY = 7_301_113  # pg_advisory lock id for concurrent start-ups


def sqlite_url(data_dir: str | os.PathLike[str]) -> str:
    """The default database: an SQLite file in ``data_dir`` (created if missing)."""
    path = Path(data_dir).expanduser().resolve()
    path.mkdir(parents=True, exist_ok=True)
    return f"sqlite:///{path / DATABASE_FILE}"


def database_url(data_dir: str | os.PathLike[str] | None = None) -> str:
    """``THROTTLELAB_DATABASE_URL`` if set, else the SQLite file in the data directory.

    The data directory is ``data_dir``, else ``THROTTLELAB_DATA_DIR``, else ``./data``.
    """
    url = os.environ.get("THROTTLELAB_DATABASE_URL")
    if url:
        return url
    return sqlite_url(data_dir or os.environ.get("THROTTLELAB_DATA_DIR") or "data")


def _configure_sqlite(engine: Engine) -> None:
    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_connection: Any, _record: Any) -> None:
        # Take transaction control from the sqlite3 module so BEGIN is ours to emit.
        dbapi_connection.isolation_level = None
        cursor = dbapi_connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA synchronous=FULL")
        cursor.execute("PRAGMA foreign_keys=ON")
        cursor.execute(f"PRAGMA busy_timeout={SQLITE_BUSY_TIMEOUT_MS}")
        cursor.close()

    @event.listens_for(engine, "begin")
    def _on_begin(connection: Any) -> None:
        immediate = connection.get_execution_options().get(_IMMEDIATE, False)
        connection.exec_driver_sql("BEGIN IMMEDIATE" if immediate else "BEGIN")


def make_engine(url: str, **kwargs: Any) -> Engine:
    """An engine for ``url`` with ThrottleLab's connection settings (see module doc)."""
    if url.startswith("sqlite"):
        if ":memory:" in url or url.rstrip("/") in ("sqlite:", "sqlite+pysqlite:"):
            raise ValueError(f"database url {url!r}: use an SQLite file, not memory")
        kwargs.setdefault("connect_args", {"timeout": SQLITE_BUSY_TIMEOUT_MS / 1000})
        engine = create_engine(url, **kwargs)
        _configure_sqlite(engine)
        return engine
    if url.startswith("postgresql"):
        kwargs.setdefault("pool_pre_ping", True)
        return create_engine(url, **kwargs)
    raise ValueError(f"database url {url!r}: expected sqlite:/// or postgresql+psycopg://")


def upgrade(engine: Engine, revision: str = "head") -> None:
    """Apply the Alembic migrations up to ``revision`` on ``engine``."""
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS_DIR))
    with engine.begin() as connection:
        if connection.dialect.name == "postgresql":
            connection.execute(text("SELECT pg_advisory_xact_lock(:k)"), {"k": _MIGRATION_LOCK_KEY})
        config.attributes["connection"] = connection
        command.upgrade(config, revision)


def current_revision(engine: Engine) -> str | None:
    """The Alembic revision the database is at (``None`` when never migrated)."""
    from alembic.runtime.migration import MigrationContext

    with engine.connect() as connection:
        return MigrationContext.configure(connection).get_current_revision()


class Store:
    """The opened database: an engine and its session factories."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self._sessions = sessionmaker(bind=engine, expire_on_commit=False)
        self._writer = engine.execution_options(**{_IMMEDIATE: True})
        self._write_sessions = sessionmaker(bind=self._writer, expire_on_commit=False)

    @property
    def dialect(self) -> str:
        """``"sqlite"`` or ``"postgresql"``."""
        return self.engine.dialect.name

    def session(self) -> Session:
        """A session for reading (use as a context manager; it does not commit)."""
        return self._sessions()

    @contextmanager
    def transaction(self) -> Iterator[Session]:
        """A session in one write transaction: commit on success, rollback on error.

        Database-level collisions (a unique index, a lost optimistic-concurrency race,
        SQLite busy past its timeout) surface as :class:`~app.store.errors.Conflict`.
        """
        session = self._write_sessions()
        try:
            yield session
            session.commit()
        except StaleDataError as exc:
            session.rollback()
            raise Conflict(f"concurrent change, retry with a fresh copy: {exc}") from exc
        except IntegrityError as exc:
            session.rollback()
            raise Conflict(f"conflicts with stored data: {exc.orig}") from exc
        except OperationalError as exc:
            session.rollback()
            if "locked" in str(exc.orig) or "busy" in str(exc.orig):
                raise Conflict(f"database busy, retry: {exc.orig}") from exc
            raise
        except BaseException:
            session.rollback()
            raise
        finally:
            session.close()

    def dispose(self) -> None:
        """Close every pooled connection."""
        self.engine.dispose()


def open_store(url: str | None = None, *, migrate: bool = True, **engine_kwargs: Any) -> Store:
    """Open (and by default migrate to ``head``) the database at ``url``.

    ``url`` defaults to :func:`database_url` (``THROTTLELAB_DATABASE_URL`` or the SQLite file
    in the data directory).
    """
    engine = make_engine(url or database_url(), **engine_kwargs)
    if migrate:
        upgrade(engine)
    return Store(engine)


def is_trigger_rejection(exc: DBAPIError) -> bool:
    """Whether a database error is one of the store's immutability triggers firing."""
    message = str(exc.orig)
    return "immutable" in message or "append-only" in message or "cannot be deleted" in message
