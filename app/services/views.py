"""ORM rows → API schemas (called inside the session that loaded the rows)."""

from __future__ import annotations

from app.api import schemas
from app.store.models import ApiToken, AuditEvent, ExperimentRun, ParameterSet, Unit, User


def user(row: User) -> schemas.UserOut:
    return schemas.UserOut(
        id=row.id,
        name=row.name,
        role=row.role,  # type: ignore[arg-type]
        active=row.active,
        created_at=row.created_at,
    )


def token(row: ApiToken) -> schemas.TokenOut:
    return schemas.TokenOut(
        id=row.id,
        user_id=row.user_id,
        name=row.name,
        created_at=row.created_at,
        last_used_at=row.last_used_at,
        expires_at=row.expires_at,
        revoked_at=row.revoked_at,
    )


def unit(row: Unit, approved_version: int | None = None) -> schemas.UnitOut:
    return schemas.UnitOut(
        id=row.id,
        serial=row.serial,
        type=row.unit_type,
        connection_kind=row.connection_kind,  # type: ignore[arg-type]
        connection_settings=row.connection_settings,
        created_at=row.created_at,
        approved_version=approved_version,
    )


def _name(person: User | None) -> str | None:
    return person.name if person is not None else None


def set_summary(row: ParameterSet) -> schemas.ParameterSetSummary:
    return schemas.ParameterSetSummary(
        id=row.id,
        unit_id=row.unit_id,
        version=row.version,
        status=row.status,  # type: ignore[arg-type]
        content_hash=row.content_hash,
        comment=row.comment,
        source_run_ids=list(row.source_run_ids),
        created_by=_name(row.created_by),
        created_at=row.created_at,
        proposed_by=_name(row.proposed_by),
        proposed_at=row.proposed_at,
        approved_by=_name(row.approved_by),
        approved_at=row.approved_at,
        rejected_by=_name(row.rejected_by),
        rejected_at=row.rejected_at,
        review_comment=row.review_comment,
        superseded_at=row.superseded_at,
        superseded_by_id=row.superseded_by_id,
        etag=row.etag,
    )


def parameter_set(row: ParameterSet) -> schemas.ParameterSetOut:
    return schemas.ParameterSetOut(**set_summary(row).model_dump(), content=row.content)


def audit_event(row: AuditEvent) -> schemas.AuditEventOut:
    return schemas.AuditEventOut(
        id=row.id,
        at=row.at,
        actor_name=row.actor_name,
        actor_role=row.actor_role,
        action=row.action,
        unit_id=row.unit_id,
        parameter_set_id=row.parameter_set_id,
        version=row.version,
        old_content_hash=row.old_content_hash,
        new_content_hash=row.new_content_hash,
        reason=row.reason,
        details=row.details,
        event_hash=row.event_hash,
    )


def run(row: ExperimentRun) -> schemas.RunOut:
    return schemas.RunOut(
        id=row.id,
        unit_id=row.unit_id,
        kind=row.kind,
        inputs=row.inputs,
        status=row.status,  # type: ignore[arg-type]
        progress_percent=row.progress_percent,
        metrics=row.metrics,
        result=row.result,
        has_trace=row.trace_path is not None,
        error=row.error,
        created_at=row.created_at,
        started_at=row.started_at,
        finished_at=row.finished_at,
    )
