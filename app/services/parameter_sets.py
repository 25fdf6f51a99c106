"""Parameter sets over the API: list, get, diff, propose, review, export, history."""

from __future__ import annotations

from dataclasses import dataclass

from app import exports
from app.api import schemas
from app.services import views
from app.services.context import AppContext
from app.store import Actor, ValidationError, audit, paramsets, runs, units


@dataclass(frozen=True)
class Exported:
    """An export ready to send: body text, media type and a file name."""

    text: str
    media_type: str
    filename: str


def list_for_unit(
    ctx: AppContext, unit_id: int, status: str | None
) -> list[schemas.ParameterSetSummary]:
    """A unit's sets, oldest version first, optionally of one status."""
    with ctx.store.session() as session:
        rows = paramsets.list_sets(session, unit_id=unit_id, status=status)
        return [views.set_summary(row) for row in rows]


def get(ctx: AppContext, set_id: int) -> schemas.ParameterSetOut:
    """One set with its content."""
    with ctx.store.session() as session:
        return views.parameter_set(paramsets.get_set(session, set_id))


def approved(ctx: AppContext, unit_id: int) -> schemas.ParameterSetOut:
    """A unit's approved set (NotFound when none is approved)."""
    from app.store import NotFound

    with ctx.store.session() as session:
        units.get_unit(session, unit_id)
        row = paramsets.approved_set(session, unit_id)
        if row is None:
            raise NotFound(f"unit {unit_id} has no approved parameter set")
        return views.parameter_set(row)


def diff(ctx: AppContext, set_id: int) -> schemas.DiffOut:
    """The set's changes against its unit's approved set."""
    with ctx.store.session() as session:
        result = paramsets.diff_against_approved(session, set_id)
    return schemas.DiffOut(
        set_id=result.set_id,
        version=result.version,
        base_set_id=result.base_set_id,
        base_version=result.base_version,
        changes=[
            schemas.ChangeOut(path=c.path, kind=c.kind, old=c.old, new=c.new)  # type: ignore[arg-type]
            for c in result.changes
        ],
    )


def create(
    ctx: AppContext, actor: Actor, unit_id: int, body: schemas.ParameterSetCreateIn
) -> schemas.ParameterSetOut:
    """A new set from JSON content: proposed (default) or a draft."""
    make = paramsets.create_proposed if body.propose else paramsets.create_draft
    with ctx.store.transaction() as session:
        row = make(
            session,
            actor,
            unit_id,
            body.content,
            comment=body.comment,
            source_run_ids=body.source_run_ids,
        )
        return views.parameter_set(row)


def import_document(
    ctx: AppContext, actor: Actor, unit_id: int, body: schemas.ParameterSetImportIn
) -> schemas.ParameterSetOut:
    """Propose the content of a JSON export (hash-checked) as the unit's next version."""
    try:
        imported = exports.import_json(body.document)
    except ValueError as exc:
        raise ValidationError("document", str(exc)) from None
    source = imported.identity
    comment = body.comment or f"imported from {source.unit_serial} v{source.version}"
    with ctx.store.transaction() as session:
        row = paramsets.create_proposed(session, actor, unit_id, imported.content, comment=comment)
        return views.parameter_set(row)


def from_run(
    ctx: AppContext, actor: Actor, run_id: int, body: schemas.ProposeFromRunIn
) -> schemas.ParameterSetOut:
    """A set from a finished run's result laid over the approved content."""
    with ctx.store.transaction() as session:
        runs.get_run(session, run_id)
        row = paramsets.create_from_run(
            session, actor, run_id, comment=body.comment, propose_now=body.propose
        )
        return views.parameter_set(row)


def propose(
    ctx: AppContext, actor: Actor, set_id: int, etag: str, body: schemas.ProposeIn
) -> schemas.ParameterSetOut:
    """draft → proposed."""
    with ctx.store.transaction() as session:
        row = paramsets.propose(session, actor, set_id, expected_etag=etag, comment=body.comment)
        return views.parameter_set(row)


def review(
    ctx: AppContext, actor: Actor, set_id: int, etag: str, verdict: str, comment: str
) -> schemas.ParameterSetOut:
    """Approve or reject a proposed set (``verdict`` is ``approve`` or ``reject``)."""
    action = paramsets.approve if verdict == "approve" else paramsets.reject
    with ctx.store.transaction() as session:
        row = action(session, actor, set_id, expected_etag=etag, comment=comment)
        return views.parameter_set(row)


def export(ctx: AppContext, set_id: int, fmt: str) -> Exported:
    """The set in ``fmt`` (json, dcm or cdf)."""
    media_type, suffix = exports.FORMATS[fmt]
    writer = {"json": exports.export_json, "dcm": exports.export_dcm, "cdf": exports.export_cdf}
    with ctx.store.session() as session:
        row = paramsets.get_set(session, set_id)
        identity = exports.identity_of(row)
        text = writer[fmt](identity, row.content)
    safe_serial = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in identity.unit_serial)
    return Exported(text, media_type, f"{safe_serial}_v{identity.version}{suffix}")


def history(
    ctx: AppContext, *, unit_id: int | None = None, set_id: int | None = None, limit: int = 1000
) -> list[schemas.AuditEventOut]:
    """Audit events of a unit or a set, in order of occurrence."""
    with ctx.store.session() as session:
        if unit_id is not None:
            units.get_unit(session, unit_id)
        if set_id is not None:
            paramsets.get_set(session, set_id)
        rows = audit.list_events(session, unit_id=unit_id, parameter_set_id=set_id, limit=limit)
        return [views.audit_event(row) for row in rows]
