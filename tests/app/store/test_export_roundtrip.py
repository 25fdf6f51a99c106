"""A stored, approved set exported as JSON re-imports as an identical new set."""

from __future__ import annotations

from app.exports import export_cdf, export_dcm, export_json, identity_of, import_json
from app.store import Store, paramsets, units
from tests.app.store.conftest import People
from tests.app.store.sample import sample_content


def test_export_and_reimport_through_the_store(store: Store, people: People, unit_id: int) -> None:
    with store.transaction() as s:
        ps = paramsets.create_proposed(s, people.engineer, unit_id, sample_content(), comment="c")
        paramsets.approve(s, people.engineer2, ps.id, expected_etag=ps.etag, comment="ok")
        identity = identity_of(ps)
        document = export_json(identity, ps.content)
        assert "dead_zone.b_u_v" in export_dcm(identity, ps.content)
        assert "<MSRSW>" in export_cdf(identity, ps.content)
    assert (identity.status, identity.approved_by, identity.unit_serial) == (
        "approved",
        "emil",
        "ETB-0001",
    )
    imported = import_json(document)
    with store.transaction() as s:
        twin = units.register_unit(s, people.engineer, "ETB-0002", "etb-sim", "simulated")
        copy = paramsets.create_proposed(
            s, people.engineer, twin.id, imported.content, comment="copied from ETB-0001 v1"
        )
        assert copy.content_hash == identity.content_hash
        assert copy.content == sample_content()
