"""Driver doubles the spawned worker imports by path (``DriverSpec("module:Class")``)."""

from __future__ import annotations

from typing import Any

from hardware.simulated import SimulatedThrottle


class JammedSimulatedThrottle(SimulatedThrottle):
    """The simulated unit with its plate jammed from the start (at ``start_deg``)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.jam()
