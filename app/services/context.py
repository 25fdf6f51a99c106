"""What every request handler needs: the store, the settings, the JWT secret, the limiter."""

from __future__ import annotations

from dataclasses import dataclass, field

from app.config import Settings
from app.services.limiter import LoginLimiter
from app.services.metrics import Metrics
from app.store import Store


@dataclass
class AppContext:
    """The application's shared state (one per ``create_app``), kept in ``app.state.ctx``."""

    settings: Settings
    store: Store
    jwt_secret: str
    limiter: LoginLimiter
    metrics: Metrics = field(default_factory=Metrics)
    demo_credentials: list[tuple[str, str, str]] = field(default_factory=list)
