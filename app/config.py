"""Server settings (pydantic-settings): environment variables with the ``THROTTLELAB_`` prefix.

``THROTTLELAB_DATA_DIR`` (default ``./data``) holds the SQLite file, the JWT secret and
traces; ``THROTTLELAB_DATABASE_URL`` selects another database (PostgreSQL);
``THROTTLELAB_JWT_SECRET`` overrides the secret file; ``THROTTLELAB_VISER_PORT`` (default
8080, on the same host) is the 3D view's port and ``THROTTLELAB_VISER_ENABLED=false`` turns
the view off. ``throttlelab serve`` options override the environment.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

from app.runtime.protocol import UNITS_PER_CORE
from app.security import DEFAULT_JWT_TTL_S

REPO_FRONTEND_DIST = Path(__file__).resolve().parents[1] / "frontend" / "dist"


class Settings(BaseSettings):
    """Everything the server needs to start; see the module docstring for the sources."""

    model_config = SettingsConfigDict(env_prefix="THROTTLELAB_", extra="ignore")

    data_dir: Path = Path("data")
    database_url: str | None = None
    host: str = "127.0.0.1"
    port: int = Field(default=8000, ge=0, le=65535)
    sim_units: int = Field(default=0, ge=0, le=1000)
    sim_spread_seed: int = 1
    demo: bool = False
    jwt_secret: str | None = Field(default=None, min_length=32)
    token_ttl_s: float = Field(default=DEFAULT_JWT_TTL_S, gt=0)
    login_max_failures: int = Field(default=5, ge=1)
    login_window_s: float = Field(default=60.0, gt=0)
    frontend_dir: Path = REPO_FRONTEND_DIST
    runtime_pacing: Literal["realtime", "lockstep"] = "realtime"
    #: realtime units one worker group (one SCHED_FIFO process on one CPU) ticks; checked
    #: against the measured tick cost by ``bench/loop_jitter.py --units``
    runtime_units_per_core: int = Field(default=UNITS_PER_CORE, ge=1, le=64)
    connect_sim_units: bool = False  # start the workers of the --sim-units at start-up
    viser_enabled: bool = True  # the viser 3D view of the throttle body (app.viz)
    viser_port: int = Field(default=8080, ge=0, le=65535)  # 0: any free port
    #: the largest request body accepted (larger: 413)
    max_body_bytes: int = Field(default=4 << 20, ge=1024)
    #: /metrics without a bearer token (for a scraper that cannot send one)
    metrics_public: bool = False
    #: the interactive API docs at /docs and /redoc (/openapi.json stays: the dashboard reads it)
    docs_enabled: bool = True
    #: failed logins allowed per client address (any names) in login_window_s
    login_max_failures_per_address: int = Field(default=20, ge=1)
    # approving a set whose evidence fails the specification: "override" needs an audited
    # reason, "refuse" never allows it
    approval_evidence_policy: Literal["override", "refuse"] = "override"
    # browser origins besides the server's own that may open the telemetry WebSocket
    ws_allowed_origins: list[str] = Field(default_factory=list)

    def resolved_database_url(self) -> str:
        """The database URL: ``database_url`` if set, else the SQLite file in ``data_dir``."""
        from app.store import sqlite_url

        return self.database_url or sqlite_url(self.data_dir)
