"""The container files, checked without a Docker engine, and their command run on the host.

What an engine would add (image build, user/volume permissions, the HEALTHCHECK timing,
compose networking to PostgreSQL) is out of reach here; see the closing note of issue 9.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from contextlib import AbstractContextManager
from pathlib import Path

import httpx
import pytest
from pydantic_settings import BaseSettings
from sqlalchemy.engine import make_url

from app.cli import build_parser
from app.commands import serve as serve_command
from app.config import Settings
from tests.docker.container import (
    COMPOSE,
    ROOT,
    compose_environment,
    copy_arguments,
    dockerfile_env,
    dockerignore_patterns,
    exec_form,
    ignored,
    load_compose,
    parse_dockerfile,
)
from tests.serving import free_port, serving

DOCKERFILE = parse_dockerfile()
COMPOSE_FILE = load_compose()
SERVICES = COMPOSE_FILE["services"]
APP_STAGE = DOCKERFILE.stages[-1]
APP_SERVICES = [name for name, s in SERVICES.items() if "build" in s]
PREFIX = str(Settings.model_config.get("env_prefix", ""))
# variables the image sets for third-party code, not for the app
THIRD_PARTY_ENV = {
    "PYTHONDONTWRITEBYTECODE",
    "PYTHONUNBUFFERED",
    "PIP_NO_CACHE_DIR",
    "PIP_DISABLE_PIP_VERSION_CHECK",
    "NUMBA_CACHE_DIR",
}
POSTGRES_IMAGE_ENV = {"POSTGRES_USER", "POSTGRES_PASSWORD", "POSTGRES_DB"}


def _build_context() -> Path:
    context = (COMPOSE.parent / SERVICES[APP_SERVICES[0]]["build"]["context"]).resolve()
    for name in APP_SERVICES:
        build = SERVICES[name]["build"]
        assert (COMPOSE.parent / build["context"]).resolve() == context
        assert (context / build["dockerfile"]).resolve() == ROOT / "docker" / "Dockerfile"
    return context


def _cmd() -> list[str]:
    (cmd,) = DOCKERFILE.of("CMD", APP_STAGE)
    return exec_form(cmd.text)


def _exposed_port() -> int:
    (expose,) = DOCKERFILE.of("EXPOSE", APP_STAGE)
    return int(expose.text.split("/")[0])


def _healthcheck_code() -> str:
    (check,) = DOCKERFILE.of("HEALTHCHECK", APP_STAGE)
    argv = exec_form(check.text[check.text.index("CMD ") + 4 :])
    assert argv[:2] == ["python", "-c"], argv
    return argv[2]


# ---- static checks -------------------------------------------------------------------------


def test_every_copy_source_is_in_the_build_context() -> None:
    context = _build_context()
    assert context == ROOT
    patterns = dockerignore_patterns()
    checked = 0
    for copy in DOCKERFILE.of("COPY"):
        flags, sources, _ = copy_arguments(copy.text)
        if "from" in flags:
            continue  # checked in the next test
        for source in sources:
            path = context / source
            assert path.exists(), f"COPY {source}: not in the build context {context}"
            assert not ignored(source.rstrip("/"), patterns), f"COPY {source}: .dockerignored"
            checked += 1
    assert checked >= 5
    # what the context leaves out really is left out, and the sources stay in
    assert ignored(".venv/bin/python", patterns)
    assert ignored("frontend/node_modules/react/index.js", patterns)
    assert ignored("core/plant/__pycache__/dynamics.cpython-311.pyc", patterns)
    assert not ignored("core/plant/dynamics.py", patterns)
    assert not ignored("hardware/can/throttle.dbc", patterns)
    assert not ignored("app/store/migrations/versions/0001_initial.py", patterns)


def test_the_frontend_stage_produces_what_the_app_stage_copies() -> None:
    copies = [c for c in DOCKERFILE.of("COPY", APP_STAGE) if "from" in copy_arguments(c.text)[0]]
    assert len(copies) == 1
    flags, (source,), destination = copy_arguments(copies[0].text)
    stage = flags["from"]
    assert stage in DOCKERFILE.stages[:-1] and stage != APP_STAGE
    (workdir,) = DOCKERFILE.of("WORKDIR", stage)
    runs = " && ".join(r.text for r in DOCKERFILE.of("RUN", stage))
    assert "npm ci" in runs and "npm run build" in runs
    package = json.loads((ROOT / "frontend" / "package.json").read_text())
    assert "build" in package["scripts"]
    assert (ROOT / "frontend" / "package-lock.json").exists()  # npm ci needs it
    # vite's outDir (relative to the stage's WORKDIR) is what the app stage copies
    vite = (ROOT / "frontend" / "vite.config.ts").read_text()
    out_dir = re.search(r"outDir:\s*\"([^\"]+)\"", vite)
    assert (
        source.rstrip("/")
        == f"{workdir.text.rstrip('/')}/{out_dir.group(1) if out_dir else 'dist'}"
    )
    # the app is told where the copy lands (the installed package would look in site-packages)
    env = dockerfile_env(DOCKERFILE, APP_STAGE)
    assert env[f"{PREFIX}FRONTEND_DIR"].rstrip("/") == destination.rstrip("/")
    # a local build by scripts/frontend.sh, when there is one, has the page the app serves
    local = ROOT / "frontend" / "dist"
    if local.exists():
        assert (local / "index.html").exists()


def test_the_command_is_a_serve_invocation_the_cli_accepts() -> None:
    cmd = _cmd()
    assert cmd[:2] == ["throttlelab", "serve"], cmd
    args = build_parser().parse_args(cmd[1:])
    assert args.func is serve_command._serve
    settings = serve_command._settings(args)
    assert settings.host == "0.0.0.0"  # reachable through the published port
    assert settings.port == _exposed_port()
    assert settings.sim_units >= 1 and settings.demo and settings.connect_sim_units
    for name in APP_SERVICES:
        container_ports = [int(str(p).rsplit(":", 1)[-1]) for p in SERVICES[name]["ports"]]
        assert container_ports == [settings.port], name
        assert "command" not in SERVICES[name]  # the image's CMD is the one checked here
    assert _console_scripts()["throttlelab"] == "app.cli:main"


def _console_scripts() -> dict[str, str]:
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    return dict(project["scripts"])


def _check_app_env(env: dict[str, str], monkeypatch: pytest.MonkeyPatch) -> Settings:
    for key in [k for k in os.environ if k.startswith(PREFIX)]:
        monkeypatch.delenv(key)
    fields = set(Settings.model_fields)
    for key, value in env.items():
        if key in THIRD_PARTY_ENV:
            continue
        assert key.startswith(PREFIX), f"{key}: not a {PREFIX}* variable the app reads"
        assert key[len(PREFIX) :].lower() in fields, f"{key}: no such setting in app.config"
        monkeypatch.setenv(key, value)
    settings = Settings()
    for key, value in env.items():
        if key.startswith(PREFIX):
            got = getattr(settings, key[len(PREFIX) :].lower())
            assert str(got) == value, (key, got)
    return settings


def test_every_environment_variable_is_one_the_app_reads(monkeypatch: pytest.MonkeyPatch) -> None:
    assert issubclass(Settings, BaseSettings)
    image_env = dockerfile_env(DOCKERFILE, APP_STAGE)
    _check_app_env(image_env, monkeypatch)
    volumes = [v.text for v in DOCKERFILE.of("VOLUME", APP_STAGE)]
    assert volumes and image_env[f"{PREFIX}DATA_DIR"] in " ".join(volumes)
    for name in APP_SERVICES:
        env = compose_environment(SERVICES[name])
        settings = _check_app_env({**image_env, **env}, monkeypatch)
        data_dir = str(settings.data_dir)
        mounts = [str(v).split(":")[1] for v in SERVICES[name]["volumes"]]
        assert data_dir in mounts, f"{name}: the data directory {data_dir} is not a volume"
        assert str(SERVICES[name]["volumes"][0]).split(":")[0] in COMPOSE_FILE["volumes"]


def test_the_postgres_profile_points_the_app_at_its_database() -> None:
    postgres = SERVICES["postgres"]
    assert postgres["image"] == "postgres:16" and postgres["profiles"] == ["postgres"]
    pg_env = compose_environment(postgres)
    assert set(pg_env) <= POSTGRES_IMAGE_ENV
    assert "pg_isready" in " ".join(postgres["healthcheck"]["test"])
    users = [n for n in APP_SERVICES if f"{PREFIX}DATABASE_URL" in compose_environment(SERVICES[n])]
    assert len(users) == 1
    service = SERVICES[users[0]]
    assert service["profiles"] == ["postgres"]
    assert service["depends_on"] == {"postgres": {"condition": "service_healthy"}}
    url = make_url(compose_environment(service)[f"{PREFIX}DATABASE_URL"])
    assert url.drivername == "postgresql+psycopg"
    assert (url.host, url.port) == ("postgres", 5432)
    assert (url.username, url.password, url.database) == (
        pg_env["POSTGRES_USER"],
        pg_env["POSTGRES_PASSWORD"],
        pg_env["POSTGRES_DB"],
    )
    import psycopg  # the driver the URL names is a dependency of the project

    assert psycopg.__version__
    # the default service keeps SQLite: no database URL there
    assert f"{PREFIX}DATABASE_URL" not in compose_environment(SERVICES["app"])
    assert "profiles" not in SERVICES["app"]


def test_the_image_runs_as_a_non_root_user_with_a_healthcheck_on_healthz() -> None:
    (user,) = DOCKERFILE.of("USER", APP_STAGE)
    assert user.text not in ("root", "0") and not user.text.startswith("0:")
    assert any(user.text in r.text for r in DOCKERFILE.of("RUN", APP_STAGE))  # created
    code = _healthcheck_code()
    assert f"http://127.0.0.1:{_exposed_port()}/healthz" in code
    assert "urllib" in code and "curl" not in code


# ---- the image's command on the host ----------------------------------------------------


def _host_command(port: int) -> list[str]:
    """The CMD with loopback and a free port, run by this environment's console script."""
    cmd = _cmd()
    cmd[cmd.index("--host") + 1] = "127.0.0.1"
    cmd[cmd.index("--port") + 1] = str(port)
    script = Path(sys.executable).with_name(cmd[0])
    assert script.exists(), f"no {cmd[0]} console script beside {sys.executable}"
    return [str(script), *cmd[1:], "--log-level", "warning"]


def _host_env(tmp_path: Path) -> dict[str, str]:
    """The image's and the compose service's environment, with the paths moved to the host."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(PREFIX)}
    image = {**dockerfile_env(DOCKERFILE, APP_STAGE), **compose_environment(SERVICES["app"])}
    for key, value in image.items():
        if key == f"{PREFIX}DATA_DIR":
            env[key] = str(tmp_path / "data")
        elif key == f"{PREFIX}FRONTEND_DIR":
            env[key] = str(ROOT / "frontend" / "dist")
        elif key not in THIRD_PARTY_ENV:
            env[key] = value
    env["PYTHONPATH"] = str(ROOT)
    return env


def _server(tmp_path: Path) -> AbstractContextManager[tuple[str, list[str]]]:
    port = free_port()
    # the image's WORKDIR is the data directory, not the sources
    return serving(_host_command(port), port=port, cwd=tmp_path, env=_host_env(tmp_path), wait_s=90)


def _healthcheck(port: int) -> int:
    code = _healthcheck_code().replace("127.0.0.1:8000", f"127.0.0.1:{port}")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=30).returncode


@pytest.mark.slow  # ~35 s on the loaded 2-core machine: start-up, JIT, the worker
def test_the_image_command_serves_healthz_and_steps_the_simulated_unit(tmp_path: Path) -> None:
    with _server(tmp_path) as (base, output):
        port = int(base.rsplit(":", 1)[1])
        assert _healthcheck(port) == 0  # the image's HEALTHCHECK command, verbatim
        text = "".join(output)
        found = dict(re.findall(r"^\s+\w+\s+(demo-\w+)\s+(\S+)$", text, re.MULTILINE))
        assert "demo-operator" in found, text
        with httpx.Client(base_url=base, timeout=10) as client:
            login = client.post(
                "/api/auth/login",
                json={"name": "demo-operator", "password": found["demo-operator"]},
            )
            assert login.status_code == 200, login.text
            auth = {"Authorization": f"Bearer {login.json()['access_token']}"}
            (unit,) = client.get("/api/units", headers=auth).json()
            status_url = f"/api/units/{unit['id']}/status"
            before = client.get(status_url, headers=auth).json()
            assert (before["connected"], before["alive"], before["mode"]) == (True, True, "off")
            stepped = client.post(
                f"/api/units/{unit['id']}/step", json={"angle_deg": 30.0}, headers=auth
            )
            assert stepped.status_code == 200, stepped.text
            assert (stepped.json()["mode"], stepped.json()["reference_deg"]) == (
                "closed_loop",
                30.0,
            )
            time.sleep(0.5)  # let the loop run the step (the REST status has no angle)
            after = client.get(status_url, headers=auth).json()
            assert (after["alive"], after["mode"], after["faults"]) == (True, "closed_loop", [])
            assert after["health"]["ticks"] > before["health"]["ticks"]
            page = client.get("/")
            assert page.status_code == 200
            if (ROOT / "frontend" / "dist" / "index.html").exists():  # the dashboard is served
                assert page.text == (ROOT / "frontend" / "dist" / "index.html").read_text()
    assert (tmp_path / "data" / "throttlelab.db").exists()  # the store is in the data dir
    assert _healthcheck(port) != 0  # and the healthcheck fails once the server is gone
