"""SIGKILL at random moments while approving: integrity holds, no acknowledged approval lost."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.store import sqlite_url
from tests.reliability.durability import kill_serve, kill_store_worker

pytestmark = pytest.mark.slow


def _assert_clean(tally) -> None:  # type: ignore[no-untyped-def]
    print(
        f"\n{tally.kills} kills, {tally.acknowledged} acknowledged approvals, "
        f"{tally.lost} lost, {tally.integrity_failures} integrity failures"
    )
    assert tally.integrity_failures == 0, tally.problems
    assert tally.lost == 0, tally.problems
    assert tally.acknowledged > tally.kills // 4  # the kills did hit a busy writer


def test_100_kills_on_sqlite(tmp_path: Path) -> None:
    tally = kill_store_worker(sqlite_url(tmp_path / "db"), tmp_path, 100)
    assert tally.kills == 100
    _assert_clean(tally)


def test_20_kills_on_postgresql(tmp_path: Path, pg_url: str) -> None:
    tally = kill_store_worker(pg_url, tmp_path, 20, seed=3)
    assert tally.kills == 20
    _assert_clean(tally)


def test_kills_of_the_real_serve_process(tmp_path: Path) -> None:
    tally = kill_serve(tmp_path / "data", 3)
    assert tally.kills == 3
    _assert_clean(tally)
