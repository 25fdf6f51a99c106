"""Experiments as jobs: a registry of kinds, each run in a worker thread with progress.

:mod:`app.jobs.base` declares a kind (:class:`JobKind`) and the :class:`JobContext` it
runs in; :mod:`app.jobs.kinds` holds the kinds (step, battery, identification, design,
and calibration/adaptation/limit-cycle when their code lands);
:mod:`app.services.jobs` queues, runs, cancels and records them.
"""

from app.jobs.base import (
    JobCancelled,
    JobContext,
    JobInputs,
    JobKind,
    JobOutcome,
    UnitInfo,
    all_kinds,
    get_kind,
    register_kind,
)

__all__ = [
    "JobCancelled",
    "JobContext",
    "JobInputs",
    "JobKind",
    "JobOutcome",
    "UnitInfo",
    "all_kinds",
    "get_kind",
    "register_kind",
]
