"""What the runtime is told of a unit at connect: its approved set's measurements only."""

from __future__ import annotations

from app.services.runtime import measured_limp_home_deg, runtime_config
from app.store import Store, paramsets, units
from tests.app.store.conftest import People
from tests.app.store.sample import sample_content


def test_connect_checks_the_limp_home_the_approved_set_measured(
    store: Store, people: People, unit_id: int
) -> None:
    with store.session() as s:
        assert measured_limp_home_deg(s, unit_id) is None  # no set: the data sheet's
        assert runtime_config(units.get_unit(s, unit_id), "lockstep").limp_home_deg is None
    content = sample_content()
    content["dead_zone"]["limp_home_deg"] = 18.25
    with store.transaction() as s:
        ps = paramsets.create_proposed(s, people.engineer, unit_id, content, comment="cut")
        paramsets.approve(s, people.engineer2, ps.id, expected_etag="*", comment="ok")
    with store.session() as s:
        limp = measured_limp_home_deg(s, unit_id)
        assert limp == 18.25
        assert runtime_config(units.get_unit(s, unit_id), "lockstep", limp).limp_home_deg == 18.25
