"""What every job kind shares: its declaration, the context it runs in, its outcome.

A kind is a :class:`JobKind`: a name, a one-line summary, a pydantic model of its inputs
(unknown fields refused, so a typo is a 422 naming ``inputs.<field>``), an optional
``prepare`` hook that checks preconditions in the request (409/422 before a run row is
queued) and a ``run`` function executed in a worker thread. ``run`` reports progress and
polls for cancellation through the :class:`JobContext`, and returns a
:class:`JobOutcome`: metrics (free JSON), an optional partial parameter set (SPEC §7
sections, see :mod:`app.store.content`) that ``POST /api/runs/{id}/propose`` lays over
the unit's approved set, and an optional trace.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from pydantic import BaseModel, ConfigDict

from app.traces import Trace

if TYPE_CHECKING:
    from app.services.context import AppContext


class JobCancelled(Exception):
    """Raised inside a job when its cancel was requested."""


class JobInputs(BaseModel):
    """Base of the per-kind input models: unknown fields are refused."""

    model_config = ConfigDict(extra="forbid")


@dataclass(frozen=True)
class UnitInfo:
    """What a job needs to know about its unit (a snapshot of the row)."""

    id: int
    serial: str
    connection_kind: str
    connection_settings: dict[str, Any]

    @property
    def simulated(self) -> bool:
        return self.connection_kind in ("simulated", "simulated-can")

    @property
    def address(self) -> str:
        return str(self.connection_settings.get("address", "nominal"))

    @property
    def seed(self) -> int:
        return int(self.connection_settings.get("seed", 0))

    @property
    def temperature_c(self) -> float:
        return float(self.connection_settings.get("temperature_c", 20.0))


@dataclass(frozen=True)
class JobOutcome:
    """What a finished job hands to the store."""

    metrics: dict[str, Any] = field(default_factory=dict)
    result: dict[str, Any] | None = None
    trace: Trace | None = None


@dataclass
class JobContext:
    """The running job's view of the world (used from its worker thread only).

    ``progress(pct)`` records progress (throttled: at most every ``min_interval_s`` and
    only on a change of at least 1 %); ``check()`` raises :class:`JobCancelled` once a
    cancel was requested.
    """

    run_id: int
    unit: UnitInfo
    app: AppContext
    cancel_event: threading.Event
    on_progress: Callable[[float], None]
    min_interval_s: float = 0.25
    _last_pct: float = -100.0
    _last_t: float = 0.0

    @property
    def cancelled(self) -> bool:
        return self.cancel_event.is_set()

    def check(self) -> None:
        if self.cancel_event.is_set():
            raise JobCancelled(f"run {self.run_id} cancelled")

    def progress(self, percent: float, *, force: bool = False) -> None:
        pct = min(max(float(percent), 0.0), 99.0)  # 100 % is "done", set by finish
        now = time.monotonic()
        if not force and (pct - self._last_pct < 1.0 or now - self._last_t < self.min_interval_s):
            return
        self._last_pct, self._last_t = pct, now
        self.on_progress(pct)


@dataclass(frozen=True)
class JobKind:
    """A kind of job and how it runs.

    Attributes
    ----------
    name : the ``kind`` of the run row and of ``POST /api/units/{id}/jobs``
    summary : one line for the kind list
    inputs : the pydantic model of the inputs
    run : ``run(job, inputs) -> JobOutcome`` in a worker thread
    prepare : ``prepare(app, unit, inputs)`` in the request; raises a StoreError
        (409 not connected / not simulated, 422 bad referenced run) to refuse
    target : where it runs: ``runtime`` (the connected unit's loop), ``simulated`` (a
        fresh lockstep simulator of the unit) or ``none`` (computation only)
    keeps_on_cancel : a cancel asks ``run`` to finish (it polls ``job.cancelled`` and
        returns its outcome, e.g. a recording's "stop"): the run is ``done``, not cancelled
    concurrent : it runs beside the unit's other jobs, not in their one slot per unit (it
        only reads the unit, e.g. its telemetry ring); still one of its kind per unit
    """

    name: str
    summary: str
    inputs: type[JobInputs]
    run: Callable[[JobContext, Any], JobOutcome]
    prepare: Callable[[AppContext, UnitInfo, Any], None] | None = None
    target: str = "none"
    keeps_on_cancel: bool = False
    concurrent: bool = False


_REGISTRY: dict[str, JobKind] = {}


def register_kind(kind: JobKind) -> JobKind:
    """Add a kind to the registry (a later registration of the same name replaces it)."""
    _REGISTRY[kind.name] = kind
    return kind


def get_kind(name: str) -> JobKind | None:
    return _REGISTRY.get(name)


def all_kinds() -> list[JobKind]:
    """Every registered kind, by name."""
    return [_REGISTRY[name] for name in sorted(_REGISTRY)]


def json_clean(value: Any) -> Any:
    """``value`` with non-finite floats as None and numpy scalars/arrays as Python data."""
    if isinstance(value, dict):
        return {str(k): json_clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_clean(v) for v in value]
    if hasattr(value, "tolist"):
        return json_clean(value.tolist())
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    return value
