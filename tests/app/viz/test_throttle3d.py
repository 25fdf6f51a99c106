"""The viser 3D view: a real server on a free port, fed angles; the plate follows them."""

from __future__ import annotations

import logging
import math
import socket
import urllib.request
from typing import Any

import numpy as np
import pytest

pytest.importorskip("viser")

from app.viz import geometry as g
from app.viz import start_view

FIELDS = ["seq", "t_s", "reference_deg", "sensor1_deg", "sensor2_deg", "dzpos_deg"]


class FakeLive:
    """Stands in for RuntimeManager: connected ids and telemetry batches by sequence."""

    def __init__(self) -> None:
        self.rows: dict[int, list[list[Any]]] = {}

    def connected_ids(self) -> list[int]:
        return sorted(self.rows)

    def push(self, unit_id: int, angle: float, reference: float | None, dzpos: float) -> None:
        rows = self.rows.setdefault(unit_id, [])
        rows.append([len(rows), len(rows) * 1e-3, reference, angle, angle, dzpos])

    def telemetry(
        self, unit_id: int, seq: int | None, decimation: int, max_records: int = 2000
    ) -> dict[str, Any]:
        rows = self.rows[unit_id]
        start = len(rows) if seq is None else seq
        return {"next_seq": len(rows), "lost": 0, "fields": FIELDS, "samples": rows[start:]}


def _rotate(wxyz: np.ndarray, v: np.ndarray) -> np.ndarray:
    """v rotated by the unit quaternion (w, x, y, z): v + 2w(q×v) + 2q×(q×v)."""
    w, q = float(wxyz[0]), np.asarray(wxyz[1:], dtype=float)
    t = 2.0 * np.cross(q, v)
    return np.asarray(v + w * t + np.cross(q, t))


@pytest.fixture
def view():
    live = FakeLive()
    v = start_view("127.0.0.1", 0, live, lambda i: (f"SN-{i}", 7.0))
    assert v.enabled, v.reason
    assert v.feed is not None
    v.feed.stop()  # the test polls by hand, deterministically
    yield v, live
    v.stop()


def test_plate_follows_the_measured_angle_and_ghost_the_reference(view):
    v, live = view
    live.push(3, 5.0, None, 6.5)
    v.feed.poll_once()  # first poll: from now
    for angle, ref in ((0.0, 20.0), (20.0, 20.0), (63.5, 60.0), (90.0, None)):
        live.push(3, angle, ref, 6.5)
        state = v.feed.poll_once()
        assert state is not None and state.angle_deg == pytest.approx(angle)
        # the server-side scene node: the closed plate's face normal (+x) turned by its
        # quaternion is the geometric normal at the angle, tilted up about the shaft (y):
        # (cos θ, 0, sin θ), so 90° (wide open) stands the plate edge-on in the x flow
        normal = _rotate(v.scene.plate.wxyz, np.array([1.0, 0.0, 0.0]))
        a = math.radians(angle)
        np.testing.assert_allclose(normal, [math.cos(a), 0.0, math.sin(a)], atol=1e-9)
        shaft = _rotate(v.scene.plate.wxyz, np.array([0.0, 1.0, 0.0]))
        np.testing.assert_allclose(shaft, [0.0, 1.0, 0.0], atol=1e-9)  # turns about it
        assert v.scene.plate.visible
        assert v.scene.ghost.visible == (ref is not None)
        if ref is not None:
            ghost_n = _rotate(v.scene.ghost.wxyz, np.array([1.0, 0.0, 0.0]))
            np.testing.assert_allclose(ghost_n, g.plate_normal(ref), atol=1e-9)
        # the limp-home marker points from the shaft to the rim at the law's position
        tip = np.asarray(v.scene.limp_home.points)[0, 1]
        np.testing.assert_allclose(tip / np.linalg.norm(tip), g.rim_point(6.5, 1.0), atol=1e-6)
        assert "SN-3" in v.scene.title.text


def test_view_follows_first_connected_unit_and_a_selection(view):
    v, live = view
    assert v.feed.poll_once().label == "no unit connected"
    live.push(1, 10.0, 10.0, 7.0)
    live.push(2, 40.0, 40.0, 7.0)
    v.feed.poll_once()
    live.push(1, 11.0, 10.0, 7.0)
    live.push(2, 41.0, 40.0, 7.0)
    assert v.feed.poll_once().angle_deg == pytest.approx(11.0)
    v.select(2)
    live.push(2, 42.0, 40.0, 7.0)
    assert v.feed.poll_once().angle_deg == pytest.approx(42.0)
    assert v.unit_id == 2
    del live.rows[2]  # disconnected: the plate goes, the nominal limp-home stays
    state = v.feed.poll_once()
    assert state.angle_deg is None and state.limp_home_deg == 7.0
    assert not v.scene.plate.visible


def test_http_port_answers_with_the_viewer(view):
    v, _ = view
    assert v.url == f"http://127.0.0.1:{v.port}/"
    with urllib.request.urlopen(v.url, timeout=10) as r:
        assert r.status == 200
        assert b"<html" in r.read(2000).lower()


def test_taken_port_disables_the_view_with_a_log_line(caplog):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with caplog.at_level(logging.WARNING, logger="app.viz"):
            v = start_view("127.0.0.1", port, FakeLive())
    assert not v.enabled and v.url is None
    assert f"port {port}" in (v.reason or "")
    assert any(f"port {port}" in r.getMessage() for r in caplog.records)
    off = start_view("127.0.0.1", 0, FakeLive(), enabled=False)
    assert not off.enabled and "settings" in (off.reason or "")


def test_tube_mesh_is_closed_and_outward():
    """Every edge is shared by two faces, and the divergence theorem gives the volume."""
    verts, faces = g.tube_mesh(0.034, 0.05, "x", 0.03, segments=64)
    edges: dict[tuple[int, int], int] = {}
    for f in faces:
        for a, b in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0])):
            edges[(int(a), int(b))] = edges.get((int(a), int(b)), 0) + 1
    assert all(edges.get((b, a)) == 1 for (a, b) in edges)  # each edge once each way
    tri = verts[faces].astype(float)
    volume = np.sum(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2]))) / 6.0
    polygon = 0.5 * 64 * math.sin(2 * math.pi / 64)  # area of a unit 64-gon
    assert volume == pytest.approx(polygon * (0.034**2 - 0.03**2) * 0.05, rel=1e-4)


def test_the_scene_is_sent_only_when_something_visible_changed(view):
    v, live = view
    shown: list[float | None] = []
    show = v.scene.show
    v.scene.show = lambda state: (shown.append(state.angle_deg), show(state))  # type: ignore[method-assign]
    live.push(4, 20.0, 20.0, 7.0)
    v.feed.poll_once()
    live.push(4, 20.0, 20.0, 7.0)
    v.feed.poll_once()
    for noise in (0.04, -0.05, 0.1, -0.12):  # sensor noise: nothing new to draw
        live.push(4, 20.0 + noise, 20.0, 7.0)
        v.feed.poll_once()
    live.push(4, 20.5, 20.0, 7.0)  # the plate moved
    v.feed.poll_once()
    live.push(4, 20.5, 30.0, 7.0)  # a new reference
    v.feed.poll_once()
    # "waiting for telemetry", the first angle, the move, the new reference: nothing else
    assert shown == [None, 20.0, 20.5, 20.5]
    assert v.scene.ghost.visible


def _scene_messages(server: Any) -> list[dict[str, Any]]:
    """The scene state a viewer that connects now receives, decoded from a .viser recording
    (zstd: [8 B inner size][8 B msgpack length][msgpack {"messages": [(t, message), …]}])."""
    import msgspec
    import zstandard

    blob = server.get_scene_serializer().serialize()
    inner = zstandard.ZstdDecompressor().decompress(blob[8:], max_output_size=1 << 26)
    n = int.from_bytes(inner[:8], "little")
    return [m for _, m in msgspec.msgpack.decode(inner[8 : 8 + n])["messages"]]


def test_the_view_lights_without_environment_map_or_shadows(view):
    """A viewer draws a frame per change and a heartbeat; a frame must be cheap in software
    WebGL, so the view replaces viser's image-based lighting and shadow maps."""
    v, _ = view
    messages = _scene_messages(v.server)
    by_type: dict[str, dict[str, Any]] = {m["type"]: m for m in messages}  # the last of each
    assert by_type["EnvironmentMapMessage"]["hdri_data"] is None
    assert by_type["EnableLightsMessage"] == {
        "type": "EnableLightsMessage",
        "enabled": True,
        "cast_shadow": False,
    }
    assert by_type["HemisphereLightMessage"]["props"]["intensity"] > 0
