"""What every request handler needs: the store, the settings, the JWT secret, the limiter."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from app.config import Settings
from app.services.limiter import LoginLimiter
from app.services.metrics import Metrics
from app.services.runtime import RuntimeManager
from app.store import Store

if TYPE_CHECKING:
    from app.services.jobs import JobRunner


@dataclass
class AppContext:
    """The application's shared state (one per ``create_app``), kept in ``app.state.ctx``."""

    settings: Settings
    store: Store
    jwt_secret: str
    limiter: LoginLimiter
    metrics: Metrics = field(default_factory=Metrics)
    runtimes: RuntimeManager | None = None
    demo_credentials: list[tuple[str, str, str]] = field(default_factory=list)
    #: the job runner, made on first use by :func:`app.services.jobs.runner_for`
    job_runner: JobRunner | None = None

    def __post_init__(self) -> None:
        if self.runtimes is None:
            self.runtimes = RuntimeManager(
                self.store,
                self.settings.runtime_pacing,
                units_per_core=self.settings.runtime_units_per_core,
            )

    @property
    def live(self) -> RuntimeManager:
        """The connected units' workers."""
        assert self.runtimes is not None
        return self.runtimes
