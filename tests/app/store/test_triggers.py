"""The database itself refuses to change approved sets or audit events (raw SQL)."""

from __future__ import annotations

import pytest
from sqlalchemy import text
from sqlalchemy.exc import DBAPIError

from app.store import Store, check_integrity, paramsets
from app.store.engine import is_trigger_rejection
from tests.app.store.conftest import People
from tests.app.store.sample import sample_content


def _approved_and_draft(store: Store, people: People, unit_id: int) -> tuple[int, int]:
    with store.transaction() as s:
        ps = paramsets.create_proposed(s, people.engineer, unit_id, sample_content())
        paramsets.approve(s, people.engineer2, ps.id, expected_etag=ps.etag, comment="ok")
        draft = paramsets.create_draft(s, people.engineer, unit_id, {"dead_zone": {}})
        return ps.id, draft.id


def _raw(store: Store, sql: str, **params: object) -> None:
    with store.engine.begin() as conn:
        conn.execute(text(sql), params)


@pytest.mark.parametrize(
    "sql",
    [
        "UPDATE parameter_set SET content = '{}' WHERE id = :id",
        "UPDATE parameter_set SET content_hash = 'x' WHERE id = :id",
        "UPDATE parameter_set SET status = 'draft' WHERE id = :id",
        "UPDATE parameter_set SET status = 'rejected' WHERE id = :id",
        "UPDATE parameter_set SET version = 7 WHERE id = :id",
        "DELETE FROM parameter_set WHERE id = :id",
    ],
)
def test_raw_sql_cannot_touch_an_approved_set(
    store: Store, people: People, unit_id: int, sql: str
) -> None:
    approved_id, _ = _approved_and_draft(store, people, unit_id)
    with pytest.raises(DBAPIError) as info:
        _raw(store, sql, id=approved_id)
    assert is_trigger_rejection(info.value)
    with store.session() as s:
        ps = paramsets.get_set(s, approved_id)
        assert (ps.status, ps.version, ps.content) == ("approved", 1, sample_content())
        assert check_integrity(s).ok


def test_superseded_sets_are_frozen_too(store: Store, people: People, unit_id: int) -> None:
    approved_id, _ = _approved_and_draft(store, people, unit_id)
    # approved → superseded is the one allowed transition, even by SQL...
    _raw(store, "UPDATE parameter_set SET status = 'superseded' WHERE id = :id", id=approved_id)
    # ...and after it, nothing moves: not back to approved, not its content, not a delete.
    for sql in (
        "UPDATE parameter_set SET status = 'approved' WHERE id = :id",
        "UPDATE parameter_set SET content = '{}' WHERE id = :id",
        "DELETE FROM parameter_set WHERE id = :id",
    ):
        with pytest.raises(DBAPIError) as info:
            _raw(store, sql, id=approved_id)
        assert is_trigger_rejection(info.value), sql


def test_drafts_stay_editable_and_integrity_catches_a_bad_hash(
    store: Store, people: People, unit_id: int
) -> None:
    _, draft_id = _approved_and_draft(store, people, unit_id)
    _raw(
        store,
        'UPDATE parameter_set SET content = \'{"dead_zone": {"b_u_v": 9}}\' WHERE id = :id',
        id=draft_id,
    )
    with store.session() as s:
        report = check_integrity(s)
    assert not report.ok
    assert any(f"parameter set {draft_id}" in p and "hash" in p for p in report.problems)


@pytest.mark.parametrize(
    "sql",
    [
        "UPDATE audit_event SET reason = 'nothing happened'",
        "DELETE FROM audit_event",
    ],
)
def test_audit_events_are_append_only(store: Store, people: People, unit_id: int, sql: str) -> None:
    _approved_and_draft(store, people, unit_id)
    with pytest.raises(DBAPIError) as info:
        _raw(store, sql)
    assert is_trigger_rejection(info.value)
    with store.session() as s:
        assert check_integrity(s).ok


def test_integrity_check_sees_a_broken_audit_chain(
    store: Store, people: People, unit_id: int
) -> None:
    _approved_and_draft(store, people, unit_id)
    # Someone with DDL rights drops the guard and edits history: the hash chain shows it.
    if store.dialect == "sqlite":
        _raw(store, "DROP TRIGGER audit_event_no_update")
    else:
        _raw(store, "DROP TRIGGER audit_event_append_only ON audit_event")
    _raw(store, "UPDATE audit_event SET reason = 'edited' WHERE action = 'parameter_set.approve'")
    with store.session() as s:
        report = check_integrity(s)
    assert any("event_hash does not match" in p for p in report.problems)
