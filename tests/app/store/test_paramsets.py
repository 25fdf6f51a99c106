"""Parameter-set life cycle, roles, self-approval, ETags, diff, runs → sets, audit."""

from __future__ import annotations

import pytest

from app.store import (
    Conflict,
    InvalidTransition,
    PermissionDenied,
    PreconditionFailed,
    Store,
    ValidationError,
    audit,
    check_integrity,
    content_hash,
    paramsets,
    runs,
)
from tests.app.store.conftest import People
from tests.app.store.sample import sample_content


def _proposed(store: Store, people: People, unit_id: int, **overrides: object) -> int:
    with store.transaction() as s:
        ps = paramsets.create_proposed(
            s, people.engineer, unit_id, sample_content(**overrides), comment="first cut"
        )
        return ps.id


def test_life_cycle_versions_and_supersession(store: Store, people: People, unit_id: int) -> None:
    first = _proposed(store, people, unit_id)
    with store.transaction() as s:
        ps = paramsets.get_set(s, first)
        assert (ps.version, ps.status, ps.proposed_by_id) == (
            1,
            "proposed",
            people.engineer.user_id,
        )
        assert ps.content_hash == content_hash(sample_content())
        paramsets.approve(s, people.engineer2, first, expected_etag=ps.etag, comment="battery ok")
    dz = sample_content()["dead_zone"] | {"b_u_v": 1.1}
    second = _proposed(store, people, unit_id, dead_zone=dz)
    with store.transaction() as s:
        ps2 = paramsets.get_set(s, second)
        assert ps2.version == 2
        paramsets.approve(s, people.admin, second, expected_etag=ps2.etag, comment="newer edges")
    with store.session() as s:
        old, new = paramsets.get_set(s, first), paramsets.get_set(s, second)
        assert (old.status, old.superseded_by_id) == ("superseded", second)
        assert new.status == "approved" and new.approved_by_id == people.admin.user_id
        assert paramsets.approved_set(s, unit_id).id == second  # type: ignore[union-attr]
        actions = [e.action for e in audit.list_events(s, unit_id=unit_id)]
        assert actions == [
            "unit.register",
            "parameter_set.create",
            "parameter_set.propose",
            "parameter_set.approve",
            "parameter_set.create",
            "parameter_set.propose",
            "parameter_set.supersede",
            "parameter_set.approve",
        ]
        approve_event = audit.list_events(s, action="parameter_set.approve")[-1]
        assert approve_event.old_content_hash == old.content_hash
        assert approve_event.new_content_hash == new.content_hash
        assert approve_event.reason == "newer edges" and approve_event.actor_name == "ada"
        report = check_integrity(s)
        assert report.ok, report.problems


def test_roles_and_self_approval(store: Store, people: People, unit_id: int) -> None:
    with store.transaction() as s, pytest.raises(PermissionDenied, match="engineer"):
        paramsets.create_draft(s, people.operator, unit_id, sample_content())
    set_id = _proposed(store, people, unit_id)
    with store.transaction() as s:
        etag = paramsets.get_set(s, set_id).etag
        with pytest.raises(PermissionDenied, match="proposed"):
            paramsets.approve(s, people.engineer, set_id, expected_etag=etag, comment="mine")
        with pytest.raises(PermissionDenied, match="proposed"):
            paramsets.reject(s, people.engineer, set_id, expected_etag=etag, comment="mine")
        with pytest.raises(PermissionDenied, match="operator"):
            paramsets.approve(s, people.operator, set_id, expected_etag=etag, comment="ok")
        with pytest.raises(ValidationError, match="comment"):
            paramsets.approve(s, people.engineer2, set_id, expected_etag=etag, comment="  ")
    with store.session() as s:
        assert paramsets.get_set(s, set_id).status == "proposed"


def test_stale_etag_is_precondition_failed(store: Store, people: People, unit_id: int) -> None:
    with store.transaction() as s:
        draft = paramsets.create_draft(s, people.engineer, unit_id, {"dead_zone": {"b_u_v": 1.0}})
        stale = draft.etag
        paramsets.update_draft(s, people.engineer, draft.id, sample_content(), expected_etag=stale)
        assert draft.etag != stale
        with pytest.raises(PreconditionFailed, match="etag"):
            paramsets.propose(s, people.engineer, draft.id, expected_etag=stale)
        paramsets.propose(s, people.engineer, draft.id, expected_etag=draft.etag)
        with pytest.raises(PreconditionFailed):
            paramsets.approve(s, people.engineer2, draft.id, expected_etag=stale, comment="x")


def test_approved_set_cannot_change_through_services(
    store: Store, people: People, unit_id: int
) -> None:
    set_id = _proposed(store, people, unit_id)
    with store.transaction() as s:
        ps = paramsets.approve(s, people.engineer2, set_id, expected_etag="*", comment="ok")
        etag = ps.etag
    with store.transaction() as s:
        with pytest.raises(InvalidTransition):
            paramsets.update_draft(s, people.engineer, set_id, sample_content(), expected_etag=etag)
        with pytest.raises(InvalidTransition):
            paramsets.approve(s, people.admin, set_id, expected_etag=etag, comment="again")
        with pytest.raises(InvalidTransition):
            paramsets.reject(s, people.admin, set_id, expected_etag=etag, comment="undo")
        with pytest.raises(InvalidTransition):
            paramsets.propose(s, people.engineer, set_id, expected_etag=etag)
    with store.session() as s:
        assert paramsets.get_set(s, set_id).content == sample_content()


def test_reject_and_discard(store: Store, people: People, unit_id: int) -> None:
    set_id = _proposed(store, people, unit_id)
    with store.transaction() as s:
        ps = paramsets.reject(s, people.engineer2, set_id, expected_etag="*", comment="overshoot")
        assert (ps.status, ps.review_comment) == ("rejected", "overshoot")
        draft = paramsets.create_draft(s, people.engineer, unit_id, {})
        paramsets.discard_draft(
            s, people.engineer, draft.id, expected_etag=draft.etag, comment="wrong unit"
        )
        assert paramsets.approved_set(s, unit_id) is None
        with pytest.raises(InvalidTransition):
            paramsets.approve(s, people.admin, set_id, expected_etag="*", comment="late")
    with store.session() as s:
        assert check_integrity(s).ok


@pytest.mark.parametrize(
    ("section", "value", "field"),
    [
        ("dead_zone", {"b_l_v": 0.3}, "content.dead_zone.b_l_v"),
        ("dead_zone", {"b_u_v": "high"}, "content.dead_zone.b_u_v"),
        ("dead_zone", {"guard_band_deg": -0.1}, "content.dead_zone.guard_band_deg"),
        ("plant_models", {"above": {"A": [[1.0, 2.0], [3.0]]}}, "content.plant_models.above.A"),
        ("controller", {"saturation_v": float("nan")}, "content.controller.saturation_v"),
        ("adaptation", {"estimator": "magic"}, "content.adaptation.estimator"),
        ("nonsense", {}, "content.nonsense"),
    ],
)
def test_invalid_content_names_the_field(
    store: Store, people: People, unit_id: int, section: str, value: object, field: str
) -> None:
    with store.transaction() as s, pytest.raises(ValidationError) as info:
        paramsets.create_draft(s, people.engineer, unit_id, {section: value})
    assert info.value.field == field


def test_proposing_needs_complete_content(store: Store, people: People, unit_id: int) -> None:
    partial = sample_content()
    del partial["dead_zone"]["guard_band_deg"]
    with store.transaction() as s:
        draft = paramsets.create_draft(s, people.engineer, unit_id, partial)
        with pytest.raises(ValidationError) as info:
            paramsets.propose(s, people.engineer, draft.id, expected_etag=draft.etag)
    assert info.value.field == "content.dead_zone.guard_band_deg"
    models = sample_content()["plant_models"]
    models["below"]["B"] = [[0.0], [1.0]]  # 2x1 against a 3x3 A
    with store.transaction() as s, pytest.raises(ValidationError) as info:
        paramsets.create_proposed(s, people.engineer, unit_id, sample_content(plant_models=models))
    assert info.value.field == "content.plant_models.below.B"


def test_diff_against_approved(store: Store, people: People, unit_id: int) -> None:
    with store.transaction() as s:
        first = paramsets.create_draft(s, people.engineer, unit_id, {"dead_zone": {"b_u_v": 1.0}})
        everything_new = paramsets.diff_against_approved(s, first.id)
        assert everything_new.base_set_id is None
        assert [(c.path, c.kind, c.new) for c in everything_new.changes] == [
            ("dead_zone.b_u_v", "added", 1.0)
        ]
    base = _proposed(store, people, unit_id)
    with store.transaction() as s:
        paramsets.approve(s, people.engineer2, base, expected_etag="*", comment="ok")
        content = sample_content()
        content["dead_zone"]["b_l_v"] = -1.25
        del content["dead_zone"]["guard_band_deg"]
        content["evidence"]["battery"]["steps"][1]["ok"] = False
        content["adaptation"]["note"] = "tuned"
        candidate = paramsets.create_draft(s, people.engineer, unit_id, content)
        diff = paramsets.diff_against_approved(s, candidate.id)
    assert (diff.base_set_id, diff.base_version, diff.version) == (base, 2, 3)
    assert [(c.path, c.kind, c.old, c.new) for c in diff.changes] == [
        ("adaptation.note", "added", None, "tuned"),
        ("dead_zone.b_l_v", "changed", -1.2, -1.25),
        ("dead_zone.guard_band_deg", "removed", 0.5, None),
        ("evidence.battery.steps[1].ok", "changed", True, False),
    ]


def test_set_from_a_run_result(store: Store, people: People, unit_id: int) -> None:
    base = _proposed(store, people, unit_id)
    with store.transaction() as s:
        paramsets.approve(s, people.engineer2, base, expected_etag="*", comment="ok")
        run = runs.create_run(s, people.operator, unit_id, "startup_calibration", {"side": "both"})
        with pytest.raises(InvalidTransition):
            paramsets.create_from_run(s, people.engineer, run.id)
        runs.start_run(s, run.id)
        runs.finish_run(
            s,
            people.operator,
            run.id,
            metrics={"duration_s": 0.29},
            result={"dead_zone": {"b_l_v": -1.18, "b_u_v": 1.07}},
        )
        ps = paramsets.create_from_run(s, people.engineer, run.id, comment="start-up")
        assert ps.status == "proposed" and ps.source_run_ids == [run.id]
        assert ps.content["dead_zone"] == sample_content()["dead_zone"] | {
            "b_l_v": -1.18,
            "b_u_v": 1.07,
        }
        assert ps.content["plant_models"] == sample_content()["plant_models"]
        changed = [c.path for c in paramsets.diff_against_approved(s, ps.id).changes]
        assert changed == ["dead_zone.b_l_v", "dead_zone.b_u_v"]


def test_unit_serial_is_unique(store: Store, people: People, unit_id: int) -> None:
    from app.store import units

    with store.transaction() as s, pytest.raises(Conflict, match="ETB-0001"):
        units.register_unit(s, people.admin, "ETB-0001", "etb-sim", "simulated")
    with store.transaction() as s, pytest.raises(ValidationError) as info:
        units.register_unit(s, people.admin, "ETB-2", "etb", "serial-port")
    assert info.value.field == "connection_kind"
    with store.transaction() as s, pytest.raises(PermissionDenied):
        units.register_unit(s, people.operator, "ETB-3", "etb", "can")


def test_an_older_version_cannot_supersede_a_newer_one(
    store: Store, people: People, unit_id: int
) -> None:
    older = _proposed(store, people, unit_id)
    newer = _proposed(store, people, unit_id)
    with store.transaction() as s:
        paramsets.approve(s, people.engineer2, newer, expected_etag="*", comment="v2 first")
    with store.transaction() as s, pytest.raises(Conflict, match="older"):
        paramsets.approve(s, people.engineer2, older, expected_etag="*", comment="v1 late")
    with store.session() as s:
        assert paramsets.get_set(s, older).status == "proposed"
        assert paramsets.approved_set(s, unit_id).id == newer  # type: ignore[union-attr]
