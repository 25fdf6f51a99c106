"""Service endpoints: liveness, Prometheus metrics, the index page."""

from __future__ import annotations

from fastapi import APIRouter, Response, status
from fastapi.responses import HTMLResponse

from app.api import schemas
from app.api.deps import Ctx
from app.services import health

router = APIRouter(tags=["service"])

PROMETHEUS_MEDIA_TYPE = "text/plain; version=0.0.4; charset=utf-8"


@router.get("/healthz", response_model=schemas.HealthOut)
def healthz(ctx: Ctx, response: Response) -> schemas.HealthOut:
    """Liveness and database reachability (503 when the database does not answer)."""
    out = health.check(ctx)
    if out.status != "ok":
        response.status_code = status.HTTP_503_SERVICE_UNAVAILABLE
    return out


@router.get("/metrics", response_class=Response, responses={200: {"content": {"text/plain": {}}}})
def metrics(ctx: Ctx) -> Response:
    """Counters and gauges in the Prometheus text format."""
    return Response(health.metrics_text(ctx), media_type=PROMETHEUS_MEDIA_TYPE)


INDEX_HTML = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>ThrottleLab</title></head>
<body style="font-family: sans-serif; max-width: 40em; margin: 3em auto">
<h1>ThrottleLab</h1>
<p>Calibration workbench for electronic throttle bodies. The browser dashboard is not
built here (no <code>frontend/dist</code>); the REST API is running.</p>
<ul>
<li><a href="/docs">API documentation (OpenAPI, interactive)</a></li>
<li><a href="/redoc">API reference (ReDoc)</a></li>
<li><a href="/healthz">/healthz</a> &middot; <a href="/metrics">/metrics</a></li>
</ul>
</body></html>
"""


def index() -> HTMLResponse:
    """The index page shown when no frontend build exists."""
    return HTMLResponse(INDEX_HTML)
