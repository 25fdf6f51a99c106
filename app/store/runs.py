"""Experiment-run services: the job records the runtime and the job runner drive.

Life cycle: queued → running → done | failed; queued or running → cancelled. At most one
queued-or-running run per unit (a unique partial index makes this atomic); a second one is
a Conflict naming the active run. A ``concurrent`` run (one that only reads the unit, like
a recording) runs beside it instead, at most one of its kind per unit (a second index).
``result`` is a content fragment (SPEC §7 sections) that
:func:`app.store.paramsets.create_from_run` lays over the unit's approved set.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.store import audit
from app.store.content import validate_content
from app.store.errors import Conflict, InvalidTransition, NotFound, ValidationError
from app.store.models import ACTIVE_RUN_STATUSES, RUN_STATUSES, ExperimentRun
from app.store.permissions import Actor, require
from app.store.types import utc_now
from app.store.units import get_unit

_NEXT = {
    "queued": ("running", "cancelled", "failed"),
    "running": ("done", "failed", "cancelled"),
}


def _json_object(value: Any, field: str) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ValidationError(field, "must be an object")
    return dict(value)


def active_run(
    session: Session, unit_id: int, *, kind: str | None = None, concurrent: bool = False
) -> ExperimentRun | None:
    """The unit's queued or running run a new run would clash with, if any.

    For an exclusive run (the default) that is the unit's active exclusive run; for a
    ``concurrent`` one (it runs beside the others) the unit's active concurrent run of the
    same ``kind``.
    """
    query = select(ExperimentRun).where(
        ExperimentRun.unit_id == unit_id,
        ExperimentRun.status.in_(ACTIVE_RUN_STATUSES),
        ExperimentRun.concurrent.is_(concurrent),
    )
    if concurrent:
        query = query.where(ExperimentRun.kind == kind)
    return session.scalars(query).first()


def create_run(
    session: Session,
    actor: Actor,
    unit_id: int,
    kind: str,
    inputs: dict[str, Any] | None = None,
    *,
    concurrent: bool = False,
) -> ExperimentRun:
    """Queue a run (operator or higher); Conflict if it clashes with an active run.

    An exclusive run clashes with the unit's active exclusive run; a ``concurrent`` one
    (it only reads the unit, e.g. a recording) runs beside those and clashes only with an
    active concurrent run of its own kind.
    """
    require(actor, "run.create")
    get_unit(session, unit_id)
    if not isinstance(kind, str) or not 1 <= len(kind) <= 64:
        raise ValidationError("kind", f"must be 1-64 characters, got {kind!r}")
    busy = active_run(session, unit_id, kind=kind, concurrent=concurrent)
    if busy is not None:
        raise Conflict(f"unit {unit_id} already has run {busy.id} ({busy.kind}) {busy.status}")
    run = ExperimentRun(
        unit_id=unit_id,
        kind=kind,
        concurrent=concurrent,
        inputs=_json_object(inputs, "inputs"),
        status="queued",
        progress_percent=0.0,
        created_by_id=actor.user_id,
    )
    session.add(run)
    session.flush()
    audit.record(
        session, actor, "run.create", unit_id=unit_id, details={"run_id": run.id, "kind": kind}
    )
    return run


def get_run(session: Session, run_id: int) -> ExperimentRun:
    """The run with id ``run_id`` (NotFound otherwise)."""
    run = session.get(ExperimentRun, run_id)
    if run is None:
        raise NotFound(f"run {run_id} not found")
    return run


def list_runs(
    session: Session, *, unit_id: int | None = None, status: str | None = None
) -> Sequence[ExperimentRun]:
    """Runs, newest first, optionally of one unit and/or one status."""
    query = select(ExperimentRun).order_by(ExperimentRun.id.desc())
    if unit_id is not None:
        query = query.where(ExperimentRun.unit_id == unit_id)
    if status is not None:
        if status not in RUN_STATUSES:
            raise ValidationError("status", f"must be one of {RUN_STATUSES}")
        query = query.where(ExperimentRun.status == status)
    return session.scalars(query).all()


def _move(run: ExperimentRun, status: str) -> None:
    if status not in _NEXT.get(run.status, ()):
        raise InvalidTransition(f"run {run.id} is {run.status}; cannot become {status}")
    run.status = status


def start_run(session: Session, run_id: int) -> ExperimentRun:
    """queued → running (called by the job runner)."""
    run = get_run(session, run_id)
    _move(run, "running")
    run.started_at = utc_now()
    session.flush()
    return run


def set_progress(session: Session, run_id: int, progress_percent: float) -> ExperimentRun:
    """Record progress (0…100 %) of a running run; not audited (it changes often)."""
    if (
        not isinstance(progress_percent, int | float)
        or not math.isfinite(progress_percent)
        or not 0 <= progress_percent <= 100
    ):
        raise ValidationError("progress_percent", f"must be in [0, 100], got {progress_percent!r}")
    run = get_run(session, run_id)
    if run.status != "running":
        raise InvalidTransition(f"run {run.id} is {run.status}; progress needs running")
    run.progress_percent = float(progress_percent)
    session.flush()
    return run


def finish_run(
    session: Session,
    actor: Actor,
    run_id: int,
    *,
    metrics: dict[str, Any] | None = None,
    result: dict[str, Any] | None = None,
    trace_path: str | None = None,
) -> ExperimentRun:
    """running → done with metrics, an optional content fragment ``result`` and trace."""
    run = get_run(session, run_id)
    fragment = _json_object(result, "result") if result is not None else None
    if fragment is not None:
        validate_content(fragment, complete=False)
    _move(run, "done")
    run.metrics = _json_object(metrics, "metrics")
    run.result = fragment
    run.trace_path = trace_path
    run.progress_percent = 100.0
    run.finished_at = utc_now()
    session.flush()
    audit.record(session, actor, "run.done", unit_id=run.unit_id, details={"run_id": run.id})
    return run


def fail_run(session: Session, actor: Actor, run_id: int, error: str) -> ExperimentRun:
    """queued/running → failed with an error message."""
    run = get_run(session, run_id)
    _move(run, "failed")
    run.error = str(error)
    run.finished_at = utc_now()
    session.flush()
    audit.record(
        session,
        actor,
        "run.failed",
        unit_id=run.unit_id,
        reason=run.error,
        details={"run_id": run.id},
    )
    return run


def cancel_run(session: Session, actor: Actor, run_id: int, reason: str = "") -> ExperimentRun:
    """queued/running → cancelled (operator or higher)."""
    require(actor, "run.cancel")
    run = get_run(session, run_id)
    _move(run, "cancelled")
    run.finished_at = utc_now()
    session.flush()
    audit.record(
        session,
        actor,
        "run.cancel",
        unit_id=run.unit_id,
        reason=reason or None,
        details={"run_id": run.id},
    )
    return run
