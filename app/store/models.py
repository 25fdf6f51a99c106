"""SQLAlchemy 2 models of the store (typed ``Mapped[]`` style).

The schema itself is created by the Alembic migrations in ``app/store/migrations``; a test
checks that these models and the migrated database agree. Status and kind columns are
strings with CHECK constraints (portable, and migrations stay simple).
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import (
    Boolean,
    CheckConstraint,
    Float,
    ForeignKey,
    Index,
    Integer,
    String,
    Text,
    UniqueConstraint,
    false,
    text,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship

from app.store.types import JsonType, UtcDateTime, utc_now

CONNECTION_KINDS = ("simulated", "can", "simulated-can")
SET_STATUSES = ("draft", "proposed", "approved", "rejected", "superseded")
RUN_STATUSES = ("queued", "running", "done", "failed", "cancelled")
ACTIVE_RUN_STATUSES = ("queued", "running")
_ACTIVE = "status IN ('queued', 'running')"
ROLES = ("operator", "engineer", "admin")


def _in(column: str, values: tuple[str, ...]) -> str:
    return f"{column} IN ({', '.join(repr(v) for v in values)})"


class Base(DeclarativeBase):
    """Declarative base of every ThrottleLab table."""


class User(Base):
    """A person or automation account; ``role`` is operator, engineer or admin."""

    __tablename__ = "app_user"
    __table_args__ = (CheckConstraint(_in("role", ROLES), name="ck_app_user_role"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(64), unique=True)
    role: Mapped[str] = mapped_column(String(16))
    password_hash: Mapped[str] = mapped_column(String(256))
    active: Mapped[bool] = mapped_column(Boolean, default=True)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
    #: in every JWT issued to the user; raised by a password, role or active-flag change,
    #: which so revokes the tokens issued before it
    token_version: Mapped[int] = mapped_column(Integer, default=0, server_default="0")


class ApiToken(Base):
    """A long-lived token for automation; only its sha256 is stored."""

    __tablename__ = "api_token"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    user_id: Mapped[int] = mapped_column(ForeignKey("app_user.id", ondelete="CASCADE"), index=True)
    name: Mapped[str] = mapped_column(String(64))
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
    last_used_at: Mapped[datetime | None] = mapped_column(UtcDateTime, nullable=True)
    expires_at: Mapped[datetime | None] = mapped_column(UtcDateTime, nullable=True)
    revoked_at: Mapped[datetime | None] = mapped_column(UtcDateTime, nullable=True)

    user: Mapped[User] = relationship()


class Unit(Base):
    """A throttle unit on the bench: serial, type and how to reach it."""

    __tablename__ = "unit"
    __table_args__ = (
        CheckConstraint(_in("connection_kind", CONNECTION_KINDS), name="ck_unit_connection_kind"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    serial: Mapped[str] = mapped_column(String(64), unique=True)
    unit_type: Mapped[str] = mapped_column("type", String(64))
    connection_kind: Mapped[str] = mapped_column(String(16))
    connection_settings: Mapped[dict[str, Any]] = mapped_column(JsonType, default=dict)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
    created_by_id: Mapped[int | None] = mapped_column(ForeignKey("app_user.id"), nullable=True)


class ParameterSet(Base):
    """One versioned calibration of one unit (SPEC §7); immutable once approved.

    ``row_version`` is the optimistic-concurrency counter (SQLAlchemy's version column:
    every UPDATE checks and bumps it); :attr:`etag` is its public form.
    """

    __tablename__ = "parameter_set"
    __table_args__ = (
        UniqueConstraint("unit_id", "version", name="uq_parameter_set_unit_version"),
        CheckConstraint(_in("status", SET_STATUSES), name="ck_parameter_set_status"),
        CheckConstraint("version >= 1", name="ck_parameter_set_version"),
        Index(
            "uq_parameter_set_one_approved",
            "unit_id",
            unique=True,
            sqlite_where=text("status = 'approved'"),
            postgresql_where=text("status = 'approved'"),
        ),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    unit_id: Mapped[int] = mapped_column(ForeignKey("unit.id", ondelete="RESTRICT"), index=True)
    version: Mapped[int] = mapped_column(Integer)
    status: Mapped[str] = mapped_column(String(16))
    content: Mapped[dict[str, Any]] = mapped_column(JsonType)
    content_hash: Mapped[str] = mapped_column(String(64))
    comment: Mapped[str] = mapped_column(Text, default="")
    source_run_ids: Mapped[list[int]] = mapped_column(JsonType, default=list)
    created_by_id: Mapped[int] = mapped_column(ForeignKey("app_user.id"))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
    proposed_by_id: Mapped[int | None] = mapped_column(ForeignKey("app_user.id"), nullable=True)
    proposed_at: Mapped[datetime | None] = mapped_column(UtcDateTime, nullable=True)
    approved_by_id: Mapped[int | None] = mapped_column(ForeignKey("app_user.id"), nullable=True)
    approved_at: Mapped[datetime | None] = mapped_column(UtcDateTime, nullable=True)
    rejected_by_id: Mapped[int | None] = mapped_column(ForeignKey("app_user.id"), nullable=True)
    rejected_at: Mapped[datetime | None] = mapped_column(UtcDateTime, nullable=True)
    review_comment: Mapped[str | None] = mapped_column(Text, nullable=True)
    superseded_at: Mapped[datetime | None] = mapped_column(UtcDateTime, nullable=True)
    superseded_by_id: Mapped[int | None] = mapped_column(
        ForeignKey("parameter_set.id"), nullable=True
    )
    row_version: Mapped[int] = mapped_column(Integer)

    __mapper_args__ = {"version_id_col": row_version}  # noqa: RUF012

    unit: Mapped[Unit] = relationship()
    created_by: Mapped[User] = relationship(foreign_keys=[created_by_id])
    proposed_by: Mapped[User | None] = relationship(foreign_keys=[proposed_by_id])
    approved_by: Mapped[User | None] = relationship(foreign_keys=[approved_by_id])
    rejected_by: Mapped[User | None] = relationship(foreign_keys=[rejected_by_id])

    @property
    def etag(self) -> str:
        """The opaque version tag for ``ETag``/``If-Match`` (changes on every update)."""
        return f"{self.id}-{self.row_version}"


class ExperimentRun(Base):
    """One experiment job on one unit: inputs, life cycle, progress and results."""

    __tablename__ = "experiment_run"
    __table_args__ = (
        CheckConstraint(_in("status", RUN_STATUSES), name="ck_experiment_run_status"),
        CheckConstraint(
            "progress_percent >= 0 AND progress_percent <= 100", name="ck_experiment_run_progress"
        ),
        # one active exclusive run per unit; a concurrent kind once per unit beside it
        Index(
            "uq_experiment_run_one_active",
            "unit_id",
            unique=True,
            sqlite_where=text(f"{_ACTIVE} AND NOT concurrent"),
            postgresql_where=text(f"{_ACTIVE} AND NOT concurrent"),
        ),
        Index(
            "uq_experiment_run_one_concurrent_per_kind",
            "unit_id",
            "kind",
            unique=True,
            sqlite_where=text(f"{_ACTIVE} AND concurrent"),
            postgresql_where=text(f"{_ACTIVE} AND concurrent"),
        ),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    unit_id: Mapped[int] = mapped_column(ForeignKey("unit.id", ondelete="RESTRICT"), index=True)
    kind: Mapped[str] = mapped_column(String(64))
    #: runs beside the unit's other jobs (it only reads the unit's telemetry, e.g. a recording)
    concurrent: Mapped[bool] = mapped_column(Boolean, default=False, server_default=false())
    inputs: Mapped[dict[str, Any]] = mapped_column(JsonType, default=dict)
    status: Mapped[str] = mapped_column(String(16))
    progress_percent: Mapped[float] = mapped_column(Float, default=0.0)
    metrics: Mapped[dict[str, Any] | None] = mapped_column(JsonType, nullable=True)
    result: Mapped[dict[str, Any] | None] = mapped_column(JsonType, nullable=True)
    trace_path: Mapped[str | None] = mapped_column(String(1024), nullable=True)
    error: Mapped[str | None] = mapped_column(Text, nullable=True)
    created_by_id: Mapped[int | None] = mapped_column(ForeignKey("app_user.id"), nullable=True)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=utc_now)
    started_at: Mapped[datetime | None] = mapped_column(UtcDateTime, nullable=True)
    finished_at: Mapped[datetime | None] = mapped_column(UtcDateTime, nullable=True)

    unit: Mapped[Unit] = relationship()


class AuditEvent(Base):
    """An append-only, hash-chained record of one change (enforced by triggers)."""

    __tablename__ = "audit_event"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    at: Mapped[datetime] = mapped_column(UtcDateTime)
    actor_id: Mapped[int | None] = mapped_column(ForeignKey("app_user.id"), nullable=True)
    actor_name: Mapped[str] = mapped_column(String(64))
    actor_role: Mapped[str] = mapped_column(String(16))
    action: Mapped[str] = mapped_column(String(64), index=True)
    unit_id: Mapped[int | None] = mapped_column(ForeignKey("unit.id"), nullable=True, index=True)
    parameter_set_id: Mapped[int | None] = mapped_column(
        ForeignKey("parameter_set.id"), nullable=True, index=True
    )
    version: Mapped[int | None] = mapped_column(Integer, nullable=True)
    old_content_hash: Mapped[str | None] = mapped_column(String(64), nullable=True)
    new_content_hash: Mapped[str | None] = mapped_column(String(64), nullable=True)
    reason: Mapped[str | None] = mapped_column(Text, nullable=True)
    details: Mapped[dict[str, Any]] = mapped_column(JsonType, default=dict)
    prev_hash: Mapped[str] = mapped_column(String(64))
    event_hash: Mapped[str] = mapped_column(String(64), unique=True)
