"""Fixtures of the reliability suite: a scratch PostgreSQL database when one is configured."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.scratch_pg import PG_URL, scratch_database


@pytest.fixture
def pg_url() -> Iterator[str]:
    """A fresh PostgreSQL database (skips when THROTTLELAB_TEST_POSTGRES_URL is not set)."""
    if not PG_URL:
        pytest.skip("THROTTLELAB_TEST_POSTGRES_URL not set")
    with scratch_database("throttlelab_rel") as url:
        yield url


# the API fixtures (an app on a fresh SQLite store, users of every role)
from tests.app.api.conftest import api, cheap_password_hashing  # noqa: E402, F401
