"""``throttlelab serve`` as a real process on loopback: demo users, a simulated unit, REST."""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

import httpx
import pytest

from app.cli import main
from tests.serving import free_port, serving

ROOT = Path(__file__).resolve().parents[3]


def test_serve_demo_with_a_simulated_unit(tmp_path: Path) -> None:
    port = free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("THROTTLELAB_")}
    env["PYTHONPATH"] = str(ROOT)
    command = [
        sys.executable, "-m", "app.cli", "serve", "--host", "127.0.0.1", "--port", str(port),
        "--data-dir", str(tmp_path / "data"), "--demo", "--sim-units", "1",
        "--log-level", "warning",
    ]  # fmt: skip
    with serving(command, port=port, cwd=tmp_path, env=env) as (base, output):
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
