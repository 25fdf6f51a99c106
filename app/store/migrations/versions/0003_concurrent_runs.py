"""A run may be concurrent: it runs beside the unit's other jobs (a recording only reads).

The one-active-run-per-unit index then covers the exclusive runs only, and a second index
allows one active concurrent run of each kind per unit.

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-22
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0003"
down_revision = "0002"
branch_labels = None
depends_on = None

_ACTIVE = "status IN ('queued', 'running')"


def _one_active(where: str) -> None:
    op.create_index(
        "uq_experiment_run_one_active",
        "experiment_run",
        ["unit_id"],
        unique=True,
        sqlite_where=sa.text(where),
        postgresql_where=sa.text(where),
    )


def upgrade() -> None:
    with op.batch_alter_table("experiment_run") as batch:
        batch.add_column(
            sa.Column("concurrent", sa.Boolean(), nullable=False, server_default=sa.false())
        )
    op.drop_index("uq_experiment_run_one_active", table_name="experiment_run")
    _one_active(f"{_ACTIVE} AND NOT concurrent")
    where = f"{_ACTIVE} AND concurrent"
    op.create_index(
        "uq_experiment_run_one_concurrent_per_kind",
        "experiment_run",
        ["unit_id", "kind"],
        unique=True,
        sqlite_where=sa.text(where),
        postgresql_where=sa.text(where),
    )


def downgrade() -> None:
    op.drop_index("uq_experiment_run_one_concurrent_per_kind", table_name="experiment_run")
    op.drop_index("uq_experiment_run_one_active", table_name="experiment_run")
    with op.batch_alter_table("experiment_run") as batch:
        batch.drop_column("concurrent")
    _one_active(_ACTIVE)
