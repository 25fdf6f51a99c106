"""Request and response models of the REST API (pydantic; only at the API edge).

Request bodies forbid unknown fields, so a typo is a 422 naming the field instead of
being silently ignored. Services return domain records (:mod:`app.services.records`);
routes turn them into these response models with :func:`shape`. A response model whose
shape is a record's takes its fields from the record (:func:`fields_of`) and states only
what the API says more: a narrower type, a description, a field of the wire alone.
"""

from __future__ import annotations

import functools
import operator
import types
from collections.abc import Callable
from dataclasses import MISSING, fields
from dataclasses import Field as DataclassField
from datetime import datetime
from typing import Annotated, Any, Literal, TypeVar, Union, get_args, get_origin, get_type_hints

from pydantic import BaseModel, ConfigDict, Field, StrictInt, create_model

from app.services import records
from app.services.activation import Activation
from app.services.runtime import LoopHealth, UnitStatus
from core.metrics import StepSpec

Role = Literal["operator", "engineer", "admin"]
ConnectionKind = Literal["simulated", "can", "simulated-can"]
SetStatus = Literal["draft", "proposed", "approved", "rejected", "superseded"]
RunStatus = Literal["queued", "running", "done", "failed", "cancelled"]
ExportFormat = Literal["json", "dcm", "cdf"]
#: a stored row's id in a body: a positive 64-bit integer, never a string or a boolean
RowId = Annotated[StrictInt, Field(ge=1, le=2**63 - 1)]
RunId = RowId


M = TypeVar("M", bound=BaseModel)


def shape(model: type[M], record: object) -> M:
    """The response model ``model`` of a service's domain record, read by attribute."""
    return model.model_validate(record, from_attributes=True)


#: each record's (complete) response model, for the fields that nest a record
_MODELS: dict[type, type[BaseModel]] = {}


def fields_of(
    record: type, *, exclude: tuple[str, ...] = (), all_required: bool = False
) -> Callable[[type[M]], type[M]]:
    """Class decorator: the response model with the dataclass ``record``'s fields.

    Each field keeps the record's name, type (a nested record's by its response model)
    and default, in the record's order, but those the class body declares again: there
    the body's declaration (a narrower type, a description) stands. The body's other
    fields follow; ``exclude`` leaves record fields out; ``all_required`` makes every
    record field required (a record whose defaults are its values, always sent).
    """

    def build(cls: type[M]) -> type[M]:
        hints = get_type_hints(record)
        own = cls.model_fields
        spec: dict[str, Any] = {}
        for f in fields(record):
            if f.name in exclude:
                continue
            if f.name in own:
                spec[f.name] = (own[f.name].annotation, own[f.name])
            else:
                default = ... if all_required else _default(f)
                spec[f.name] = (_as_model(hints[f.name]), default)
        spec.update({n: (info.annotation, info) for n, info in own.items() if n not in spec})
        model = create_model(
            cls.__name__, __base__=cls.__base__, __module__=cls.__module__, __doc__=cls.__doc__,
            **spec,
        )  # fmt: skip
        if not exclude:
            _MODELS.setdefault(record, model)
        # to the type checker, the class as its statement declares it
        return model  # type: ignore[return-value]

    return build


def _default(f: DataclassField[Any]) -> Any:
    if f.default_factory is not MISSING:
        return Field(default_factory=f.default_factory)
    return ... if f.default is MISSING else f.default


def _as_model(tp: Any) -> Any:
    """``tp`` with every record in it replaced by its response model."""
    if isinstance(tp, type) and tp in _MODELS:
        return _MODELS[tp]
    origin, args = get_origin(tp), get_args(tp)
    if origin is list:
        return list[_as_model(args[0])]  # type: ignore[misc]
    if origin in (Union, types.UnionType):
        return functools.reduce(operator.or_, [_as_model(a) for a in args])
    return tp


class Body(BaseModel):
    """Base of request bodies: unknown fields are refused."""

    model_config = ConfigDict(extra="forbid")


# --- auth and users ---------------------------------------------------------------------
class LoginIn(Body):
    name: str = Field(min_length=1, max_length=64)
    password: str = Field(min_length=1, max_length=1024)


@fields_of(records.UserRecord)
class UserOut(BaseModel):
    role: Role


@fields_of(records.Login)
class LoginOut(BaseModel):
    token_type: Literal["bearer"] = "bearer"


class UserCreateIn(Body):
    name: str = Field(min_length=1, max_length=64)
    role: Role
    password: str | None = Field(
        default=None, min_length=8, max_length=1024, description="omit to generate one"
    )


@fields_of(records.CreatedUser)
class UserCreatedOut(BaseModel):
    password: str | None = Field(description="the generated password (shown once), else null")


class UserUpdateIn(Body):
    role: Role | None = None
    active: bool | None = None
    password: str | None = Field(default=None, min_length=8, max_length=1024)
    current_password: str | None = Field(
        default=None, min_length=1, max_length=1024,
        description="your current password (required to change your own)",
    )  # fmt: skip


class TokenCreateIn(Body):
    name: str = Field(min_length=1, max_length=64)
    user_id: RunId | None = Field(default=None, description="another user's token (admin)")
    expires_in_s: float | None = Field(default=None, gt=0, le=10 * 365 * 86400)


@fields_of(records.TokenRecord)
class TokenOut(BaseModel):
    pass


@fields_of(records.CreatedToken)
class TokenCreatedOut(BaseModel):
    plaintext: str = Field(description="the token itself; shown only once")


# --- units ------------------------------------------------------------------------------
class UnitCreateIn(Body):
    serial: str = Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9][A-Za-z0-9._:-]*$")
    type: str = Field(
        default="etb-sim", min_length=1, max_length=64, pattern=r"^[^\x00-\x1f\x7f]+$",
        description="the body's type (one line of text: no control characters)",
    )  # fmt: skip
    connection_kind: ConnectionKind = "simulated"
    connection_settings: dict[str, Any] = Field(
        default_factory=dict,
        description=(
            "simulated / simulated-can: {address: nominal | spread:SEED:INDEX, seed?, "
            "temperature_c?}; can: {interface, channel, bitrate?}"
        ),
    )


class UnitUpdateIn(Body):
    connection_kind: ConnectionKind | None = None
    connection_settings: dict[str, Any] | None = None


@fields_of(records.UnitRecord)
class UnitOut(BaseModel):
    connection_kind: ConnectionKind


# --- parameter sets ---------------------------------------------------------------------
@fields_of(records.ParameterSetRecord, exclude=("content",))
class ParameterSetSummary(BaseModel):
    status: SetStatus


@fields_of(records.ParameterSetRecord)
class ParameterSetOut(BaseModel):
    status: SetStatus


class ParameterSetCreateIn(Body):
    content: dict[str, Any] = Field(description="SPEC §7 sections; complete unless propose=false")
    comment: str = Field(default="", max_length=4000)
    source_run_ids: list[RunId] = Field(
        default_factory=list, max_length=1000, description="ids of this unit's runs"
    )
    propose: bool = Field(default=True, description="propose at once (else leave a draft)")


class ParameterSetImportIn(Body):
    document: str = Field(min_length=2, description="a JSON export of a parameter set")
    comment: str = Field(default="", max_length=4000)


class ProposeFromRunIn(Body):
    comment: str = Field(
        default="", max_length=4000, description="why (required when proposing at once)"
    )
    propose: bool = Field(
        default=True, description="propose the working draft at once (else only merge into it)"
    )


# a parameter set (ParameterSetOut's fields) with its merge's notes
@fields_of(records.ParameterSetRecord)
class DraftOut(BaseModel):
    status: SetStatus
    merge_notes: list[str] = Field(
        default_factory=list, description="what the merge dropped, and why"
    )


class ProposeIn(Body):
    comment: str | None = Field(default=None, max_length=4000)


class ReviewIn(Body):
    comment: str = Field(min_length=1, max_length=4000, description="the reviewer's reason")
    override_reason: str | None = Field(
        default=None,
        max_length=4000,
        description="approve although the evidence fails the specification, and why (audited)",
    )


@fields_of(records.Change)
class ChangeOut(BaseModel):
    kind: Literal["added", "removed", "changed"]
    evidence: bool = Field(default=False, description="an evidence leaf, not a parameter")
    relative: float | None = Field(default=None, description="(new - old) / |old| for numbers")


@fields_of(records.Diff)
class DiffOut(BaseModel):
    changes: list[ChangeOut] = Field(description="parameters first, then evidence; natural order")
    unchanged: int = Field(default=0, description="leaves equal within the tolerance")
    tolerance_rel: float = Field(default=0.0, description="numbers this close are equal")
    tolerance_abs: float = 0.0


@fields_of(records.Approval)
class ApprovalOut(BaseModel):
    problems: list[str] = Field(description="why the evidence does not show the spec is met")
    policy: Literal["override", "refuse"] = Field(
        description="override: approving a failing set needs override_reason; refuse: it cannot"
    )
    may_review: bool = Field(description="whether the caller may approve or reject it now")
    why_not: str | None = Field(default=None, description="why the caller may not")


@fields_of(records.Review)
class ReviewOut(BaseModel):
    status: SetStatus
    summary: dict[str, Any] = Field(
        description="battery, limit_cycle, models, margins, sections (origins), problems"
    )


@fields_of(records.AuditEventRecord)
class AuditEventOut(BaseModel):
    pass


# --- runs -------------------------------------------------------------------------------
@fields_of(records.RunRecord)
class RunOut(BaseModel):
    status: RunStatus


# --- service ----------------------------------------------------------------------------
@fields_of(records.Health)
class HealthOut(BaseModel):
    status: Literal["ok", "degraded"]
    database: Literal["ok", "unreachable"]


class ErrorOut(BaseModel):
    detail: str
    field: str | None = None


# --- runtime (connected units) ----------------------------------------------------------
class ModeIn(Body):
    mode: Literal["off", "voltage", "closed_loop"]


class StepIn(Body):
    angle_deg: float = Field(ge=-0.5, le=90.0, description="reference plate angle [deg]")


class VoltageIn(Body):
    voltage_v: float = Field(ge=-12.0, le=12.0, description="open-loop motor voltage [V]")


@fields_of(LoopHealth)
class LoopHealthOut(BaseModel):
    pass


@fields_of(UnitStatus)
class UnitStatusOut(BaseModel):
    fault_at: datetime | None = Field(default=None, description="when the first fault latched")
    law_version: int | None = Field(default=None, description="counts the laws set_law installed")
    responding: bool = Field(default=True, description="False: the worker did not answer")
    last_stall: str | None = Field(
        default=None, description="the recorded stall that latched the fault, and its cause"
    )
    last_stall_at: datetime | None = Field(default=None, description="when that stall was")


# --- station rules ----------------------------------------------------------------------
class RolesOut(BaseModel):
    roles: list[Role] = Field(description="lowest first; a role may do what a lower one may")
    permissions: dict[str, Role] = Field(description="action → the lowest role allowed to do it")


@fields_of(Activation)
class ActivationOut(BaseModel):
    pass


@fields_of(StepSpec, all_required=True)
class StepSpecOut(BaseModel):
    """The SPEC §2 step specification's numbers (see core.metrics.StepSpec)."""
