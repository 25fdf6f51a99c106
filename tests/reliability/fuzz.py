"""API fuzzing with schemathesis over the whole OpenAPI schema of ``create_app``.

:func:`fuzz_app` loads the app's own schema (``schemathesis.openapi.from_dict``), and for
every operation draws cases from two strategies with a fixed Hypothesis seed:

- *targeted*: path parameters pinned to rows that exist (a registered unit, a proposed
  parameter set, a run, a throw-away user), bodies and queries generated from the
  schema (positive mode), so the request reaches the handler;
- *wild*: everything generated, half positive and half negative (values that break the
  schema), so validation and lookup failures are exercised.

Each case is sent through one Starlette ``TestClient`` (the app's lifespan runs once)
with an admin or an engineer bearer token, and the answer is checked with schemathesis'
``not_a_server_error``, ``response_schema_conformance`` and ``content_type_conformance``.
Failures are collected (not raised) with the exact request, so one run reports them all.
"""

from __future__ import annotations

import json
import tempfile
import time
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import hypothesis
from fastapi import FastAPI
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, Phase
from hypothesis.errors import FlakyStrategyDefinition
from schemathesis import openapi
from schemathesis.checks import (
    content_type_conformance,
    ensure_resource_availability,
    ignored_auth,
    missing_required_header,
    negative_data_rejection,
    not_a_server_error,
    positive_data_acceptance,
    response_headers_conformance,
    response_schema_conformance,
    status_code_conformance,
    unsupported_method,
    use_after_free,
)
from schemathesis.config._checks import PositiveDataAcceptanceConfig
from schemathesis.core.result import Ok
from schemathesis.generation import GenerationMode

PASSWORD = "correct-horse-battery"
CHECKS = [not_a_server_error, response_schema_conformance, content_type_conformance]
#: what a schema-valid request may be answered (see fuzz_app)
POSITIVE_REFUSALS = ("2xx", "3xx", "401", "403", "404", "409", "412", "422", "428", "429", "5xx")
#: every built-in check of schemathesis, status-code conformance and the stateful ones
#: (use after free, resource availability, ignored auth: they re-send through the app)
ALL_CHECKS = [
    *CHECKS,
    status_code_conformance,
    response_headers_conformance,
    negative_data_rejection,
    positive_data_acceptance,
    missing_required_header,
    unsupported_method,
    use_after_free,
    ensure_resource_availability,
    ignored_auth,
]


@dataclass
class FuzzFailure:
    """One answer that failed a check, with the request that caused it."""

    operation: str
    status: int
    check: str
    message: str
    request: str  # method, URL, body (JSON)


@dataclass
class FuzzTally:
    """What a fuzz run sent and saw."""

    requests: int = 0
    http_5xx: int = 0
    schema_violations: int = 0
    operations: int = 0
    by_status: Counter[int] = field(default_factory=Counter)
    per_operation: dict[str, int] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)
    failures: list[FuzzFailure] = field(default_factory=list)
    #: stateful runs Hypothesis ended as inconsistent, started again (see fuzz_stateful)
    restarts: int = 0

    def report(self, limit: int = 20) -> str:
        lines = [
            f"{self.requests} requests over {self.operations} operations, "
            f"{self.http_5xx} 5xx, {self.schema_violations} schema violations; "
            f"statuses {dict(sorted(self.by_status.items()))}"
            + (f"; {self.restarts} stateful run(s) started again" if self.restarts else "")
        ]
        seen: set[tuple[str, str]] = set()
        for f in self.failures:
            if (f.operation, f.check) in seen:
                continue
            seen.add((f.operation, f.check))
            lines.append(f"- {f.operation} -> {f.status} [{f.check}] {f.message[:300]}")
            lines.append(f"    {f.request}")
            if len(seen) >= limit:
                break
        return "\n".join(lines)


@dataclass
class FuzzEnv:
    """An app on a fresh SQLite store, entered, with tokens and ids of existing rows."""

    app: FastAPI
    client: TestClient
    headers: list[dict[str, str]]  # admin, engineer
    ids: dict[str, Any]


def _cheap_hasher() -> Any:
    from pwdlib import PasswordHash
    from pwdlib.hashers.argon2 import Argon2Hasher

    return PasswordHash((Argon2Hasher(time_cost=1, memory_cost=1024, parallelism=1),))


@contextmanager
def fuzz_env(tmp: Path | None = None) -> Iterator[FuzzEnv]:
    """Create the app (lockstep pacing: a connected unit runs only when asked), users,
    a unit, a proposed parameter set and a finished run to aim the targeted cases at."""
    from app import security
    from app.main import create_app
    from app.store import SYSTEM, users
    from tests.app.api.conftest import make_settings
    from tests.app.store.sample import sample_content

    saved = security._hasher
    security._hasher = _cheap_hasher()
    with tempfile.TemporaryDirectory() as scratch:
        root = tmp or Path(scratch)
        app = create_app(make_settings(root, runtime_pacing="lockstep"))
        ids: dict[str, Any] = {}
        with app.state.ctx.store.transaction() as session:
            for name, role in (("ada", "admin"), ("eve", "engineer"), ("emil", "engineer")):
                users.create_user(session, SYSTEM, name, role, PASSWORD)
            ids["user_id"] = users.create_user(
                session, SYSTEM, "fuzz-target", "operator", PASSWORD
            ).id
        try:
            with TestClient(app, raise_server_exceptions=False) as client:
                heads = []
                for name in ("ada", "eve", "emil"):
                    r = client.post("/api/auth/login", json={"name": name, "password": PASSWORD})
                    r.raise_for_status()
                    heads.append({"Authorization": f"Bearer {r.json()['access_token']}"})
                unit = client.post(
                    "/api/units",
                    json={"serial": "ETB-FUZZ-1", "connection_settings": {"address": "nominal"}},
                    headers=heads[1],
                )
                unit.raise_for_status()
                ids["unit_id"] = unit.json()["id"]
                made = client.post(
                    f"/api/units/{ids['unit_id']}/parameter-sets",
                    json={"content": sample_content(), "comment": "fuzz"},
                    headers=heads[1],
                )
                made.raise_for_status()
                ids["set_id"] = made.json()["id"]
                ids["fmt"] = "json"
                token = client.post("/api/tokens", json={"name": "fuzz-token"}, headers=heads[0])
                if token.status_code == 201:
                    ids["token_id"] = token.json()["token"]["id"]
                job = client.post(
                    f"/api/units/{ids['unit_id']}/jobs",
                    json={"kind": "design", "params": {}},
                    headers=heads[1],
                )
                if job.status_code == 202:
                    ids["run_id"] = job.json()["id"]
                yield FuzzEnv(app=app, client=client, headers=heads[:2], ids=ids)
        finally:
            security._hasher = saved


def _request_text(kwargs: dict[str, Any]) -> str:
    body = kwargs.get("json", kwargs.get("content", kwargs.get("data")))
    query = kwargs.get("params") or {}
    text = f"{kwargs.get('method')} {kwargs.get('url')}"
    if query:
        text += f" params={json.dumps(query, default=str)}"
    if body is not None:
        text += f" body={json.dumps(body, default=str)[:400]}"
    return text


def app_schema(env: FuzzEnv) -> Any:
    """The app's own schema, bound to it, with the positive-data statuses below."""
    schema = openapi.from_dict(env.app.openapi())
    schema.app = env.app  # the checks that re-send a request (ignored_auth) go to the app
    schema.config.update(base_url="http://testserver")
    # a schema-valid request the domain refuses is not a defect: SPEC content the JSON
    # schema cannot express (a complete set) is a 422 naming the field, a stale or
    # missing ETag a 412 / 428; lone surrogates in a "string" are refused (422) on purpose
    schema.config.checks.positive_data_acceptance = PositiveDataAcceptanceConfig(
        expected_statuses=[*POSITIVE_REFUSALS]
    )
    return schema


def fuzz_app(
    env: FuzzEnv, examples: int = 14, seed: int = 20240610, checks: list[Any] | None = None
) -> FuzzTally:
    """Fuzz every operation: ``examples`` targeted + ``examples`` wild cases at most each.

    Hypothesis stops early for an operation whose input space is small (e.g. no
    parameters), so the request count is counted, not assumed.
    """
    schema = app_schema(env)
    tally = FuzzTally()
    settings = _settings(max_examples=examples, derandomize=False)
    for k, result in enumerate(schema.get_all_operations()):
        if not isinstance(result, Ok):
            raise AssertionError(f"the app's schema has an invalid operation: {result.err()}")
        op = result.ok()
        label = f"{op.method.upper()} {op.path}"
        tally.operations += 1
        pinned = {p.name: env.ids[p.name] for p in op.path_parameters if p.name in env.ids}
        strategies = [
            op.as_strategy(GenerationMode.POSITIVE, path_parameters=pinned),
            op.as_strategy(GenerationMode.POSITIVE),
            op.as_strategy(GenerationMode.NEGATIVE),
        ]
        sizes = [examples, max(1, examples // 2), max(1, examples // 2)]
        before = tally.requests
        t0 = time.perf_counter()
        for j, (strategy, n) in enumerate(zip(strategies, sizes, strict=True)):
            headers = env.headers[(k + j) % len(env.headers)]

            run = _runner(env, strategy, headers, label, tally, checks or CHECKS, j == 2)
            run = hypothesis.settings(settings, max_examples=n)(run)
            try:
                hypothesis.seed(seed + 97 * k + j)(run)()
            except hypothesis.errors.Unsatisfiable:
                pass  # a negative strategy with nothing to break
        tally.per_operation[label] = tally.requests - before
        tally.seconds[label] = round(time.perf_counter() - t0, 2)
    return tally


def _runner(
    env: FuzzEnv,
    strategy: Any,
    headers: dict[str, str],
    label: str,
    tally: FuzzTally,
    checks: list[Any],
    negative: bool = False,
) -> Any:
    @hypothesis.given(case=strategy)
    def run(case: Any) -> None:
        _send(env, case, headers, label, tally, checks, negative)

    return run


def with_bearer(
    case: Any, sent: dict[str, str] | None, bearer: dict[str, str], negative: bool = False
) -> dict[str, str]:
    """The case's headers with the bearer token, unless the case is negative and left the
    Authorization header out on purpose (then the refusal is what is tested)."""
    out = dict(sent or {})
    meta = getattr(case, "meta", None)
    mode = getattr(getattr(meta, "generation", None), "mode", None)
    negative = negative or mode == GenerationMode.NEGATIVE
    secured = bool(case.operation.definition.raw.get("security"))
    if not (negative and secured and "Authorization" not in out):
        out.update(bearer)
    return out


def _send(
    env: FuzzEnv,
    case: Any,
    headers: dict[str, str],
    label: str,
    tally: FuzzTally,
    checks: list[Any],
    negative: bool = False,
) -> None:
    kwargs = case.as_transport_kwargs(base_url="http://testserver")
    kwargs["headers"] = with_bearer(case, kwargs.get("headers"), headers, negative)
    kwargs.pop("cookies", None)
    response = env.client.request(**kwargs)
    tally.requests += 1
    tally.by_status[response.status_code] += 1
    if response.status_code >= 500:
        tally.http_5xx += 1
    try:
        case.validate_response(response, checks=checks, headers=kwargs["headers"])
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as exc:  # schemathesis' FailureGroup, or one Failure
        group = getattr(exc, "exceptions", [exc])
        for failure in group:
            name = type(failure).__name__
            if name not in ("ServerError",):
                tally.schema_violations += 1
            tally.failures.append(
                FuzzFailure(
                    operation=label,
                    status=response.status_code,
                    check=name,
                    message=str(getattr(failure, "title", "")) + ": " + str(failure)[:500],
                    request=_request_text(kwargs),
                )
            )


def _record(tally: FuzzTally, label: str, status: int, exc: BaseException, request: str) -> None:
    for failure in getattr(exc, "exceptions", [exc]):
        name = type(failure).__name__
        if name != "ServerError":
            tally.schema_violations += 1
        tally.failures.append(
            FuzzFailure(
                operation=label,
                status=status,
                check=name,
                message=str(getattr(failure, "title", "")) + ": " + str(failure)[:500],
                request=request,
            )
        )


def _settings(**run: Any) -> hypothesis.settings:
    """Hypothesis settings of a fuzz run: generation only, no database, no deadline, no
    health checks (the app is slow by design), plus ``run``."""
    return hypothesis.settings(
        database=None,
        deadline=None,
        phases=[Phase.generate],
        suppress_health_check=list(HealthCheck),
        print_blob=False,
        **run,
    )


#: stateful runs started again after Hypothesis found them inconsistent (see below)
STATEFUL_RESTARTS = 3


def fuzz_stateful(
    env: FuzzEnv, scenarios: int = 20, steps: int = 8, checks: list[Any] | None = None
) -> FuzzTally:
    """Schemathesis' stateful run: sequences that follow the schema's OpenAPI links (a
    created unit's id into its routes, a set's id and ETag into its transitions, ...)."""
    from hypothesis.stateful import run_state_machine_as_test
    from schemathesis.core.transport import Response

    schema = app_schema(env)
    tally = FuzzTally()
    headers = env.headers[0]
    used = checks or ALL_CHECKS
    requests: dict[int, str] = {}  # id(case) -> what was sent, for the failure report

    class Workflow(schema.as_state_machine()):  # type: ignore[misc]
        def call(self, case: Any, **kwargs: Any) -> Any:
            sent = case.as_transport_kwargs(base_url="http://testserver")
            sent["headers"] = with_bearer(case, sent.get("headers"), headers)
            sent.pop("cookies", None)
            response = env.client.request(**sent)
            tally.requests += 1
            tally.by_status[response.status_code] += 1
            tally.http_5xx += response.status_code >= 500
            label = f"{case.operation.method.upper()} {case.operation.path}"
            tally.per_operation[label] = tally.per_operation.get(label, 0) + 1
            requests[id(case)] = _request_text(sent)
            return Response.from_any(response)

        def validate_response(self, response: Any, case: Any, *args: Any, **kwargs: Any) -> None:
            label = f"{case.operation.method.upper()} {case.operation.path}"
            try:
                case.validate_response(response, checks=used, headers=headers)
            except (KeyboardInterrupt, SystemExit):
                raise
            except BaseException as exc:
                request = requests.get(id(case), label)
                _record(tally, label, response.status_code, exc, request)

    settings = _settings(max_examples=scenarios, stateful_step_count=steps)
    # The server keeps what each scenario did (a registered unit answers the next
    # scenario's same registration with 409, not 201), so the links a step may follow
    # depend on the scenarios before. Hypothesis, finding that a choice it replays led
    # elsewhere, ends the run as an inconsistent strategy; that says nothing of the
    # server, so the run starts again (fresh choices), a bounded number of times. What
    # the checks found is in the tally either way.
    for attempt in range(STATEFUL_RESTARTS + 1):
        try:
            run_state_machine_as_test(Workflow, settings=settings)
            break
        except FlakyStrategyDefinition:
            if attempt == STATEFUL_RESTARTS:
                raise
            tally.restarts += 1
    tally.operations = len(tally.per_operation)
    return tally
