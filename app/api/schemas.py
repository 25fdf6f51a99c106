"""Request and response models of the REST API (pydantic; only at the API edge).

Request bodies forbid unknown fields, so a typo is a 422 naming the field instead of
being silently ignored. Services return domain records (:mod:`app.services.records`);
routes turn them into these response models with :func:`shape`.
"""

from __future__ import annotations

from dataclasses import fields
from datetime import datetime
from typing import Annotated, Any, Literal, TypeVar, get_type_hints

from pydantic import BaseModel, ConfigDict, Field, StrictInt, create_model

from app.services.activation import Activation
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


class Body(BaseModel):
    """Base of request bodies: unknown fields are refused."""

    model_config = ConfigDict(extra="forbid")


# --- auth and users ---------------------------------------------------------------------
class LoginIn(Body):
    name: str = Field(min_length=1, max_length=64)
    password: str = Field(min_length=1, max_length=1024)


class UserOut(BaseModel):
    id: int
    name: str
    role: Role
    active: bool
    created_at: datetime


class LoginOut(BaseModel):
    access_token: str
    token_type: Literal["bearer"] = "bearer"
    expires_in_s: float
    user: UserOut


class UserCreateIn(Body):
    name: str = Field(min_length=1, max_length=64)
    role: Role
    password: str | None = Field(
        default=None, min_length=8, max_length=1024, description="omit to generate one"
    )


class UserCreatedOut(BaseModel):
    user: UserOut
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


class TokenOut(BaseModel):
    id: int
    user_id: int
    name: str
    created_at: datetime
    last_used_at: datetime | None
    expires_at: datetime | None
    revoked_at: datetime | None


class TokenCreatedOut(BaseModel):
    token: TokenOut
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


class UnitOut(BaseModel):
    id: int
    serial: str
    type: str
    connection_kind: ConnectionKind
    connection_settings: dict[str, Any]
    created_at: datetime
    approved_version: int | None = None


# --- parameter sets ---------------------------------------------------------------------
class ParameterSetSummary(BaseModel):
    id: int
    unit_id: int
    version: int
    status: SetStatus
    content_hash: str
    comment: str
    source_run_ids: list[int]
    created_by: str | None
    created_at: datetime
    proposed_by: str | None
    proposed_at: datetime | None
    approved_by: str | None
    approved_at: datetime | None
    rejected_by: str | None
    rejected_at: datetime | None
    review_comment: str | None
    superseded_at: datetime | None
    superseded_by_id: int | None
    etag: str


class ParameterSetOut(ParameterSetSummary):
    content: dict[str, Any]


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


class DraftOut(ParameterSetOut):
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


class ChangeOut(BaseModel):
    path: str
    kind: Literal["added", "removed", "changed"]
    old: Any
    new: Any
    evidence: bool = Field(default=False, description="an evidence leaf, not a parameter")
    relative: float | None = Field(default=None, description="(new - old) / |old| for numbers")


class DiffOut(BaseModel):
    set_id: int
    version: int
    base_set_id: int | None
    base_version: int | None
    changes: list[ChangeOut] = Field(description="parameters first, then evidence; natural order")
    unchanged: int = Field(default=0, description="leaves equal within the tolerance")
    tolerance_rel: float = Field(default=0.0, description="numbers this close are equal")
    tolerance_abs: float = 0.0


class ApprovalOut(BaseModel):
    spec_ok: bool
    problems: list[str] = Field(description="why the evidence does not show the spec is met")
    policy: Literal["override", "refuse"] = Field(
        description="override: approving a failing set needs override_reason; refuse: it cannot"
    )
    may_review: bool = Field(description="whether the caller may approve or reject it now")
    why_not: str | None = Field(default=None, description="why the caller may not")


class ReviewOut(BaseModel):
    set_id: int
    version: int
    status: SetStatus
    proposed_by: str | None
    summary: dict[str, Any] = Field(
        description="battery, limit_cycle, models, margins, sections (origins), problems"
    )
    approval: ApprovalOut
    diff: DiffOut


class AuditEventOut(BaseModel):
    id: int
    at: datetime
    actor_name: str
    actor_role: str
    action: str
    unit_id: int | None
    parameter_set_id: int | None
    version: int | None
    old_content_hash: str | None
    new_content_hash: str | None
    reason: str | None
    details: dict[str, Any]
    event_hash: str


# --- runs -------------------------------------------------------------------------------
class RunOut(BaseModel):
    id: int
    unit_id: int
    kind: str
    inputs: dict[str, Any]
    status: RunStatus
    progress_percent: float
    metrics: dict[str, Any] | None
    result: dict[str, Any] | None
    has_trace: bool
    error: str | None
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None


# --- service ----------------------------------------------------------------------------
class HealthOut(BaseModel):
    status: Literal["ok", "degraded"]
    database: Literal["ok", "unreachable"]
    version: str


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


class LoopHealthOut(BaseModel):
    pacing: str
    period_s: float
    ticks: int
    lateness_p50_s: float | None
    lateness_p99_s: float | None
    lateness_max_s: float
    overruns: int
    longest_overrun_run: int
    compute_max_s: float
    granted: list[str]
    watchdog_trips: int


class UnitStatusOut(BaseModel):
    unit_id: int
    connected: bool
    alive: bool
    pid: int | None
    mode: str | None = None
    faults: list[str] = Field(default_factory=list)
    fault_message: str | None = None
    fault_at: datetime | None = Field(default=None, description="when the first fault latched")
    reference_deg: float | None = None
    voltage_v: float | None = None
    has_law: bool = False
    law_version: int | None = Field(default=None, description="counts the laws set_law installed")
    responding: bool = Field(default=True, description="False: the worker did not answer")
    crash: str | None = None
    health: LoopHealthOut | None = None
    last_stall: str | None = Field(
        default=None, description="the recorded stall that latched the fault, and its cause"
    )
    last_stall_at: datetime | None = Field(default=None, description="when that stall was")


# --- station rules ----------------------------------------------------------------------
class RolesOut(BaseModel):
    roles: list[Role] = Field(description="lowest first; a role may do what a lower one may")
    permissions: dict[str, Role] = Field(description="action → the lowest role allowed to do it")


def model_of(record: type, name: str, doc: str | None = None) -> type[BaseModel]:
    """A response model with a dataclass's fields (same names and types, all required),
    for records whose response shape is exactly their own."""
    hints = get_type_hints(record)
    spec: dict[str, Any] = {f.name: (hints[f.name], ...) for f in fields(record)}
    return create_model(name, __doc__=doc, **spec)


#: what an activation installed (:class:`app.services.activation.Activation`)
ActivationOut = model_of(Activation, "ActivationOut")
#: the SPEC §2 step specification (:class:`core.metrics.StepSpec`)
StepSpecOut = model_of(
    StepSpec, "StepSpecOut", "The SPEC §2 step specification's numbers (see core.metrics.StepSpec)."
)
