"""Run traces: download as MDF4 (asammdf, channels with units) or as CSV."""

from __future__ import annotations

from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import FileResponse, Response
from starlette.concurrency import run_in_threadpool

from app.api import schemas
from app.api.deps import Ctx, CurrentActor
from app.api.routes import Id
from app.jobs.schemas import TraceFormat
from app.services.context import AppContext
from app.store import NotFound, runs
from app.traces import read_mdf4, to_csv

router = APIRouter(tags=["runs"])


def _trace_path(ctx: AppContext, run_id: int) -> Path:
    with ctx.store.session() as session:
        run = runs.get_run(session, run_id)
        if run.trace_path is None:
            raise NotFound(f"run {run_id} ({run.kind}, {run.status}) has no trace")
        path = Path(run.trace_path)
    if not path.is_file():
        raise NotFound(f"run {run_id}: its trace file is missing from the data directory")
    return path


def _csv(ctx: AppContext, run_id: int) -> str:
    return to_csv(read_mdf4(_trace_path(ctx, run_id)))


@router.get(
    "/api/runs/{run_id}/trace",
    responses={
        200: {"content": {"application/octet-stream": {}, "text/csv": {}}},
        404: {"model": schemas.ErrorOut, "description": "unknown run, or no trace"},
    },
    response_class=Response,
)
async def download_trace(
    ctx: Ctx, actor: CurrentActor, run_id: Id, format: TraceFormat = "mdf4"
) -> Response:
    """Download a run's trace as MDF4 (``format=mdf4``) or CSV (``format=csv``)."""
    if format == "csv":
        text = await run_in_threadpool(_csv, ctx, run_id)
        return Response(
            text,
            media_type="text/csv",
            headers={"Content-Disposition": f'attachment; filename="run-{run_id}.csv"'},
        )
    path = await run_in_threadpool(_trace_path, ctx, run_id)
    return FileResponse(path, media_type="application/octet-stream", filename=f"run-{run_id}.mf4")
