"""The parameter store: units, parameter sets, runs, users, tokens, audit trail.

Open it with :func:`open_store` (migrates to head), then call the services in
:mod:`~app.store.units`, :mod:`~app.store.paramsets`, :mod:`~app.store.runs`,
:mod:`~app.store.users` and :mod:`~app.store.audit` with a session::

    store = open_store("sqlite:///data/throttlelab.db")
    with store.transaction() as session:
        unit = units.register_unit(session, actor, "ETB-0001", "bosch-dv-e5", "simulated")

Services raise the typed errors of :mod:`app.store.errors` (each with ``http_status``).
"""

from app.store import audit, paramsets, runs, units, users
from app.store.canonical import canonical_json, content_hash
from app.store.engine import Store, database_url, make_engine, open_store, sqlite_url, upgrade
from app.store.errors import (
    Conflict,
    InvalidTransition,
    NotFound,
    PermissionDenied,
    PreconditionFailed,
    StoreError,
    Unauthenticated,
    ValidationError,
)
from app.store.integrity import IntegrityReport, check_integrity
from app.store.models import ApiToken, AuditEvent, ExperimentRun, ParameterSet, Unit, User
from app.store.permissions import SYSTEM, Actor

__all__ = [
    "SYSTEM",
    "Actor",
    "ApiToken",
    "AuditEvent",
    "Conflict",
    "ExperimentRun",
    "IntegrityReport",
    "InvalidTransition",
    "NotFound",
    "ParameterSet",
    "PermissionDenied",
    "PreconditionFailed",
    "Store",
    "StoreError",
    "Unauthenticated",
    "Unit",
    "User",
    "ValidationError",
    "audit",
    "canonical_json",
    "check_integrity",
    "content_hash",
    "database_url",
    "make_engine",
    "open_store",
    "paramsets",
    "runs",
    "sqlite_url",
    "units",
    "upgrade",
    "users",
]
