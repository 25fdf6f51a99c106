"""Users, authentication, API tokens and bearer resolution; runs' life cycle."""

from __future__ import annotations

import hashlib
from datetime import timedelta

import pytest
from sqlalchemy import select

from app import security
from app.store import (
    SYSTEM,
    Conflict,
    InvalidTransition,
    PermissionDenied,
    Store,
    Unauthenticated,
    ValidationError,
    runs,
    users,
)
from app.store.models import ApiToken
from tests.app.store.conftest import People, uid

SECRET = "x" * 40


def test_authenticate(store: Store, people: People) -> None:
    with store.transaction() as s:
        assert users.authenticate(s, "eve", "eve-password").id == uid(people.engineer)
        with pytest.raises(Unauthenticated):
            users.authenticate(s, "eve", "wrong")
        with pytest.raises(Unauthenticated):
            users.authenticate(s, "nobody", "eve-password")
        users.update_user(s, people.admin, uid(people.engineer), active=False)
        with pytest.raises(Unauthenticated, match="deactivated"):
            users.authenticate(s, "eve", "eve-password")


def test_user_management_needs_admin(store: Store, people: People) -> None:
    with store.transaction() as s:
        with pytest.raises(PermissionDenied):
            users.create_user(s, people.engineer, "mallory", "admin", "strong-pass!")
        with pytest.raises(PermissionDenied):
            users.update_user(s, people.operator, uid(people.operator), role="admin")
        with pytest.raises(Conflict):
            users.create_user(s, SYSTEM, "eve", "operator", "strong-pass!")
        with pytest.raises(ValidationError) as info:
            users.create_user(s, people.admin, "x", "superuser", "strong-pass!")
        assert info.value.field == "role"
        # anyone may change their own password
        # anyone may change their own password, giving the current one
        with pytest.raises(ValidationError, match="current_password"):
            users.update_user(s, people.operator, uid(people.operator), password="new-password")
        users.update_user(
            s, people.operator, uid(people.operator), password="new-password",
            current_password="olga-password",
        )  # fmt: skip
        assert users.authenticate(s, "olga", "new-password").name == "olga"


def test_api_tokens_are_stored_hashed_and_can_be_revoked(store: Store, people: People) -> None:
    with store.transaction() as s:
        issued = users.create_api_token(s, people.operator, "station-3")
        row = s.scalars(select(ApiToken).where(ApiToken.id == issued.token.id)).one()
        assert issued.plaintext.startswith("tl_") and issued.plaintext not in row.token_hash
        assert row.token_hash == hashlib.sha256(issued.plaintext.encode()).hexdigest()
        actor = users.authenticate_bearer(s, issued.plaintext, SECRET)
        assert (actor.name, actor.role) == ("olga", "operator")
        assert row.last_used_at is not None
        with pytest.raises(PermissionDenied):  # an operator cannot revoke others' tokens
            other = users.create_api_token(s, people.engineer, "eve-laptop")
            users.revoke_api_token(s, people.operator, other.token.id)
        users.revoke_api_token(s, people.operator, issued.token.id)
        with pytest.raises(Unauthenticated, match="revoked"):
            users.authenticate_bearer(s, issued.plaintext, SECRET)
        with pytest.raises(Unauthenticated):
            users.authenticate_bearer(s, "tl_" + "a" * 43, SECRET)


def test_api_token_expiry(store: Store, people: People) -> None:
    with store.transaction() as s:
        issued = users.create_api_token(s, people.engineer, "short", expires_in_s=60)
        assert users.authenticate_api_token(s, issued.plaintext).name == "eve"
        issued.token.expires_at = issued.token.created_at - timedelta(seconds=1)
        s.flush()
        with pytest.raises(Unauthenticated, match="expired"):
            users.authenticate_api_token(s, issued.plaintext)


def test_jwt_bearer_uses_the_current_role(store: Store, people: People) -> None:
    with store.transaction() as s:
        user = users.authenticate(s, "olga", "olga-password")
        token = users.issue_bearer(user, SECRET, ttl_s=600)
        assert users.authenticate_bearer(s, token, SECRET).role == "operator"
        users.update_user(s, people.admin, user.id, role="engineer")
        # the role change revoked the token; a new one carries the new role
        with pytest.raises(Unauthenticated, match="revoked"):
            users.authenticate_bearer(s, token, SECRET)
        token = users.issue_bearer(user, SECRET, ttl_s=600)
        assert users.authenticate_bearer(s, token, SECRET).role == "engineer"
        with pytest.raises(Unauthenticated):
            users.authenticate_bearer(s, token, "y" * 40)
        with pytest.raises(Unauthenticated):
            users.authenticate_bearer(s, token[:-3] + "abc", SECRET)
        users.update_user(s, people.admin, user.id, active=False)
        with pytest.raises(Unauthenticated):
            users.authenticate_bearer(s, token, SECRET)
        expired = security.issue_jwt(
            uid(people.admin),
            "ada",
            "admin",
            SECRET,
            ttl_s=1,
            now=security.datetime.now(security.UTC) - timedelta(hours=1),
        )
        with pytest.raises(Unauthenticated, match="expired"):
            users.authenticate_bearer(s, expired, SECRET)


def test_run_life_cycle_and_one_active_run_per_unit(
    store: Store, people: People, unit_id: int
) -> None:
    with store.transaction() as s:
        run = runs.create_run(s, people.operator, unit_id, "step", {"to_deg": 30.0})
        with pytest.raises(Conflict, match=f"run {run.id}"):
            runs.create_run(s, people.operator, unit_id, "battery")
        with pytest.raises(InvalidTransition):
            runs.set_progress(s, run.id, 10.0)
        runs.start_run(s, run.id)
        runs.set_progress(s, run.id, 42.5)
        with pytest.raises(ValidationError):
            runs.set_progress(s, run.id, 101.0)
        runs.cancel_run(s, people.operator, run.id, reason="operator stop")
        assert run.status == "cancelled" and run.finished_at is not None
        with pytest.raises(InvalidTransition):
            runs.finish_run(s, people.operator, run.id)
        second = runs.create_run(s, people.operator, unit_id, "battery")
        runs.fail_run(s, people.operator, second.id, "sensor fault")
        assert [r.status for r in runs.list_runs(s, unit_id=unit_id)] == ["failed", "cancelled"]


def test_one_active_run_is_enforced_by_the_database(
    store: Store, people: People, unit_id: int
) -> None:
    from app.store.models import ExperimentRun

    with pytest.raises(Conflict), store.transaction() as s:  # bypassing the service check
        for _ in range(2):
            s.add(
                ExperimentRun(
                    unit_id=unit_id, kind="step", inputs={}, status="queued", progress_percent=0.0
                )
            )
        s.flush()


def test_a_concurrent_run_runs_beside_the_exclusive_one_once_per_kind(
    store: Store, people: People, unit_id: int
) -> None:
    with store.transaction() as s:
        step = runs.create_run(s, people.operator, unit_id, "step", {"to_deg": 30.0})
        rec = runs.create_run(s, people.operator, unit_id, "recording", concurrent=True)
        assert rec.concurrent and not step.concurrent
        with pytest.raises(Conflict, match=f"run {rec.id} \\(recording\\)"):
            runs.create_run(s, people.operator, unit_id, "recording", concurrent=True)
        with pytest.raises(Conflict, match=f"run {step.id} \\(step\\)"):
            runs.create_run(s, people.operator, unit_id, "battery")
        assert runs.active_run(s, unit_id) is step
        runs.cancel_run(s, people.operator, step.id)
        assert runs.active_run(s, unit_id) is None  # the recording holds no slot
        assert runs.active_run(s, unit_id, kind="recording", concurrent=True) is rec


def test_one_concurrent_run_per_kind_is_enforced_by_the_database(
    store: Store, people: People, unit_id: int
) -> None:
    from app.store.models import ExperimentRun

    def row(kind: str, concurrent: bool) -> ExperimentRun:
        return ExperimentRun(unit_id=unit_id, kind=kind, concurrent=concurrent, inputs={},
                             status="running", progress_percent=0.0)  # fmt: skip

    with store.transaction() as s:  # beside an exclusive run: allowed
        s.add_all([row("step", False), row("recording", True)])
        s.flush()
    with pytest.raises(Conflict), store.transaction() as s:  # bypassing the service check
        s.add(row("recording", True))
        s.flush()
