"""``throttlelab serve`` as a real process on loopback: demo users, a simulated unit, REST."""

from __future__ import annotations

import os
import queue
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx
import pytest

from app.cli import main

ROOT = Path(__file__).resolve().parents[3]


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
        return port


def _reader(stream: object, lines: queue.Queue[str]) -> None:
    for line in iter(stream.readline, ""):  # type: ignore[attr-defined]
        lines.put(line)


def test_serve_demo_with_a_simulated_unit(tmp_path: Path) -> None:
    port = _free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("THROTTLELAB_")}
    env["PYTHONPATH"] = str(ROOT)
    command = [
        sys.executable, "-m", "app.cli", "serve", "--host", "127.0.0.1", "--port", str(port),
        "--data-dir", str(tmp_path / "data"), "--demo", "--sim-units", "1",
        "--log-level", "warning",
    ]  # fmt: skip
    server = subprocess.Popen(
        command,
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines: queue.Queue[str] = queue.Queue()
    threading.Thread(target=_reader, args=(server.stdout, lines), daemon=True).start()
    output: list[str] = []
    try:
        base = f"http://127.0.0.1:{port}"
        deadline = time.monotonic() + 60
        healthy = False
        while time.monotonic() < deadline and not healthy:
            assert server.poll() is None, "server exited:\n" + "".join(output)
            try:
                while True:
                    output.append(lines.get_nowait())
            except queue.Empty:
                pass
            try:
                healthy = httpx.get(f"{base}/healthz", timeout=1).status_code == 200
            except httpx.TransportError:
                time.sleep(0.2)
        assert healthy, "no /healthz within 60 s:\n" + "".join(output)
        text = "".join(output)
        assert f"http://127.0.0.1:{port}" in text
        found = dict(re.findall(r"^\s+\w+\s+(demo-\w+)\s+(\S+)$", text, re.MULTILINE))
        assert set(found) == {"demo-admin", "demo-engineer", "demo-operator"}, text
        with httpx.Client(base_url=base, timeout=10) as client:
            login = client.post(
                "/api/auth/login",
                json={"name": "demo-engineer", "password": found["demo-engineer"]},
            )
            assert login.status_code == 200, login.text
            auth = {"Authorization": f"Bearer {login.json()['access_token']}"}
            units = client.get("/api/units", headers=auth).json()
            assert [(u["serial"], u["connection_settings"]["address"]) for u in units] == [
                ("SIM-0001", "nominal")
            ]
            status = client.get(f"/api/units/{units[0]['id']}/status", headers=auth).json()
            assert (status["connected"], status["alive"], status["mode"]) == (True, True, "off")
            made = client.post(
                "/api/units",
                json={"serial": "ETB-LIVE", "connection_settings": {"address": "spread:2:1"}},
                headers=auth,
            )
            assert made.status_code == 201, made.text
            assert client.get("/api/units", headers=auth).json()[-1]["serial"] == "ETB-LIVE"
            root = client.get("/").text
            # the dashboard when it has been built, else the index page linking /docs
            built = (Path(__file__).resolve().parents[3] / "frontend/dist/index.html").is_file()
            assert ('<div id="root">' in root) if built else ("docs" in root)
    finally:
        server.send_signal(signal.SIGINT)
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
    assert server.returncode == 0
    assert (tmp_path / "data" / "throttlelab.db").exists()


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (["serve", "--port", "70000"], "--port"),
        (["serve", "--sim-units", "many"], "--sim-units"),
    ],
)
def test_serve_refuses_bad_arguments(
    argv: list[str], named: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as stopped:
        main(argv)
    assert stopped.value.code == 2
    assert named in capsys.readouterr().err
