"""The store's integrity check (used by crash and recovery tests and at start-up).

``check_integrity(session)`` verifies that every set's content hash matches its content,
that each unit has at most one approved set, that every superseded set names a newer
approved-or-superseded successor of the same unit, that the audit hash chain is unbroken,
and that the audit trail is complete: each set's life cycle (create, last content change,
propose, approve, supersede) has its event with the matching content hash.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.store.audit import chain_problems
from app.store.canonical import content_hash
from app.store.models import AuditEvent, ParameterSet


@dataclass(frozen=True)
class IntegrityReport:
    """The problems found (empty when the store is consistent)."""

    problems: tuple[str, ...]
    sets_checked: int
    events_checked: int

    @property
    def ok(self) -> bool:
        """True when no problem was found."""
        return not self.problems


def check_integrity(session: Session) -> IntegrityReport:
    """Check the whole store; see the module docstring for what is verified."""
    problems: list[str] = []
    sets = session.scalars(select(ParameterSet).order_by(ParameterSet.id)).all()
    events = session.scalars(select(AuditEvent).order_by(AuditEvent.id)).all()
    by_id = {ps.id: ps for ps in sets}
    approved_per_unit: dict[int, list[int]] = defaultdict(list)
    events_per_set: dict[int, list[AuditEvent]] = defaultdict(list)
    for event in events:
        if event.parameter_set_id is not None:
            events_per_set[event.parameter_set_id].append(event)

    for ps in sets:
        label = f"parameter set {ps.id} (unit {ps.unit_id} v{ps.version}, {ps.status})"
        if content_hash(ps.content) != ps.content_hash:
            problems.append(f"{label}: content hash does not match its content")
        if ps.status == "approved":
            approved_per_unit[ps.unit_id].append(ps.id)
        if ps.status == "superseded":
            successor = by_id.get(ps.superseded_by_id) if ps.superseded_by_id else None
            if (
                successor is None
                or successor.unit_id != ps.unit_id
                or successor.version <= ps.version
                or successor.status not in ("approved", "superseded")
            ):
                problems.append(f"{label}: has no newer approved successor")
        mine = events_per_set[ps.id]
        actions = [e.action for e in mine]
        if "parameter_set.create" not in actions:
            problems.append(f"{label}: no create event in the audit trail")
        content_events = [
            e for e in mine if e.action in ("parameter_set.create", "parameter_set.update")
        ]
        if content_events and content_events[-1].new_content_hash != ps.content_hash:
            problems.append(f"{label}: last audited content hash differs from the stored one")
        needs = []
        if ps.status in ("proposed", "approved", "superseded") or (
            ps.status == "rejected" and ps.proposed_at is not None
        ):
            needs.append("parameter_set.propose")
        if ps.status in ("approved", "superseded"):
            needs.append("parameter_set.approve")
        if ps.status == "superseded":
            needs.append("parameter_set.supersede")
        if ps.status == "rejected":
            needs.append("parameter_set.reject" if ps.proposed_at else "parameter_set.discard")
        for action in needs:
            hits = [e for e in mine if e.action == action]
            if not hits:
                problems.append(f"{label}: no {action} event in the audit trail")
            elif action == "parameter_set.approve" and hits[-1].new_content_hash != ps.content_hash:
                problems.append(f"{label}: approval event names another content hash")

    for unit_id, ids in approved_per_unit.items():
        if len(ids) > 1:
            problems.append(f"unit {unit_id}: {len(ids)} approved sets {ids}")
    problems.extend(chain_problems(session))
    return IntegrityReport(
        problems=tuple(problems), sets_checked=len(sets), events_checked=len(events)
    )
