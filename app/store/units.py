"""Unit services: register, list, get, update connection settings."""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.store import audit
from app.store.errors import Conflict, NotFound, ValidationError
from app.store.models import CONNECTION_KINDS, Unit
from app.store.permissions import Actor, require

_SERIAL = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._:-]{0,63}$")


def _check_settings(settings: Any) -> dict[str, Any]:
    if settings is None:
        return {}
    if not isinstance(settings, dict):
        raise ValidationError("connection_settings", "must be an object")
    return dict(settings)


def register_unit(
    session: Session,
    actor: Actor,
    serial: str,
    unit_type: str,
    connection_kind: str,
    connection_settings: dict[str, Any] | None = None,
) -> Unit:
    """Register a unit (engineer or admin); a serial already registered is a Conflict."""
    require(actor, "unit.register")
    if not isinstance(serial, str) or not _SERIAL.match(serial):
        raise ValidationError("serial", f"must be 1-64 of [A-Za-z0-9._:-], got {serial!r}")
    if not isinstance(unit_type, str) or not 1 <= len(unit_type) <= 64:
        raise ValidationError("type", f"must be 1-64 characters, got {unit_type!r}")
    if connection_kind not in CONNECTION_KINDS:
        raise ValidationError("connection_kind", f"must be one of {CONNECTION_KINDS}")
    settings = _check_settings(connection_settings)
    if session.scalar(select(Unit.id).where(Unit.serial == serial)) is not None:
        raise Conflict(f"unit serial {serial!r} is already registered")
    unit = Unit(
        serial=serial,
        unit_type=unit_type,
        connection_kind=connection_kind,
        connection_settings=settings,
        created_by_id=actor.user_id,
    )
    session.add(unit)
    session.flush()
    audit.record(
        session,
        actor,
        "unit.register",
        unit_id=unit.id,
        details={"serial": serial, "type": unit_type, "connection_kind": connection_kind},
    )
    return unit


def update_connection(
    session: Session,
    actor: Actor,
    unit_id: int,
    connection_kind: str | None = None,
    connection_settings: dict[str, Any] | None = None,
) -> Unit:
    """Change how a unit is reached (admin)."""
    require(actor, "unit.update")
    unit = get_unit(session, unit_id)
    old = {"connection_kind": unit.connection_kind, "settings": unit.connection_settings}
    if connection_kind is not None:
        if connection_kind not in CONNECTION_KINDS:
            raise ValidationError("connection_kind", f"must be one of {CONNECTION_KINDS}")
        unit.connection_kind = connection_kind
    if connection_settings is not None:
        unit.connection_settings = _check_settings(connection_settings)
    session.flush()
    audit.record(
        session,
        actor,
        "unit.update",
        unit_id=unit.id,
        details={
            "old": old,
            "new": {"connection_kind": unit.connection_kind, "settings": unit.connection_settings},
        },
    )
    return unit


def get_unit(session: Session, unit_id: int) -> Unit:
    """The unit with id ``unit_id`` (NotFound otherwise)."""
    unit = session.get(Unit, unit_id)
    if unit is None:
        raise NotFound(f"unit {unit_id} not found")
    return unit


def get_unit_by_serial(session: Session, serial: str) -> Unit:
    """The unit with serial ``serial`` (NotFound otherwise)."""
    unit = session.scalars(select(Unit).where(Unit.serial == serial)).first()
    if unit is None:
        raise NotFound(f"unit serial {serial!r} not found")
    return unit


def list_units(session: Session) -> Sequence[Unit]:
    """Every registered unit, oldest first."""
    return session.scalars(select(Unit).order_by(Unit.id)).all()
