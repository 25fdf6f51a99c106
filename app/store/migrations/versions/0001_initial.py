"""Initial schema: users, API tokens, units, parameter sets, runs, audit events, triggers.

Revision ID: 0001
Revises:
Create Date: 2025-01-01
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0001"
down_revision = None
branch_labels = None
depends_on = None

JSON = sa.JSON()  # not JSONB: it rewrites numbers, which would change content hashes
TS = sa.DateTime(timezone=True)

FROZEN = "('approved', 'superseded')"

SQLITE_TRIGGERS = [
    f"""
    CREATE TRIGGER parameter_set_frozen_update BEFORE UPDATE ON parameter_set
    FOR EACH ROW WHEN OLD.status IN {FROZEN} AND (
        NEW.content IS NOT OLD.content
        OR NEW.content_hash IS NOT OLD.content_hash
        OR NEW.unit_id IS NOT OLD.unit_id
        OR NEW.version IS NOT OLD.version
        OR NEW.approved_by_id IS NOT OLD.approved_by_id
        OR NEW.approved_at IS NOT OLD.approved_at
        OR NOT (NEW.status = OLD.status
                OR (OLD.status = 'approved' AND NEW.status = 'superseded')))
    BEGIN SELECT RAISE(ABORT, 'parameter set is immutable once approved'); END
    """,
    f"""
    CREATE TRIGGER parameter_set_frozen_delete BEFORE DELETE ON parameter_set
    FOR EACH ROW WHEN OLD.status IN {FROZEN}
    BEGIN SELECT RAISE(ABORT, 'an approved parameter set cannot be deleted'); END
    """,
    """
    CREATE TRIGGER audit_event_no_update BEFORE UPDATE ON audit_event
    BEGIN SELECT RAISE(ABORT, 'audit events are append-only'); END
    """,
    """
    CREATE TRIGGER audit_event_no_delete BEFORE DELETE ON audit_event
    BEGIN SELECT RAISE(ABORT, 'audit events are append-only'); END
    """,
]

POSTGRES_TRIGGERS = [
    f"""
    CREATE FUNCTION throttlelab_parameter_set_guard() RETURNS trigger
    LANGUAGE plpgsql AS $$
    BEGIN
        IF TG_OP = 'DELETE' THEN
            IF OLD.status IN {FROZEN} THEN
                RAISE EXCEPTION 'an approved parameter set cannot be deleted (id %)', OLD.id
                    USING ERRCODE = 'restrict_violation';
            END IF;
            RETURN OLD;
        END IF;
        IF OLD.status IN {FROZEN} AND (
            NEW.content::text IS DISTINCT FROM OLD.content::text
            OR NEW.content_hash IS DISTINCT FROM OLD.content_hash
            OR NEW.unit_id IS DISTINCT FROM OLD.unit_id
            OR NEW.version IS DISTINCT FROM OLD.version
            OR NEW.approved_by_id IS DISTINCT FROM OLD.approved_by_id
            OR NEW.approved_at IS DISTINCT FROM OLD.approved_at
            OR NOT (NEW.status = OLD.status
                    OR (OLD.status = 'approved' AND NEW.status = 'superseded'))) THEN
            RAISE EXCEPTION 'parameter set is immutable once approved (id %)', OLD.id
                USING ERRCODE = 'restrict_violation';
        END IF;
        RETURN NEW;
    END $$
    """,
    """
    CREATE TRIGGER parameter_set_frozen BEFORE UPDATE OR DELETE ON parameter_set
    FOR EACH ROW EXECUTE FUNCTION throttlelab_parameter_set_guard()
    """,
    """
    CREATE FUNCTION throttlelab_append_only() RETURNS trigger
    LANGUAGE plpgsql AS $$
    BEGIN
        RAISE EXCEPTION 'audit events are append-only' USING ERRCODE = 'restrict_violation';
    END $$
    """,
    """
    CREATE TRIGGER audit_event_append_only BEFORE UPDATE OR DELETE ON audit_event
    FOR EACH ROW EXECUTE FUNCTION throttlelab_append_only()
    """,
    """
    CREATE TRIGGER audit_event_no_truncate BEFORE TRUNCATE ON audit_event
    FOR EACH STATEMENT EXECUTE FUNCTION throttlelab_append_only()
    """,
    """
    CREATE TRIGGER parameter_set_no_truncate BEFORE TRUNCATE ON parameter_set
    FOR EACH STATEMENT EXECUTE FUNCTION throttlelab_append_only()
    """,
]


def upgrade() -> None:
    op.create_table(
        "app_user",
        sa.Column("id", sa.Integer(), primary_key=True),
        sa.Column("name", sa.String(64), nullable=False, unique=True),
        sa.Column("role", sa.String(16), nullable=False),
        sa.Column("password_hash", sa.String(256), nullable=False),
        sa.Column("active", sa.Boolean(), nullable=False),
        sa.Column("created_at", TS, nullable=False),
        sa.CheckConstraint("role IN ('operator', 'engineer', 'admin')", name="ck_app_user_role"),
    )
    op.create_table(
        "api_token",
        sa.Column("id", sa.Integer(), primary_key=True),
        sa.Column(
            "user_id",
            sa.Integer(),
            sa.ForeignKey("app_user.id", ondelete="CASCADE"),
            nullable=False,
        ),
        sa.Column("name", sa.String(64), nullable=False),
        sa.Column("token_hash", sa.String(64), nullable=False, unique=True),
        sa.Column("created_at", TS, nullable=False),
        sa.Column("last_used_at", TS, nullable=True),
        sa.Column("expires_at", TS, nullable=True),
        sa.Column("revoked_at", TS, nullable=True),
    )
    op.create_index("ix_api_token_user_id", "api_token", ["user_id"])
    op.create_table(
        "unit",
        sa.Column("id", sa.Integer(), primary_key=True),
        sa.Column("serial", sa.String(64), nullable=False, unique=True),
        sa.Column("type", sa.String(64), nullable=False),
        sa.Column("connection_kind", sa.String(16), nullable=False),
        sa.Column("connection_settings", JSON, nullable=False),
        sa.Column("created_at", TS, nullable=False),
        sa.Column("created_by_id", sa.Integer(), sa.ForeignKey("app_user.id"), nullable=True),
        sa.CheckConstraint(
            "connection_kind IN ('simulated', 'can', 'simulated-can')",
            name="ck_unit_connection_kind",
        ),
    )
    op.create_table(
        "parameter_set",
        sa.Column("id", sa.Integer(), primary_key=True),
        sa.Column(
            "unit_id", sa.Integer(), sa.ForeignKey("unit.id", ondelete="RESTRICT"), nullable=False
        ),
        sa.Column("version", sa.Integer(), nullable=False),
        sa.Column("status", sa.String(16), nullable=False),
        sa.Column("content", JSON, nullable=False),
        sa.Column("content_hash", sa.String(64), nullable=False),
        sa.Column("comment", sa.Text(), nullable=False),
        sa.Column("source_run_ids", JSON, nullable=False),
        sa.Column("created_by_id", sa.Integer(), sa.ForeignKey("app_user.id"), nullable=False),
        sa.Column("created_at", TS, nullable=False),
        sa.Column("proposed_by_id", sa.Integer(), sa.ForeignKey("app_user.id"), nullable=True),
        sa.Column("proposed_at", TS, nullable=True),
        sa.Column("approved_by_id", sa.Integer(), sa.ForeignKey("app_user.id"), nullable=True),
        sa.Column("approved_at", TS, nullable=True),
        sa.Column("rejected_by_id", sa.Integer(), sa.ForeignKey("app_user.id"), nullable=True),
        sa.Column("rejected_at", TS, nullable=True),
        sa.Column("review_comment", sa.Text(), nullable=True),
        sa.Column("superseded_at", TS, nullable=True),
        sa.Column(
            "superseded_by_id", sa.Integer(), sa.ForeignKey("parameter_set.id"), nullable=True
        ),
        sa.Column("row_version", sa.Integer(), nullable=False),
        sa.UniqueConstraint("unit_id", "version", name="uq_parameter_set_unit_version"),
        sa.CheckConstraint(
            "status IN ('draft', 'proposed', 'approved', 'rejected', 'superseded')",
            name="ck_parameter_set_status",
        ),
        sa.CheckConstraint("version >= 1", name="ck_parameter_set_version"),
    )
    op.create_index("ix_parameter_set_unit_id", "parameter_set", ["unit_id"])
    op.create_index(
        "uq_parameter_set_one_approved",
        "parameter_set",
        ["unit_id"],
        unique=True,
        sqlite_where=sa.text("status = 'approved'"),
        postgresql_where=sa.text("status = 'approved'"),
    )
    op.create_table(
        "experiment_run",
        sa.Column("id", sa.Integer(), primary_key=True),
        sa.Column(
            "unit_id", sa.Integer(), sa.ForeignKey("unit.id", ondelete="RESTRICT"), nullable=False
        ),
        sa.Column("kind", sa.String(64), nullable=False),
        sa.Column("inputs", JSON, nullable=False),
        sa.Column("status", sa.String(16), nullable=False),
        sa.Column("progress_percent", sa.Float(), nullable=False),
        sa.Column("metrics", JSON, nullable=True),
        sa.Column("result", JSON, nullable=True),
        sa.Column("trace_path", sa.String(1024), nullable=True),
        sa.Column("error", sa.Text(), nullable=True),
        sa.Column("created_by_id", sa.Integer(), sa.ForeignKey("app_user.id"), nullable=True),
        sa.Column("created_at", TS, nullable=False),
        sa.Column("started_at", TS, nullable=True),
        sa.Column("finished_at", TS, nullable=True),
        sa.CheckConstraint(
            "status IN ('queued', 'running', 'done', 'failed', 'cancelled')",
            name="ck_experiment_run_status",
        ),
        sa.CheckConstraint(
            "progress_percent >= 0 AND progress_percent <= 100",
            name="ck_experiment_run_progress",
        ),
    )
    op.create_index("ix_experiment_run_unit_id", "experiment_run", ["unit_id"])
    op.create_index(
        "uq_experiment_run_one_active",
        "experiment_run",
        ["unit_id"],
        unique=True,
        sqlite_where=sa.text("status IN ('queued', 'running')"),
        postgresql_where=sa.text("status IN ('queued', 'running')"),
    )
    op.create_table(
        "audit_event",
        sa.Column("id", sa.Integer(), primary_key=True),
        sa.Column("at", TS, nullable=False),
        sa.Column("actor_id", sa.Integer(), sa.ForeignKey("app_user.id"), nullable=True),
        sa.Column("actor_name", sa.String(64), nullable=False),
        sa.Column("actor_role", sa.String(16), nullable=False),
        sa.Column("action", sa.String(64), nullable=False),
        sa.Column("unit_id", sa.Integer(), sa.ForeignKey("unit.id"), nullable=True),
        sa.Column(
            "parameter_set_id", sa.Integer(), sa.ForeignKey("parameter_set.id"), nullable=True
        ),
        sa.Column("version", sa.Integer(), nullable=True),
        sa.Column("old_content_hash", sa.String(64), nullable=True),
        sa.Column("new_content_hash", sa.String(64), nullable=True),
        sa.Column("reason", sa.Text(), nullable=True),
        sa.Column("details", JSON, nullable=False),
        sa.Column("prev_hash", sa.String(64), nullable=False),
        sa.Column("event_hash", sa.String(64), nullable=False, unique=True),
    )
    op.create_index("ix_audit_event_action", "audit_event", ["action"])
    op.create_index("ix_audit_event_unit_id", "audit_event", ["unit_id"])
    op.create_index("ix_audit_event_parameter_set_id", "audit_event", ["parameter_set_id"])

    dialect = op.get_bind().dialect.name
    triggers = {"sqlite": SQLITE_TRIGGERS, "postgresql": POSTGRES_TRIGGERS}.get(dialect)
    if triggers is None:
        raise RuntimeError(f"unsupported database dialect {dialect!r}: use SQLite or PostgreSQL")
    for statement in triggers:
        op.execute(statement)


def downgrade() -> None:
    dialect = op.get_bind().dialect.name
    if dialect == "postgresql":
        op.execute("DROP TABLE audit_event, experiment_run, parameter_set CASCADE")
        op.execute("DROP FUNCTION throttlelab_parameter_set_guard()")
        op.execute("DROP FUNCTION throttlelab_append_only()")
    else:
        for name in ("audit_event", "experiment_run", "parameter_set"):
            op.drop_table(name)
    for name in ("unit", "api_token", "app_user"):
        op.drop_table(name)
