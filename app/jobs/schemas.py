"""Request and response models of the job, trace and activation routes."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, Field

from app.api.schemas import Body

TraceFormat = Literal["mdf4", "csv"]


class JobCreateIn(Body):
    kind: str = Field(min_length=1, max_length=64, description="a kind from GET /api/jobs/kinds")
    inputs: dict[str, Any] = Field(default_factory=dict, description="the kind's inputs")


class JobKindOut(BaseModel):
    name: str
    summary: str
    target: str = Field(description="runtime (connected unit), simulated (lockstep) or none")
    inputs_schema: dict[str, Any]


class JobResultOut(BaseModel):
    run_id: int
    unit_id: int
    kind: str
    status: str
    metrics: dict[str, Any] | None
    result: dict[str, Any] | None = Field(description="partial parameter set (SPEC §7)")
    proposable: bool = Field(description="POST /api/runs/{id}/propose accepts it")
    has_trace: bool
