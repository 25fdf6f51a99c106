"""The FastAPI application: ``create_app(settings)``.

``create_app`` opens (and migrates) the store, loads the JWT secret, creates the demo
users and the start-up simulated units when the settings ask for them, and wires the
routes, the error handlers and the metrics middleware. The frontend build in
``settings.frontend_dir`` is served at ``/`` when it exists; otherwise ``/`` is a small
page linking the API docs.
"""

from __future__ import annotations

import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from fastapi import APIRouter, FastAPI
from fastapi.routing import APIRoute
from fastapi.staticfiles import StaticFiles
from starlette.concurrency import run_in_threadpool

from app import security
from app.api import errors
from app.api.deps import IF_MATCH_REQUIRED
from app.api.guard import RequestGuard
from app.api.middleware import RequestMetrics, SecurityHeaders
from app.api.routes import (
    admin,
    auth,
    jobs,
    live,
    parameter_sets,
    rules,
    runs,
    service,
    traces,
    units,
    users,
    viz,
)
from app.config import Settings
from app.services import bootstrap, health
from app.services import units as unit_services
from app.services.context import AppContext
from app.services.limiter import LoginLimiter
from app.store import Store, StoreError, open_store

log = logging.getLogger("app")

API_DESCRIPTION = (
    "ThrottleLab: calibration workbench for electronic throttle bodies. "
    "Authenticate with `POST /api/auth/login` (JWT) or an API token from `POST /api/tokens`, "
    "then send `Authorization: Bearer <token>`."
)


def build_context(settings: Settings, store: Store | None = None) -> AppContext:
    """Open the store and load the secret; run the start-up chores the settings ask for."""
    store = store or open_store(settings.resolved_database_url())
    secret = settings.jwt_secret or security.load_or_create_secret(settings.data_dir)
    ctx = AppContext(
        settings=settings,
        store=store,
        jwt_secret=secret,
        limiter=LoginLimiter(settings.login_max_failures, settings.login_window_s),
    )
    report = health.integrity_report(ctx)  # at start-up: problems are logged as errors
    log.info(
        "store integrity: %s (%d sets, %d audit events)",
        "ok" if report.ok else f"{len(report.problems)} problem(s)",
        report.sets_checked,
        report.events_checked,
    )
    if settings.demo:
        ctx.demo_credentials = bootstrap.ensure_demo_users(ctx)
    if settings.sim_units:
        created = unit_services.ensure_sim_units(ctx, settings.sim_units)
        if created:
            log.info("registered simulated units %s", ", ".join(created))
    return ctx


def _connect_sim_units(ctx: AppContext) -> None:
    """Start the workers of the start-up simulated units (failures are logged, not fatal)."""
    for unit_id in unit_services.sim_unit_ids(ctx, ctx.settings.sim_units):
        try:
            ctx.live.connect(unit_id)
            log.info("unit %s connected (%s pacing)", unit_id, ctx.settings.runtime_pacing)
        except StoreError as exc:
            log.error("unit %s: not connected at start-up: %s", unit_id, exc)


def _start_view(ctx: AppContext) -> Any:
    """The viser 3D view on its own port, fed from the units' telemetry (app.viz)."""
    from app.viz import start_view

    def describe(unit_id: int) -> tuple[str, float | None]:
        """The unit's serial and the limp-home its approved set measured (if any)."""
        from app.services.runtime import measured_limp_home_deg

        unit = unit_services.get(ctx, unit_id)
        with ctx.store.session() as session:
            return unit.serial, measured_limp_home_deg(session, unit_id)

    s = ctx.settings
    return start_view(s.host, s.viser_port, ctx.live, describe, enabled=s.viser_enabled)


def _docstrings_as_summaries(router: APIRouter) -> None:
    """Use each route's one-line docstring as its OpenAPI summary."""
    for route in router.routes:
        if isinstance(route, APIRoute) and route.summary is None and route.description:
            route.summary = route.description.strip().splitlines()[0].rstrip(".")


#: answers a route gives beyond the ones its rules below imply: (method, path) -> codes
EXTRA_ANSWERS: dict[tuple[str, str], tuple[int, ...]] = {
    ("POST", "/api/users"): (409,),
    ("PATCH", "/api/users/{user_id}"): (409,),
    ("POST", "/api/units"): (409,),
    ("PATCH", "/api/units/{unit_id}"): (409,),
    ("POST", "/api/units/{unit_id}/connect"): (409, 503),
    ("POST", "/api/units/{unit_id}/disconnect"): (409,),
    ("POST", "/api/units/{unit_id}/mode"): (409, 503),
    ("POST", "/api/units/{unit_id}/step"): (409, 503),
    ("POST", "/api/units/{unit_id}/voltage"): (409, 503),
    ("POST", "/api/units/{unit_id}/reset-fault"): (409, 503),
    ("POST", "/api/units/{unit_id}/parameter-sets"): (409,),
    ("POST", "/api/units/{unit_id}/parameter-sets/import"): (409,),
    ("POST", "/api/runs/{run_id}/propose"): (409,),
    ("POST", "/api/tokens"): (404,),  # user_id names no user
    ("PUT", "/api/viz/3d/unit"): (404,),  # unit_id names no unit
    ("POST", "/api/units/{unit_id}/jobs"): (503,),
    ("POST", "/api/parameter-sets/{set_id}/activate"): (503,),
}
#: secured reads that need more than the lowest role
_ROLE_READS = {"/api/users", "/api/tokens", "/api/admin/integrity"}
_ANSWER_TEXT = {
    400: "the body could not be read (e.g. a bad Content-Length)",
    412: "the If-Match ETag is not the set's current one",
    428: "the If-Match header is missing",
    401: "no valid bearer token",
    403: "the caller's role may not do this",
    404: "no such row",
    409: "conflicts with the current state (the detail says which)",
    413: "the body is larger than the server accepts",
    422: "a bad field (the detail names it)",
    503: "the unit's worker or the database did not answer",
}


#: OpenAPI links: what a created row's id (or ETag) opens next, for clients and for
#: schemathesis' stateful runs. (method, path, status) -> [(target method, target path,
#: {parameter: runtime expression})]
_UNIT = {"unit_id": "$response.body#/id"}
_SET = {"set_id": "$response.body#/id"}
_SET_ETAG = {**_SET, "header.If-Match": "$response.body#/etag"}
_RUN = {"run_id": "$response.body#/id"}
LINKS: dict[tuple[str, str, str], list[tuple[str, str, dict[str, str]]]] = {
    ("POST", "/api/units", "201"): [
        ("GET", "/api/units/{unit_id}", _UNIT),
        ("PATCH", "/api/units/{unit_id}", _UNIT),
        ("GET", "/api/units/{unit_id}/status", _UNIT),
        ("POST", "/api/units/{unit_id}/connect", _UNIT),
        ("GET", "/api/units/{unit_id}/parameter-sets", _UNIT),
        ("POST", "/api/units/{unit_id}/parameter-sets", _UNIT),
        ("GET", "/api/units/{unit_id}/history", _UNIT),
        ("POST", "/api/units/{unit_id}/jobs", _UNIT),
    ],
    ("POST", "/api/units/{unit_id}/parameter-sets", "201"): [
        ("GET", "/api/parameter-sets/{set_id}", _SET),
        ("GET", "/api/parameter-sets/{set_id}/diff", _SET),
        ("GET", "/api/parameter-sets/{set_id}/history", _SET),
        ("POST", "/api/parameter-sets/{set_id}/propose", _SET_ETAG),
        ("POST", "/api/parameter-sets/{set_id}/approve", _SET_ETAG),
        ("POST", "/api/parameter-sets/{set_id}/reject", _SET_ETAG),
        ("POST", "/api/parameter-sets/{set_id}/activate", _SET),
    ],
    ("POST", "/api/users", "201"): [
        ("PATCH", "/api/users/{user_id}", {"user_id": "$response.body#/user/id"}),
    ],
    ("POST", "/api/tokens", "201"): [
        ("DELETE", "/api/tokens/{token_id}", {"token_id": "$response.body#/token/id"}),
    ],
    ("POST", "/api/units/{unit_id}/jobs", "202"): [
        ("GET", "/api/jobs/{run_id}", _RUN),
        ("POST", "/api/jobs/{run_id}/cancel", _RUN),
        ("GET", "/api/jobs/{run_id}/result", _RUN),
        ("GET", "/api/runs/{run_id}", _RUN),
    ],
}


def _operation_ref(method: str, path: str) -> str:
    return "#/paths/" + path.replace("~", "~0").replace("/", "~1") + "/" + method.lower()


def document_links(schema: dict[str, Any]) -> None:
    """Add :data:`LINKS` to the responses they start from."""
    paths = schema.get("paths", {})
    for (method, path, status_code), targets in LINKS.items():
        response = paths.get(path, {}).get(method.lower(), {}).get("responses", {})
        if status_code not in response:
            continue
        links = response[status_code].setdefault("links", {})
        for target_method, target_path, parameters in targets:
            if target_method.lower() not in paths.get(target_path, {}):
                continue
            name = f"{target_method.lower()}_{target_path.strip('/').replace('/', '_')}"
            name = name.replace("{", "").replace("}", "").replace("-", "_")
            links[name] = {
                "operationRef": _operation_ref(target_method, target_path),
                "parameters": dict(parameters),
            }


def document_answers(method: str, path: str, op: dict[str, Any]) -> None:
    """Add the error answers an operation can give to its OpenAPI ``responses``.

    Rules: a secured operation answers 401, and 403 when it writes or reads what only a
    higher role may; one with path parameters 404; one with a body 400, 413 and 422
    (the request guard); plus :data:`EXTRA_ANSWERS`. Each is an ``ErrorOut``.
    """
    codes: set[int] = set(EXTRA_ANSWERS.get((method, path), ()))
    if op.get("security"):
        codes.add(401)
        if method != "GET" or path in _ROLE_READS:
            codes.add(403)
    if "{" in path or any(
        p.get("in") == "query" and str(p.get("name", "")).endswith("_id")
        for p in op.get("parameters", ())
    ):
        codes.add(404)  # an unknown id in the path or in a filter
    for param in op.get("parameters", ()):
        if param.get("in") == "header" and param.get("name") == "if-match":
            codes.add(412)
            if param.get("description") == IF_MATCH_REQUIRED:
                param["required"] = True  # a missing one is a 428 naming it
                codes.add(428)
    if "requestBody" in op:
        codes.update((400, 413, 422))
    responses = op.setdefault("responses", {})
    error = {"application/json": {"schema": {"$ref": "#/components/schemas/ErrorOut"}}}
    for code in sorted(codes):
        if str(code) not in responses:
            responses[str(code)] = {"description": _ANSWER_TEXT[code], "content": error}


def _document_both_422_shapes(app: FastAPI) -> None:
    """Every 422 is documented as either shape it can take: FastAPI's request-validation
    list (``HTTPValidationError``) or a domain check's ``ErrorOut`` naming the field."""
    from fastapi.openapi.utils import get_openapi

    from app.api.schemas import ErrorOut

    def openapi() -> dict[str, Any]:
        if app.openapi_schema:
            return app.openapi_schema
        schema = get_openapi(
            title=app.title, version=app.version, description=app.description, routes=app.routes
        )
        components = schema.setdefault("components", {}).setdefault("schemas", {})
        components.setdefault(
            "ErrorOut", ErrorOut.model_json_schema(ref_template="#/components/schemas/{model}")
        )
        either = {
            "anyOf": [
                {"$ref": "#/components/schemas/HTTPValidationError"},
                {"$ref": "#/components/schemas/ErrorOut"},
            ]
        }
        needs_validation_error = False
        for path, item in schema.get("paths", {}).items():
            for method, op in item.items():
                if not isinstance(op, dict):
                    continue
                document_answers(method.upper(), path, op)
                if "422" not in op.get("responses", {}):
                    continue
                op["responses"]["422"]["content"] = {"application/json": {"schema": either}}
                needs_validation_error = True
        document_links(schema)
        if needs_validation_error and "HTTPValidationError" not in components:
            from fastapi.openapi.utils import (
                validation_error_definition,
                validation_error_response_definition,
            )

            components["ValidationError"] = validation_error_definition
            components["HTTPValidationError"] = validation_error_response_definition
        app.openapi_schema = schema
        return schema

    app.openapi = openapi  # type: ignore[method-assign]


def create_app(settings: Settings | None = None, *, store: Store | None = None) -> FastAPI:
    """The ThrottleLab application for ``settings`` (default: from the environment)."""
    settings = settings or Settings()
    ctx = build_context(settings, store)

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        if settings.connect_sim_units and settings.sim_units:
            await run_in_threadpool(_connect_sim_units, ctx)
        app.state.viz = await run_in_threadpool(_start_view, ctx)
        try:
            yield
        finally:
            app.state.viz.stop()
            ctx.live.close_all()
            ctx.store.dispose()

    docs = settings.docs_enabled
    app = FastAPI(
        title="ThrottleLab",
        description=API_DESCRIPTION,
        version="0.1",
        lifespan=lifespan,
        docs_url="/docs" if docs else None,
        redoc_url="/redoc" if docs else None,
    )
    app.state.ctx = ctx
    errors.install(app)
    routers = (
        auth, users, units, live, parameter_sets, runs, service, jobs, traces, viz, admin, rules
    )  # fmt: skip
    for module in routers:
        _docstrings_as_summaries(module.router)
        app.include_router(module.router)
    app.add_middleware(RequestGuard, max_body_bytes=settings.max_body_bytes)
    app.add_middleware(RequestMetrics, metrics=ctx.metrics)
    app.add_middleware(SecurityHeaders)
    _document_both_422_shapes(app)
    frontend = settings.frontend_dir
    if frontend.is_dir() and (frontend / "index.html").is_file():
        app.mount("/", StaticFiles(directory=frontend, html=True), name="frontend")
    else:
        app.add_api_route("/", service.index, include_in_schema=False)
    return app
