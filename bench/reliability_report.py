"""Reliability summary: fault injections, crash kills, REST requests, telemetry gaps.

    python bench/reliability_report.py [--quick] [--json]

Runs every SPEC §6 fault injection in lockstep (detection time per kind), a SIGKILL loop
on a store worker approving parameter sets (SQLite; --quick: 10 kills, else 100), every
route against every role on an in-process app (requests and 5xx answers), a schemathesis
fuzz over the whole OpenAPI schema with every schemathesis check (--quick: 3 cases per
operation and strategy, else 14, or --fuzz-examples N; --fuzz-only runs just it), the
refused-command probe (refusals against a faulted, an off and a disconnected unit that
changed state: ``refused_state_changes``), a SIGKILL of a connected unit's worker seen
through the API, the load run of tests/reliability/load.py on a live serve (realtime, 20
WebSocket clients + REST; --quick: 10 s, else 60 s) and a realtime run read from the
telemetry ring (sequence gaps), and the multi-unit jitter of bench/loop_jitter.py --units
with 16 simulated units in one worker group (--quick: 5 s, else 20 s; ``multi_unit_*``:
lateness p50/p99/max over every unit's ticks, the worst unit's p99, overruns and the
longest run of consecutive overruns). Prints JSON with --json, else a table; the summary keys
are ``faults_injected, faults_detected, worst_detection_ms, requests, http_5xx, kills,
approvals_lost, sequence_gaps`` (requests, 5xx, kills and gaps summed over the parts,
which are also given one by one).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import re
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def _faults(quick: bool) -> dict[str, Any]:
    from tests.reliability.faults import SCENARIOS

    names = list(SCENARIOS)
    if quick:
        names = ["sensor1_open", "sensor2_drift", "jam", "bus_timeout", "voltage_limit"]
    worst: dict[str, float] = {}
    detected = 0
    for name in names:
        outcome = SCENARIOS[name]()
        ms = outcome.detection_ms
        if outcome.ok and ms is not None:
            detected += 1
            kind = outcome.expected.lower()
            worst[kind] = max(worst.get(kind, 0.0), ms)
    return {"faults_injected": len(names), "faults_detected": detected, "worst_detection_ms": worst}


def _kills(quick: bool) -> dict[str, Any]:
    from app.store import sqlite_url
    from tests.reliability.durability import kill_store_worker

    with tempfile.TemporaryDirectory() as tmp:
        tally = kill_store_worker(sqlite_url(Path(tmp) / "db"), Path(tmp), 10 if quick else 100)
    return {
        "kills": tally.kills,
        "approvals_acknowledged": tally.acknowledged,
        "approvals_lost": tally.lost,
        "integrity_failures": tally.integrity_failures,
    }


def _requests() -> dict[str, Any]:
    from fastapi.testclient import TestClient

    from app.main import create_app
    from app.store import SYSTEM, users
    from tests.app.api.conftest import make_settings

    n = n5xx = 0
    with tempfile.TemporaryDirectory() as tmp:
        app = create_app(make_settings(Path(tmp)))
        with app.state.ctx.store.transaction() as session:
            for name, role in (("ada", "admin"), ("eve", "engineer"), ("olga", "operator")):
                users.create_user(session, SYSTEM, name, role, "correct-horse-battery")
        with TestClient(app) as client:
            heads: list[dict[str, str]] = [{}]
            for name in ("ada", "eve", "olga"):
                r = client.post(
                    "/api/auth/login", json={"name": name, "password": "correct-horse-battery"}
                )
                heads.append({"Authorization": f"Bearer {r.json()['access_token']}"})
            client.post(
                "/api/units",
                json={"serial": "ETB-R-1", "connection_settings": {"address": "nominal"}},
                headers=heads[2],
            )
            paths = client.get("/openapi.json").json()["paths"]
            for path, item in paths.items():
                url = re.sub(r"\{\w+\}", "1", path)
                for method in item:
                    if method not in ("get", "post", "put", "patch", "delete"):
                        continue
                    if path == "/api/auth/login":
                        continue  # the rate limit would lock the users out
                    for h in heads:
                        bodies: tuple[object, ...] = ({}, {"x": None}, [])
                        for body in bodies:
                            n += 1
                            if client.request(method, url, json=body, headers=h).status_code >= 500:
                                n5xx += 1
    return {"requests": n, "http_5xx": n5xx}


def _gaps(seconds: float) -> dict[str, Any]:
    from app.runtime import DriverSpec, RuntimeConfig, UnitRuntime

    cfg = RuntimeConfig(driver=DriverSpec("simulated", {"seed": 1}), pacing="realtime")
    with UnitRuntime(cfg) as rt:
        reader = rt.reader()
        seq = reader.head
        gaps = 0
        received = 0
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            time.sleep(0.05)
            recs, seq, lost = reader.read_since(seq)
            gaps += lost
            received += recs.size
        h = rt.health()
    return {
        "sequence_gaps": gaps,
        "telemetry_records": received,
        "loop_overruns": h.overruns,
        "loop_lateness_p99_ms": h.lateness_p99_s * 1e3,
    }


def _fuzz(examples: int) -> dict[str, Any]:
    from collections import Counter

    from tests.reliability.fuzz import ALL_CHECKS, fuzz_app, fuzz_env, fuzz_stateful
    from tests.reliability.refusals import probe_refusals

    t0 = time.monotonic()
    with fuzz_env() as env:
        tally = fuzz_app(env, examples=examples, seed=20240610, checks=ALL_CHECKS)
        fuzz_s = time.monotonic() - t0
        refusals = probe_refusals(env)
        stateful = fuzz_stateful(env, scenarios=max(10, examples), steps=8, checks=ALL_CHECKS)
    return {
        "fuzz_examples": examples,
        "fuzz_checks": [c.__name__ for c in ALL_CHECKS],
        "fuzz_requests": tally.requests,
        "fuzz_http_5xx": tally.http_5xx,
        "fuzz_schema_violations": tally.schema_violations,
        "fuzz_failures_by_check": dict(Counter(f.check for f in tally.failures)),
        "fuzz_operations_violating": len({f.operation for f in tally.failures}),
        "fuzz_failures": tally.report(limit=20).splitlines()[1:],
        "fuzz_s": round(fuzz_s, 1),
        "stateful_requests": stateful.requests,
        "stateful_http_5xx": stateful.http_5xx,
        "stateful_failures": stateful.report(limit=20).splitlines()[1:],
        "refused_commands": refusals.refused,
        "refused_state_changes": refusals.state_changes,
        "refused_changed": refusals.changed,
    }


def _worker_kill() -> dict[str, Any]:
    from tests.reliability.worker_kill import kill_in_app

    with tempfile.TemporaryDirectory() as tmp:
        out = kill_in_app(Path(tmp))
    return {
        "worker_kills": 1,
        "worker_kill_ok": out.ok,
        "worker_kill_reported_ms": round(out.reported_after_ms or float("nan"), 1),
        "worker_kill_requests": out.requests,
        "worker_kill_http_5xx": out.http_5xx,
    }


def _load(seconds: float) -> dict[str, Any]:
    from tests.reliability.load import run_load

    out = run_load(seconds, n_ws=20)
    return {
        "load_s": seconds,
        "load_rest_requests": out.rest_requests,
        "load_rest_not_200": out.rest_not_200,
        "load_ws_batches": out.ws_batches,
        "load_recorded_samples": out.recorded_samples,
        "load_sequence_gaps": out.sequence_gaps,
        "load_loop_ticks": out.ticks,
        "load_loop_overruns": out.overruns,
        "load_loop_longest_overrun_run": out.longest_overrun_run,
        "load_loop_lateness_p99_ms": out.lateness_p99_ms,
        "load_loop_lateness_max_ms": out.lateness_max_ms,
        "load_loop_compute_max_ms": out.compute_max_ms,
        "load_watchdog_trips": out.watchdog_trips,
    }


#: the units of the multi-unit jitter section (the issue's target: p99 <= 200 µs and no run
#: of more than 3 overruns with 16 units)
MULTI_UNITS = 16


def _multi_unit(seconds: float) -> dict[str, Any]:
    from bench.loop_jitter import measure_units

    rows = measure_units(MULTI_UNITS, seconds)
    overall, units = rows[-1], rows[:-1]
    return {
        "multi_unit_units": MULTI_UNITS,
        "multi_unit_s": seconds,
        "multi_unit_ticks": overall.ticks,
        "multi_unit_lateness_p50_us": round(overall.p50_s * 1e6, 1),
        "multi_unit_lateness_p99_us": round(overall.p99_s * 1e6, 1),
        "multi_unit_lateness_max_us": round(overall.max_s * 1e6, 1),
        "multi_unit_worst_unit_p99_us": round(max(r.p99_s for r in units) * 1e6, 1),
        "multi_unit_overruns": overall.overruns,
        "multi_unit_longest_overrun_run": overall.longest_run,
        "multi_unit_faults": overall.faults,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a small run (a minute or two)")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument(
        "--fuzz-examples", type=int, default=None, metavar="N",
        help="schemathesis cases per operation and strategy (default 3 with --quick, else 14)",
    )  # fmt: skip
    parser.add_argument(
        "--fuzz-only", action="store_true",
        help="only the schemathesis run (all checks) and the refused-command probe",
    )  # fmt: skip
    args = parser.parse_args(argv)
    examples = args.fuzz_examples or (3 if args.quick else 14)
    # with --json, standard output carries the JSON alone: what the parts print (viser's
    # banner, the multi-unit table) goes to standard error
    quiet = contextlib.redirect_stdout(sys.stderr) if args.json else contextlib.nullcontext()
    if args.fuzz_only:
        with quiet:
            fuzz_out = _fuzz(examples)
        print(json.dumps(fuzz_out, indent=2) if args.json else fuzz_out)
        return 0
    t0 = time.monotonic()
    out: dict[str, Any] = {}
    with quiet:
        out.update(_faults(args.quick))
        roles = _requests()
        out.update(_kills(args.quick))
        gaps = _gaps(3.0 if args.quick else 20.0)
        fuzz = _fuzz(examples)
        kill = _worker_kill()
        load = _load(10.0 if args.quick else 60.0)
        multi = _multi_unit(5.0 if args.quick else 20.0)
    out["requests"] = (
        roles["requests"] + fuzz["fuzz_requests"] + kill["worker_kill_requests"]
        + load["load_rest_requests"]
    )  # fmt: skip
    out["http_5xx"] = (
        roles["http_5xx"] + fuzz["fuzz_http_5xx"] + kill["worker_kill_http_5xx"]
        + load["load_rest_not_200"]  # every load route answers 200: an upper bound
    )  # fmt: skip
    out["kills"] += kill["worker_kills"]
    out["sequence_gaps"] = gaps["sequence_gaps"] + load["load_sequence_gaps"]
    out.update({f"roles_{k}": v for k, v in roles.items()})
    out.update({k: v for k, v in gaps.items() if k != "sequence_gaps"})
    out.update(fuzz)
    out.update(kill)
    out.update(load)
    out.update(multi)
    out["elapsed_s"] = round(time.monotonic() - t0, 1)
    summary = ("faults_injected", "faults_detected", "worst_detection_ms", "requests",
               "http_5xx", "kills", "approvals_lost", "sequence_gaps")  # fmt: skip
    out = {**{k: out[k] for k in summary}, **out}
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    for key, value in out.items():
        if isinstance(value, dict):
            for kind, ms in value.items():
                print(f"  {key}[{kind}]".ljust(44), f"{ms:.1f}")
        else:
            print(f"  {key}".ljust(44), value)
    return 0


if __name__ == "__main__":
    sys.exit(main())
