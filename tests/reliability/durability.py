"""Crash durability: approvals in a loop, killed with SIGKILL at random moments.

Two killers share the checks: :func:`kill_store_worker` (a small process that calls the
store services directly, see :mod:`tests.reliability.store_worker`; fast, so 100 kills
fit in a minute) and :func:`kill_serve` (the real ``throttlelab serve`` process, fed
propose/approve requests over HTTP). After every kill the store is opened afresh, the
integrity check must pass and every approval acknowledged before the kill (a committed
transaction, or a 2xx answer) must be there with the same content hash, version and
approver.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import httpx

from app.store import SYSTEM, check_integrity, content_hash, open_store, paramsets, units, users
from tests.app.store.sample import sample_content
from tests.serving import free_port

ROOT = Path(__file__).resolve().parents[2]
PASSWORD = "correct-horse-battery"


@dataclass
class DurabilityTally:
    """What a kill loop saw."""

    kills: int = 0
    acknowledged: int = 0  # approvals acknowledged before a kill
    lost: int = 0  # acknowledged approvals missing or changed afterwards
    integrity_failures: int = 0
    problems: list[str] = field(default_factory=list)


def _child_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("THROTTLELAB_")}
    env["PYTHONPATH"] = str(ROOT)
    return env


def prepare_store(url: str) -> tuple[int, int, int]:
    """Migrate, create two engineers and a unit; returns (proposer, approver, unit) ids."""
    store = open_store(url)
    try:
        with store.transaction() as session:
            a = users.create_user(session, SYSTEM, "eve", "engineer", PASSWORD)
            b = users.create_user(session, SYSTEM, "emil", "engineer", PASSWORD)
            u = units.register_unit(session, SYSTEM, "ETB-CRASH-1", "bosch-dv-e5", "simulated")
            return a.id, b.id, u.id
    finally:
        store.dispose()


def verify(url: str, acked: dict[int, tuple[str, int, int]], tally: DurabilityTally) -> None:
    """Integrity check and every acknowledged approval unchanged."""
    store = open_store(url, migrate=False)
    try:
        with store.session() as session:
            report = check_integrity(session)
            if not report.ok:
                tally.integrity_failures += 1
                tally.problems += list(report.problems)[:5]
            for set_id, (chash, version, approver) in acked.items():
                try:
                    ps = paramsets.get_set(session, set_id)
                except Exception as exc:  # NotFound
                    tally.lost += 1
                    tally.problems.append(f"set {set_id} missing: {exc}")
                    continue
                same = (
                    ps.content_hash == chash
                    and content_hash(ps.content) == chash
                    and ps.version == version
                    and ps.approved_by_id == approver
                    and ps.status in ("approved", "superseded")
                )
                if not same:
                    tally.lost += 1
                    tally.problems.append(f"set {set_id} changed: {ps.status} {ps.content_hash}")
    finally:
        store.dispose()


def _fork_store_worker(url: str, ack: Path, proposer: int, approver: int, unit_id: int) -> int:
    """Fork a child that runs the store worker's loop (already imported: fast to start)."""
    from tests.reliability import store_worker

    pid = os.fork()
    if pid == 0:  # the child: never returns into the parent's code
        code = 1
        try:
            code = store_worker.main([url, str(ack), str(proposer), str(approver), str(unit_id)])
        finally:
            os._exit(code)
    return pid


def kill_store_worker(url: str, tmp: Path, n_kills: int, seed: int = 1) -> DurabilityTally:
    """Start the store worker, let it run a random moment, SIGKILL it; ``n_kills`` times.

    The worker is a forked child of this process (a separate process with its own
    database connections, killed like any server), so a kill costs milliseconds, not an
    interpreter start-up.
    """
    rng = random.Random(seed)
    proposer, approver, unit_id = prepare_store(url)
    tally = DurabilityTally()
    acked: dict[int, tuple[str, int, int]] = {}
    for i in range(n_kills):
        ack = tmp / f"ack-{i}.txt"
        pid = _fork_store_worker(url, ack, proposer, approver, unit_id)
        deadline = time.monotonic() + 60
        while not (ack.exists() and ack.read_bytes().startswith(b"ready")):
            done, status = os.waitpid(pid, os.WNOHANG)
            if done or time.monotonic() > deadline:
                raise RuntimeError(f"store worker did not start (status {status})")
            time.sleep(0.001)
        time.sleep(rng.uniform(0.0, 0.3))  # a random moment: mid-transaction or between
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        tally.kills += 1
        for line in ack.read_text().splitlines()[1:]:
            parts = line.split()
            if len(parts) == 3:  # a torn last line was never acknowledged
                acked[int(parts[0])] = (parts[1], int(parts[2]), approver)
        verify(url, acked, tally)
    tally.acknowledged = len(acked)
    return tally


def _wait_healthy(base: str, proc: subprocess.Popen[bytes], timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"serve exited with {proc.returncode}")
        try:
            if httpx.get(f"{base}/healthz", timeout=1).status_code == 200:
                return
        except httpx.TransportError:
            pass
        time.sleep(0.05)
    raise RuntimeError("serve did not become healthy")


def _approve_loop(
    client: httpx.Client,
    heads: dict[str, dict[str, str]],
    unit_id: int,
    stop: threading.Event,
    rng: random.Random,
    acked: dict[int, tuple[str, int, int]],
    approver: int,
) -> None:
    """Propose (eve) and approve (emil) until stopped; record every 2xx approval."""
    k = 0
    while not stop.is_set():
        k += 1
        content = sample_content()
        content["dead_zone"]["b_u_v"] = 1.0 + rng.random() * 1e-3
        try:
            made = client.post(
                f"/api/units/{unit_id}/parameter-sets",
                json={"content": content, "comment": f"k{k}"},
                headers=heads["eve"],
            )
            if made.status_code != 201:
                continue
            body = made.json()
            done = client.post(
                f"/api/parameter-sets/{body['id']}/approve",
                json={"comment": "ok"},
                headers={**heads["emil"], "If-Match": body["etag"]},
            )
        except httpx.TransportError:
            return  # killed mid-request: never acknowledged
        if 200 <= done.status_code < 300:
            out = done.json()
            acked[out["id"]] = (out["content_hash"], out["version"], approver)


def kill_serve(
    data_dir: Path, n_kills: int, seed: int = 2, database_url: str | None = None
) -> DurabilityTally:
    """The real ``throttlelab serve``: propose + approve over HTTP, SIGKILL it at random."""
    rng = random.Random(seed)
    data_dir.mkdir(parents=True, exist_ok=True)
    from app.store import sqlite_url

    url = database_url or sqlite_url(data_dir)
    _, approver, unit_id = prepare_store(url)
    tally = DurabilityTally()
    acked: dict[int, tuple[str, int, int]] = {}
    env = _child_env()
    env["THROTTLELAB_JWT_SECRET"] = "crash-test-secret-" + "y" * 40
    for _ in range(n_kills):
        port = free_port()
        base = f"http://127.0.0.1:{port}"
        cmd = [
            sys.executable, "-m", "app.cli", "serve", "--host", "127.0.0.1", "--port",
            str(port), "--data-dir", str(data_dir), "--log-level", "warning",
        ]  # fmt: skip
        if database_url:
            cmd += ["--database-url", database_url]
        proc = subprocess.Popen(
            cmd, cwd=data_dir, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        try:
            _wait_healthy(base, proc)
            stop = threading.Event()
            with httpx.Client(base_url=base, timeout=5) as client:
                heads: dict[str, dict[str, str]] = {}
                for name in ("eve", "emil"):
                    r = client.post("/api/auth/login", json={"name": name, "password": PASSWORD})
                    r.raise_for_status()
                    heads[name] = {"Authorization": f"Bearer {r.json()['access_token']}"}

                worker = threading.Thread(
                    target=_approve_loop,
                    args=(client, heads, unit_id, stop, rng, acked, approver),
                    daemon=True,
                )
                worker.start()
                time.sleep(rng.uniform(0.1, 0.6))
                proc.send_signal(signal.SIGKILL)
                proc.wait()
                stop.set()
                worker.join(10)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        tally.kills += 1
        verify(url, acked, tally)
    tally.acknowledged = len(acked)
    return tally
