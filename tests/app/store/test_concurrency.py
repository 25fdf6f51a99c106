"""Optimistic concurrency under real parallel transactions (threads, own connections)."""

from __future__ import annotations

import threading
from collections.abc import Callable
from functools import partial

from app.store import (
    Actor,
    Conflict,
    PreconditionFailed,
    Store,
    check_integrity,
    paramsets,
)
from tests.app.store.conftest import People
from tests.app.store.sample import sample_content


def _race(store: Store, jobs: list[Callable[[], object]]) -> list[object]:
    """Run the jobs at once, each in its own write transaction; their results or errors."""
    barrier = threading.Barrier(len(jobs))
    outcomes: list[object] = [None] * len(jobs)

    def worker(i: int) -> None:
        barrier.wait()
        try:
            outcomes[i] = jobs[i]()
        except Exception as exc:
            outcomes[i] = exc

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(len(jobs))]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=60)
    return outcomes


def _approve(store: Store, actor: Actor, set_id: int, etag: str) -> str:
    with store.transaction() as s:
        return paramsets.approve(s, actor, set_id, expected_etag=etag, comment=actor.name).status


def test_two_approvals_of_one_set_exactly_one_wins(
    store: Store, people: People, unit_id: int
) -> None:
    for _ in range(4):
        with store.transaction() as s:
            ps = paramsets.create_proposed(s, people.engineer, unit_id, sample_content())
            set_id, etag = ps.id, ps.etag
        outcomes = _race(
            store,
            [
                partial(_approve, store, people.engineer2, set_id, etag),
                partial(_approve, store, people.admin, set_id, etag),
            ],
        )
        wins = [o for o in outcomes if o == "approved"]
        losses = [o for o in outcomes if isinstance(o, Conflict | PreconditionFailed)]
        assert len(wins) == 1 and len(losses) == 1, outcomes
        with store.session() as s:
            ps = paramsets.get_set(s, set_id)
            assert ps.status == "approved"
            assert ps.review_comment in ("emil", "ada")
    with store.session() as s:
        statuses = [p.status for p in paramsets.list_sets(s, unit_id=unit_id)]
        assert statuses == ["superseded"] * 3 + ["approved"]
        report = check_integrity(s)
        assert report.ok, report.problems


def test_approving_two_sets_of_one_unit_at_once_leaves_one_approved(
    store: Store, people: People, unit_id: int
) -> None:
    with store.transaction() as s:
        a = paramsets.create_proposed(s, people.engineer, unit_id, sample_content())
        b = paramsets.create_proposed(s, people.engineer, unit_id, sample_content())
        ids = (a.id, a.etag, b.id, b.etag)
    outcomes = _race(
        store,
        [
            lambda: _approve(store, people.engineer2, ids[0], ids[1]),
            lambda: _approve(store, people.admin, ids[2], ids[3]),
        ],
    )
    assert all(o == "approved" or isinstance(o, Conflict) for o in outcomes), outcomes
    with store.session() as s:
        sets = paramsets.list_sets(s, unit_id=unit_id)
        assert sorted(p.status for p in sets) in (
            ["approved", "superseded"],  # both went through, one after the other
            ["approved", "proposed"],  # one lost a write race and may retry
        )
        report = check_integrity(s)
        assert report.ok, report.problems


def test_concurrent_drafts_get_distinct_versions(
    store: Store, people: People, unit_id: int
) -> None:
    def create() -> int:
        with store.transaction() as s:
            return paramsets.create_draft(s, people.engineer, unit_id, {}).version

    outcomes = _race(store, [create] * 4)
    assert sorted(outcomes) == [1, 2, 3, 4]  # type: ignore[type-var]
