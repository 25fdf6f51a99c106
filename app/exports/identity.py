"""The identity block every export carries (SPEC §7 "identity")."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from datetime import datetime
from typing import Any

from app.store.models import ParameterSet, User


@dataclass(frozen=True)
class SetIdentity:
    """Who/what/when of a parameter set; times are ISO 8601 UTC strings or None."""

    unit_serial: str
    unit_type: str
    version: int
    status: str
    content_hash: str
    comment: str
    source_run_ids: tuple[int, ...]
    created_by: str | None
    created_at: str | None
    proposed_by: str | None
    proposed_at: str | None
    approved_by: str | None
    approved_at: str | None
    review_comment: str | None

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (source_run_ids as a list)."""
        data = asdict(self)
        data["source_run_ids"] = list(self.source_run_ids)
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SetIdentity:
        """The identity from :meth:`as_dict` output (ValueError names a missing field)."""
        fields = cls.__dataclass_fields__
        missing = [name for name in fields if name not in data]
        if missing:
            raise ValueError(f"identity.{missing[0]} is missing")
        values = {name: data[name] for name in fields}
        values["source_run_ids"] = tuple(int(v) for v in data["source_run_ids"])
        return cls(**values)


def _iso(value: datetime | None) -> str | None:
    return value.isoformat() if value is not None else None


def _name(user: User | None) -> str | None:
    return user.name if user is not None else None


def identity_of(ps: ParameterSet) -> SetIdentity:
    """The identity of a stored set (call inside its session: it reads relationships)."""
    return SetIdentity(
        unit_serial=ps.unit.serial,
        unit_type=ps.unit.unit_type,
        version=ps.version,
        status=ps.status,
        content_hash=ps.content_hash,
        comment=ps.comment,
        source_run_ids=tuple(ps.source_run_ids),
        created_by=_name(ps.created_by),
        created_at=_iso(ps.created_at),
        proposed_by=_name(ps.proposed_by),
        proposed_at=_iso(ps.proposed_at),
        approved_by=_name(ps.approved_by),
        approved_at=_iso(ps.approved_at),
        review_comment=ps.review_comment,
    )
