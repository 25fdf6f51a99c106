"""A response model whose shape is a domain record's takes its fields from the record:
a field added to the record reaches the API, and the model states only what it says more."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Literal

from pydantic import BaseModel, Field

from app.api import schemas
from app.api.schemas import fields_of
from app.services import records
from app.services.runtime import UnitStatus


@dataclass(frozen=True)
class _Inner:
    x: float


@dataclass(frozen=True)
class _Outer:
    name: str
    kind: str
    inner: _Inner
    inners: list[_Inner]
    maybe: _Inner | None = None
    tags: list[str] = field(default_factory=list)


@fields_of(_Inner)
class _InnerOut(BaseModel):
    pass


@fields_of(_Outer)
class _OuterOut(BaseModel):
    kind: Literal["a", "b"] = Field(description="narrowed")
    extra: int = 3


def test_the_model_has_the_records_fields_in_order_then_its_own() -> None:
    expected = ["name", "kind", "inner", "inners", "maybe", "tags", "extra"]
    assert list(_OuterOut.model_fields) == expected


def test_the_records_defaults_and_the_bodys_declarations_stand() -> None:
    schema = _OuterOut.model_json_schema()
    assert schema["required"] == ["name", "kind", "inner", "inners"]
    assert schema["properties"]["kind"] == {
        "description": "narrowed", "enum": ["a", "b"], "title": "Kind", "type": "string"
    }  # fmt: skip
    out = _OuterOut(name="n", kind="a", inner={"x": 1.0}, inners=[])
    assert (out.maybe, out.tags, out.extra) == (None, [], 3)


def test_a_nested_record_is_read_as_its_own_response_model() -> None:
    record = _Outer("n", "b", _Inner(1.0), [_Inner(2.0)], maybe=_Inner(3.0))
    out = schemas.shape(_OuterOut, record)
    assert isinstance(out.inner, _InnerOut) and isinstance(out.inners[0], _InnerOut)
    assert isinstance(out.maybe, _InnerOut) and out.maybe.x == 3.0


def test_the_apis_record_shaped_responses_carry_exactly_the_records_fields() -> None:
    def names(record: type) -> list[str]:
        return [f.name for f in fields(record)]

    pairs: list[tuple[type[BaseModel], type, list[str]]] = [
        (schemas.UserOut, records.UserRecord, []),
        (schemas.LoginOut, records.Login, ["token_type"]),
        (schemas.TokenOut, records.TokenRecord, []),
        (schemas.UnitOut, records.UnitRecord, []),
        (schemas.ParameterSetOut, records.ParameterSetRecord, []),
        (schemas.DraftOut, records.ParameterSetRecord, ["merge_notes"]),
        (schemas.ReviewOut, records.Review, []),
        (schemas.DiffOut, records.Diff, []),
        (schemas.RunOut, records.RunRecord, []),
        (schemas.AuditEventOut, records.AuditEventRecord, []),
        (schemas.UnitStatusOut, UnitStatus, []),
    ]
    for model, record, own in pairs:
        assert list(model.model_fields) == names(record) + own, model.__name__
    summary = [n for n in names(records.ParameterSetRecord) if n != "content"]
    assert list(schemas.ParameterSetSummary.model_fields) == summary
