"""The audit trail: append-only, hash-chained events.

Each event stores ``prev_hash`` (the previous event's ``event_hash``, or 64 zeros for the
first) and ``event_hash`` = sha256 of the canonical JSON of its own fields and
``prev_hash``, so a deleted, edited or reordered event breaks the chain. Appends are
serialised (SQLite: the write transaction is ``BEGIN IMMEDIATE``; PostgreSQL: a
transaction-scoped advisory lock), so the chain never forks.
"""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime
from typing import Any

from sqlalchemy import select, text
from sqlalchemy.orm import Session

from app.store.canonical import canonical_json, sha256_hex
from app.store.models import AuditEvent
from app.store.permissions import Actor
from app.store.types import utc_now

GENESIS_HASH = "0" * 64
_AUDIT_LOCK_KEY = 7_301_114


def event_digest(event: AuditEvent) -> str:
    """The hash an event must carry, from its fields and ``prev_hash``."""
    at: datetime = event.at
    payload = {
        "at": at.isoformat(),
        "actor_id": event.actor_id,
        "actor_name": event.actor_name,
        "actor_role": event.actor_role,
        "action": event.action,
        "unit_id": event.unit_id,
        "parameter_set_id": event.parameter_set_id,
        "version": event.version,
        "old_content_hash": event.old_content_hash,
        "new_content_hash": event.new_content_hash,
        "reason": event.reason,
        "details": event.details,
        "prev_hash": event.prev_hash,
    }
    return sha256_hex(canonical_json(payload))


def record(
    session: Session,
    actor: Actor,
    action: str,
    *,
    unit_id: int | None = None,
    parameter_set_id: int | None = None,
    version: int | None = None,
    old_content_hash: str | None = None,
    new_content_hash: str | None = None,
    reason: str | None = None,
    details: dict[str, Any] | None = None,
) -> AuditEvent:
    """Append one audit event in the session's transaction (flushed, not committed)."""
    if session.get_bind().dialect.name == "postgresql":
        session.execute(text("SELECT pg_advisory_xact_lock(:k)"), {"k": _AUDIT_LOCK_KEY})
    session.flush()
    last = session.scalars(
        select(AuditEvent.event_hash).order_by(AuditEvent.id.desc()).limit(1)
    ).first()
    event = AuditEvent(
        at=utc_now(),
        actor_id=actor.user_id,
        actor_name=actor.name,
        actor_role=actor.role,
        action=action,
        unit_id=unit_id,
        parameter_set_id=parameter_set_id,
        version=version,
        old_content_hash=old_content_hash,
        new_content_hash=new_content_hash,
        reason=reason,
        details=dict(details or {}),
        prev_hash=last or GENESIS_HASH,
    )
    event.event_hash = event_digest(event)
    session.add(event)
    session.flush()
    return event


def list_events(
    session: Session,
    *,
    unit_id: int | None = None,
    parameter_set_id: int | None = None,
    action: str | None = None,
    limit: int = 1000,
) -> Sequence[AuditEvent]:
    """Audit events in order of occurrence, optionally filtered."""
    query = select(AuditEvent).order_by(AuditEvent.id)
    if unit_id is not None:
        query = query.where(AuditEvent.unit_id == unit_id)
    if parameter_set_id is not None:
        query = query.where(AuditEvent.parameter_set_id == parameter_set_id)
    if action is not None:
        query = query.where(AuditEvent.action == action)
    return session.scalars(query.limit(limit)).all()


def chain_problems(session: Session) -> list[str]:
    """Every break in the hash chain (empty when the chain is intact)."""
    problems: list[str] = []
    expected_prev = GENESIS_HASH
    for event in session.scalars(select(AuditEvent).order_by(AuditEvent.id)):
        if event.prev_hash != expected_prev:
            problems.append(f"audit event {event.id}: prev_hash does not match event before it")
        if event.event_hash != event_digest(event):
            problems.append(f"audit event {event.id}: event_hash does not match its fields")
        expected_prev = event.event_hash
    return problems
