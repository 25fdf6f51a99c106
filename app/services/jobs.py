"""The job runner: validate, queue, run in a worker thread, record, cancel.

``start`` validates the kind and its inputs (422 naming ``kind`` or ``inputs.<field>``),
runs the kind's ``prepare`` check (409 not connected / not simulated, 422 a referenced run
that does not fit) and queues a run row — the store's one-active-run-per-unit rule makes
a second job on a busy unit a 409 naming the running one (a concurrent kind, the
recording, runs beside it; a second one of its kind is the 409). A daemon thread per job then
moves the row to running, calls the kind's ``run`` (never on the event loop), writes
progress to the row, saves the trace as MDF4 in ``<data dir>/traces`` and finishes the
row done (metrics, result fragment, trace path), failed (the error) or cancelled.

``cancel`` of a queued job cancels the row at once; of a running job it sets the job's
cancel event and waits (up to ``cancel_wait_s``) for the thread to stop and record the
cancel. Runs left queued or running by a previous server process are marked failed when
the runner starts (their thread is gone).
"""

from __future__ import annotations

import logging
import threading
import time
from pathlib import Path
from typing import Any

from pydantic import ValidationError as PydanticValidationError

from app.jobs.base import JobCancelled, JobContext, JobKind, UnitInfo, all_kinds, get_kind
from app.jobs.kinds import load as load_kinds
from app.services import records
from app.services.context import AppContext
from app.services.records import RunRecord
from app.store import SYSTEM, Actor, StoreError, ValidationError, runs, units
from app.store.models import ACTIVE_RUN_STATUSES, ExperimentRun
from app.store.permissions import require
from app.traces import write_mdf4

log = logging.getLogger(__name__)
_RUNNERS_LOCK = threading.Lock()


def _field_error(exc: PydanticValidationError) -> ValidationError:
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err.get("loc", ()))
    return ValidationError(f"inputs.{loc}" if loc else "inputs", str(err.get("msg")))


class JobRunner:
    """Runs the jobs of one application (kept on its :class:`AppContext`)."""

    def __init__(self, ctx: AppContext, cancel_wait_s: float = 15.0) -> None:
        self.ctx = ctx
        self.cancel_wait_s = cancel_wait_s
        self._lock = threading.Lock()
        self._threads: dict[int, threading.Thread] = {}
        self._cancels: dict[int, tuple[threading.Event, list[Actor]]] = {}
        load_kinds()
        self._fail_orphans()

    # --- queries --------------------------------------------------------------------
    @staticmethod
    def kinds() -> list[JobKind]:
        return all_kinds()

    def get(self, run_id: int) -> RunRecord:
        with self.ctx.store.session() as session:
            return records.run(runs.get_run(session, run_id))

    def running_ids(self) -> list[int]:
        with self._lock:
            return sorted(rid for rid, t in self._threads.items() if t.is_alive())

    # --- start ----------------------------------------------------------------------
    def start(self, actor: Actor, unit_id: int, kind_name: str, inputs: Any) -> RunRecord:
        """Validate and queue a job, then start its thread."""
        require(actor, "run.create")
        kind = get_kind(kind_name)
        if kind is None:
            names = ", ".join(k.name for k in all_kinds())
            raise ValidationError("kind", f"unknown job kind {kind_name!r}; known: {names}")
        if not isinstance(inputs, dict):
            raise ValidationError("inputs", "must be an object")
        try:
            parsed = kind.inputs.model_validate(inputs)
        except PydanticValidationError as exc:
            raise _field_error(exc) from None
        with self.ctx.store.session() as session:
            row = units.get_unit(session, unit_id)
            unit = UnitInfo(row.id, row.serial, row.connection_kind, dict(row.connection_settings))
            busy = runs.active_run(session, unit_id, kind=kind.name, concurrent=kind.concurrent)
        if busy is not None:
            from app.store import Conflict

            raise Conflict(
                f"unit {unit_id} already has job {busy.id} ({busy.kind}) {busy.status}; "
                f"wait for it or cancel it (POST /api/jobs/{busy.id}/cancel)"
            )
        if kind.prepare is not None:
            kind.prepare(self.ctx, unit, parsed)
        if kind.target == "runtime":
            self.ctx.live.check_ready(unit_id)  # a latched fault refuses the job up front
        stored_inputs = parsed.model_dump(mode="json")
        with self.ctx.store.transaction() as session:
            run = runs.create_run(
                session, actor, unit_id, kind.name, stored_inputs, concurrent=kind.concurrent
            )
            out = records.run(run)
        event = threading.Event()
        thread = threading.Thread(
            target=self._run,
            args=(kind, out.id, unit, parsed, actor, event),
            name=f"job-{out.id}-{kind.name}",
            daemon=True,
        )
        with self._lock:
            self._threads[out.id] = thread
            self._cancels[out.id] = (event, [])
        thread.start()
        return out

    # --- cancel ---------------------------------------------------------------------
    def cancel(self, actor: Actor, run_id: int) -> RunRecord:
        """Cancel a queued or running job (409 when it already finished)."""
        require(actor, "run.cancel")
        with self.ctx.store.session() as session:
            run = runs.get_run(session, run_id)
            status = run.status
        if status not in ACTIVE_RUN_STATUSES:
            from app.store import InvalidTransition

            raise InvalidTransition(f"job {run_id} is {status}; only queued or running jobs cancel")
        with self._lock:
            entry = self._cancels.get(run_id)
            thread = self._threads.get(run_id)
        if entry is None or thread is None:  # not ours (another process's) or orphaned
            with self.ctx.store.transaction() as session:
                runs.cancel_run(session, actor, run_id, reason="cancelled by request")
            return self.get(run_id)
        event, by = entry
        by.append(actor)
        event.set()
        if status == "queued":
            try:
                with self.ctx.store.transaction() as session:
                    runs.cancel_run(session, actor, run_id, reason="cancelled before it started")
            except StoreError:
                pass  # the thread started it meanwhile; it records the cancel itself
        thread.join(self.cancel_wait_s)
        return self.get(run_id)

    # --- the worker thread ----------------------------------------------------------
    def _progress(self, run_id: int, percent: float) -> None:
        try:
            with self.ctx.store.transaction() as session:
                runs.set_progress(session, run_id, percent)
        except StoreError as exc:
            log.debug("job %s: progress not recorded: %s", run_id, exc)

    def _run(
        self,
        kind: JobKind,
        run_id: int,
        unit: UnitInfo,
        inputs: Any,
        actor: Actor,
        event: threading.Event,
    ) -> None:
        store = self.ctx.store
        try:
            try:
                with store.transaction() as session:
                    runs.start_run(session, run_id)
            except StoreError as exc:  # cancelled while queued
                log.info("job %s not started: %s", run_id, exc)
                return
            job = JobContext(
                run_id=run_id,
                unit=unit,
                app=self.ctx,
                cancel_event=event,
                on_progress=lambda pct: self._progress(run_id, pct),
            )
            t0 = time.perf_counter()
            try:
                job.check()
                outcome = kind.run(job, inputs)
                if not kind.keeps_on_cancel:
                    job.check()
            except JobCancelled:
                self._record_cancel(run_id, actor)
                return
            except Exception as exc:
                if event.is_set():
                    self._record_cancel(run_id, actor)
                    return
                log.exception("job %s (%s) failed", run_id, kind.name)
                message = f"{type(exc).__name__}: {exc}"
                with store.transaction() as session:
                    runs.fail_run(session, actor, run_id, message)
                return
            trace_path = None
            if outcome.trace is not None:
                path = Path(self.ctx.settings.data_dir) / "traces" / f"run-{run_id}.mf4"
                trace_path = str(write_mdf4(path, outcome.trace))
            metrics = dict(outcome.metrics)
            metrics.setdefault("wall_time_s", time.perf_counter() - t0)
            try:
                with store.transaction() as session:
                    runs.finish_run(
                        session,
                        actor,
                        run_id,
                        metrics=metrics,
                        result=outcome.result,
                        trace_path=trace_path,
                    )
            except StoreError as exc:
                log.error("job %s: result not recorded: %s", run_id, exc)
                with store.transaction() as session:
                    runs.fail_run(session, actor, run_id, f"result not recorded: {exc}")
        except Exception:
            log.exception("job %s: the runner failed", run_id)
        finally:
            with self._lock:
                self._cancels.pop(run_id, None)

    def _record_cancel(self, run_id: int, actor: Actor) -> None:
        with self._lock:
            by = self._cancels.get(run_id, (None, []))[1]
        who = by[0] if by else actor
        with self.ctx.store.transaction() as session:
            runs.cancel_run(session, who, run_id, reason="cancelled while running")

    def _fail_orphans(self) -> None:
        with self.ctx.store.transaction() as session:
            stale: list[ExperimentRun] = [
                r for status in ACTIVE_RUN_STATUSES for r in runs.list_runs(session, status=status)
            ]
            for run in stale:
                runs.fail_run(session, SYSTEM, run.id, "the server stopped while the job ran")

    def join_all(self, timeout_s: float = 30.0) -> None:
        """Wait for every job thread (tests, shutdown)."""
        with self._lock:
            threads = list(self._threads.values())
        for t in threads:
            t.join(timeout_s)


def runner_for(ctx: AppContext) -> JobRunner:
    """The application's job runner (created on first use)."""
    with _RUNNERS_LOCK:
        if ctx.job_runner is None:
            ctx.job_runner = JobRunner(ctx)
        return ctx.job_runner
