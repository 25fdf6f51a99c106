"""The viser 3D view of a throttle body, fed from the telemetry the app already reads.

A :class:`ThrottleScene` draws one throttle body on a :class:`viser.ViserServer`: the bore
(a tube), the shaft, the plate turned to the measured angle, a translucent ghost plate
at the reference (hidden when there is none) and a marker at the limp-home position.
:class:`TelemetryFeed` is a daemon thread in the app process that polls the connected
units' telemetry (``RuntimeManager.telemetry``: the shared-memory ring, read-only) a few
tens of times a second and shows the newest sample of the unit being viewed. It never
talks to the real-time worker otherwise, so the control loop is untouched.

One scene shows one unit (an engineer looks at one throttle body at a time): the unit is
chosen from the view's own drop-down (connected units by serial) or by the dashboard's
Live page through ``PUT /api/viz/unit``.
"""

from __future__ import annotations

import logging
import math
import socket
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from app.viz import geometry as g

log = logging.getLogger(__name__)

POLL_PERIOD_S = 1.0 / 30.0
#: the scene is sent to the viewer only when the angle moved more than this (sensor noise is
#: about 0.05 deg), or the reference, the limp-home position or the unit changed: a viewer
#: with nothing new to draw costs the machine (and so the real-time loop) nothing
ANGLE_DEADBAND_DEG = 0.2
PLATE_COLOR = (70, 130, 220)
GHOST_COLOR = (232, 163, 61)
BORE_COLOR = (160, 168, 180)
MARKER_REACH_M = 0.016  # the limp-home marker sticks out of the bore by this much
LIMP_COLOR = (34, 197, 94)
#: lighting: viser's client draws on demand (a frame per change, plus a 1 s heartbeat), so
#: what an idle view costs is what one frame costs. Without a GPU (software WebGL) the
#: default image-based environment map and shadow maps are most of a frame; a hemisphere
#: light gives the same shading of a few grey tubes and a plate for a fraction of it
HEMISPHERE_SKY = (255, 255, 255)
HEMISPHERE_GROUND = (70, 74, 82)
HEMISPHERE_INTENSITY = 2.0


@dataclass(frozen=True)
class PlateState:
    """What the scene shows (angles in degrees; None: not known)."""

    angle_deg: float | None
    reference_deg: float | None
    limp_home_deg: float | None
    label: str = ""


class LiveSource(Protocol):
    """What the feed needs from :class:`app.services.runtime.RuntimeManager`."""

    def connected_ids(self) -> list[int]: ...

    def telemetry(
        self, unit_id: int, seq: int | None, decimation: int, max_records: int = 2000
    ) -> dict[str, Any]: ...


def _finite(value: Any) -> float | None:
    if value is None:
        return None
    v = float(value)
    return v if math.isfinite(v) else None


class ThrottleScene:
    """The throttle-body nodes on a viser server, updated by :meth:`show`."""

    def __init__(self, server: Any) -> None:
        self.server = server
        scene = server.scene
        # dark like the dashboard; no share button (it would open a tunnel to the outside)
        server.gui.configure_theme(
            dark_mode=True,
            show_logo=False,
            show_share_button=False,
            control_layout="floating",
            control_width="small",
            brand_color=(59, 130, 246),
        )
        self._light_cheaply(scene)
        bore_v, bore_f = g.tube_mesh(
            g.BORE_RADIUS_M + g.BORE_WALL_M, g.BORE_LENGTH_M, "x", g.BORE_RADIUS_M
        )
        self.bore = scene.add_mesh_simple(
            "/throttle/bore", bore_v, bore_f, color=BORE_COLOR, opacity=0.35, side="double"
        )
        shaft_v, shaft_f = g.tube_mesh(g.SHAFT_RADIUS_M, g.SHAFT_LENGTH_M, "y")
        self.shaft = scene.add_mesh_simple("/throttle/shaft", shaft_v, shaft_f, color=(90, 90, 90))
        plate_v, plate_f = g.tube_mesh(g.PLATE_RADIUS_M, g.PLATE_THICKNESS_M, "x", segments=64)
        self.plate = scene.add_mesh_simple(
            "/throttle/plate", plate_v, plate_f, color=PLATE_COLOR, side="double"
        )
        self.ghost = scene.add_mesh_simple(
            "/throttle/ghost",
            plate_v,
            plate_f,
            color=GHOST_COLOR,
            opacity=0.45,
            side="double",
            visible=False,
        )
        rim = g.rim_point(0.0, g.BORE_RADIUS_M + g.BORE_WALL_M + MARKER_REACH_M)
        self.limp_home = scene.add_line_segments(
            "/throttle/limp_home",
            points=np.array([[[0.0, 0.0, 0.0], rim]], dtype=np.float32),
            colors=LIMP_COLOR,
            thickness=6.0,
            thickness_units="screen",
            visible=False,
        )
        self.limp_label = scene.add_label(
            "/throttle/limp_home_label", "limp-home", position=tuple(rim), visible=False
        )
        self.title = scene.add_label(
            "/throttle/title", "no unit", position=(0.0, 0.0, -0.05), anchor="top-center"
        )
        cam = server.initial_camera
        cam.position = (0.06, -0.06, 0.05)  # front, side, above: the face shows at 0…90°
        cam.look_at = (0.0, 0.0, 0.0)
        cam.up = (0.0, 0.0, 1.0)
        self.state = PlateState(None, None, None)

    @staticmethod
    def _light_cheaply(scene: Any) -> None:
        """Direct lights without shadows and a hemisphere light instead of the environment map."""
        scene.configure_environment_map(hdri=None)
        scene.configure_default_lights(enabled=True, cast_shadow=False)
        scene.add_light_hemisphere(
            "/lights/hemisphere",
            sky_color=HEMISPHERE_SKY,
            ground_color=HEMISPHERE_GROUND,
            intensity=HEMISPHERE_INTENSITY,
        )

    def show(self, state: PlateState) -> None:
        """Turn the plate, the ghost and the limp-home marker to ``state``."""
        with self.server.atomic():
            if state.angle_deg is not None:
                self.plate.wxyz = g.plate_wxyz(state.angle_deg)
                self.plate.visible = True
            else:
                self.plate.visible = False
            if state.reference_deg is not None:
                self.ghost.wxyz = g.plate_wxyz(state.reference_deg)
            self.ghost.visible = state.reference_deg is not None
            if state.limp_home_deg is not None:
                rim = g.rim_point(
                    state.limp_home_deg, g.BORE_RADIUS_M + g.BORE_WALL_M + MARKER_REACH_M
                )
                self.limp_home.points = np.array([[[0.0, 0.0, 0.0], rim]], dtype=np.float32)
                self.limp_label.position = tuple(rim)
                self.limp_label.text = f"limp-home {state.limp_home_deg:.1f}°"
            self.limp_home.visible = self.limp_label.visible = state.limp_home_deg is not None
            self.title.text = state.label
        self.state = state


def changed(shown: PlateState, new: PlateState) -> bool:
    """Whether ``new`` differs from what is shown by more than sensor noise."""
    if (shown.reference_deg, shown.limp_home_deg) != (new.reference_deg, new.limp_home_deg):
        return True
    if (shown.angle_deg is None) != (new.angle_deg is None):
        return True
    if shown.label.split(":")[0] != new.label.split(":")[0]:
        return True  # another unit, or another condition of it
    if shown.angle_deg is None or new.angle_deg is None:
        return shown.label != new.label
    return abs(new.angle_deg - shown.angle_deg) > ANGLE_DEADBAND_DEG


class TelemetryFeed:
    """Polls the viewed unit's telemetry and shows its newest sample (a daemon thread)."""

    def __init__(
        self,
        scene: ThrottleScene,
        live: LiveSource,
        describe: Callable[[int], tuple[str, float | None]] | None = None,
        period_s: float = POLL_PERIOD_S,
    ) -> None:
        self.scene = scene
        self.live = live
        self.describe = describe or (lambda unit_id: (f"unit {unit_id}", None))
        self.period_s = period_s
        self.unit_id: int | None = None
        self._pinned = False
        self._seq: dict[int, int] = {}
        self._names: dict[int, tuple[str, float | None]] = {}
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, name="viser-feed", daemon=True)
        self.on_units: Callable[[list[int]], None] | None = None

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)

    def select(self, unit_id: int | None) -> None:
        """Show ``unit_id`` (None: follow the first connected unit)."""
        with self._lock:
            self.unit_id = unit_id
            self._pinned = unit_id is not None

    def name(self, unit_id: int) -> str:
        return self._info(unit_id)[0]

    def _info(self, unit_id: int) -> tuple[str, float | None]:
        if unit_id not in self._names:
            try:
                self._names[unit_id] = self.describe(unit_id)
            except Exception:  # a unit removed meanwhile: a plain name
                return (f"unit {unit_id}", None)
        return self._names[unit_id]

    def poll_once(self) -> PlateState | None:
        """Read the newest sample of the viewed unit and show it; returns what was shown."""
        connected = self.live.connected_ids()
        if self.on_units is not None:
            self.on_units(connected)
        with self._lock:
            unit_id = self.unit_id
            if not self._pinned and unit_id not in connected:
                unit_id = self.unit_id = connected[0] if connected else None
        if unit_id is None:
            state = PlateState(None, None, None, "no unit connected")
        elif unit_id not in connected:
            self._seq.pop(unit_id, None)
            name, limp = self._info(unit_id)
            state = PlateState(None, None, limp, f"{name}: not connected")
        else:
            state = self._sample(unit_id)
        if changed(self.scene.state, state):
            self.scene.show(state)
        return state

    def _sample(self, unit_id: int) -> PlateState:
        name, limp_nominal = self._info(unit_id)
        try:
            batch = self.live.telemetry(unit_id, self._seq.get(unit_id), 1, 2000)
        except Exception as exc:  # the worker went away between the calls
            self._seq.pop(unit_id, None)
            return PlateState(None, None, limp_nominal, f"{name}: {exc}")
        self._seq[unit_id] = int(batch["next_seq"])
        rows = batch["samples"]
        if not rows:
            return (
                self.scene.state
                if self.scene.state.label.startswith(name)
                else PlateState(None, None, limp_nominal, f"{name}: waiting for telemetry")
            )
        row = dict(zip(batch["fields"], rows[-1], strict=True))
        angle = _finite(row.get("sensor1_deg"))
        reference = _finite(row.get("reference_deg"))
        limp = _finite(row.get("dzpos_deg"))
        limp = limp if limp is not None else limp_nominal
        text = f"{name}: θ {angle:.1f}°" if angle is not None else f"{name}: θ —"
        if reference is not None:
            text += f" · ref {reference:.1f}°"
        return PlateState(
            None if angle is None else round(angle, 2),
            None if reference is None else round(reference, 2),
            None if limp is None else round(limp, 2),
            text,
        )

    def _run(self) -> None:
        while not self._stop.wait(self.period_s):
            try:
                self.poll_once()
            except Exception:  # keep the view alive; say why once per failure
                log.exception("3D view: telemetry poll failed")


def port_free(host: str, port: int) -> bool:
    """True when ``host:port`` can be bound now (port 0 always can)."""
    if port == 0:
        return True
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server binds
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True
