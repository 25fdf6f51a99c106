"""A scratch PostgreSQL database for tests, created and dropped around its use.

``THROTTLELAB_TEST_POSTGRES_URL`` (``scripts/postgres.sh`` prints one) names the server;
each scratch database has a unique name, so parallel runs do not collide.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from contextlib import contextmanager

from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url

PG_URL = os.environ.get("THROTTLELAB_TEST_POSTGRES_URL")


@contextmanager
def scratch_database(prefix: str) -> Iterator[str]:
    """Yield the URL of a new, empty database on the test server; drop it afterwards."""
    assert PG_URL, "THROTTLELAB_TEST_POSTGRES_URL not set"
    admin = create_engine(PG_URL, isolation_level="AUTOCOMMIT")
    name = f"{prefix}_{os.getpid()}_{uuid.uuid4().hex[:8]}"
    with admin.connect() as conn:
        conn.execute(text(f'CREATE DATABASE "{name}"'))
    try:
        yield make_url(PG_URL).set(database=name).render_as_string(hide_password=False)
    finally:
        with admin.connect() as conn:
            conn.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
        admin.dispose()
