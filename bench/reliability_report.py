"""Reliability summary: fault injections, crash kills, REST requests, telemetry gaps.

    python bench/reliability_report.py [--quick] [--json]

Runs every SPEC §6 fault injection in lockstep (detection time per kind), a SIGKILL loop
on a store worker approving parameter sets (SQLite; --quick: 10 kills, else 100), every
route against every role on an in-process app (requests and 5xx answers), and a
realtime run read from the telemetry ring (sequence gaps). Prints JSON with --json,
else a table.
"""

from __future__ import annotations

import argparse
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a small run (a minute or two)")
    parser.add_argument("--json", action="store_true", help="print JSON")
    args = parser.parse_args(argv)
    t0 = time.monotonic()
    out: dict[str, Any] = {}
    out.update(_faults(args.quick))
    out.update(_requests())
    out.update(_kills(args.quick))
    out.update(_gaps(3.0 if args.quick else 20.0))
    out["elapsed_s"] = round(time.monotonic() - t0, 1)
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
