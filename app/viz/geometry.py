"""Meshes for the 3D view of a throttle body (numpy only; lengths in metres).

Frame: the air flows along +x through the bore, the plate's shaft lies along +y, +z is
up. The plate is modelled in its closed position (its face normal along +x) and turned
about −y by the throttle angle (its face normal tilts up, towards +z), so 90° stands it
edge-on in the flow (wide open).
"""

from __future__ import annotations

import math

import numpy as np

FloatArray = np.ndarray

BORE_RADIUS_M = 0.03
BORE_WALL_M = 0.004
BORE_LENGTH_M = 0.05
PLATE_RADIUS_M = 0.0295
PLATE_THICKNESS_M = 0.002
SHAFT_RADIUS_M = 0.003
SHAFT_LENGTH_M = 0.09


def _frame(axis: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(along, u, v): unit vectors of a cylinder's axis and its cross-section."""
    basis = {"x": (0, 1, 2), "y": (1, 2, 0), "z": (2, 0, 1)}
    if axis not in basis:
        raise ValueError(f"axis={axis!r}: use 'x', 'y' or 'z'")
    eye = np.eye(3)
    i, j, k = basis[axis]
    return eye[i], eye[j], eye[k]


def tube_mesh(
    outer_radius_m: float,
    length_m: float,
    axis: str = "x",
    inner_radius_m: float = 0.0,
    segments: int = 48,
) -> tuple[FloatArray, np.ndarray]:
    """A cylinder (``inner_radius_m`` 0) or a tube centred on the origin along ``axis``.

    Returns vertices, shape (V, 3) [m], and triangle faces, shape (F, 3), wound outward.
    """
    if not outer_radius_m > inner_radius_m >= 0.0:
        raise ValueError(
            f"radii must satisfy outer > inner >= 0, got {outer_radius_m}, {inner_radius_m}"
        )
    if not length_m > 0 or segments < 3:
        raise ValueError(f"length_m={length_m} must be > 0 and segments={segments} >= 3")
    along, u, v = _frame(axis)
    phi = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
    ring = np.outer(np.cos(phi), u) + np.outer(np.sin(phi), v)  # (S, 3) unit circle
    half = 0.5 * length_m * along
    outer_a, outer_b = ring * outer_radius_m - half, ring * outer_radius_m + half
    s = np.arange(segments)
    n = (s + 1) % segments
    faces: list[np.ndarray] = []
    # outer wall: vertices 0..S-1 (end a), S..2S-1 (end b)
    faces.append(np.stack([s, n, segments + n], axis=1))
    faces.append(np.stack([s, segments + n, segments + s], axis=1))
    if inner_radius_m > 0.0:
        inner_a, inner_b = ring * inner_radius_m - half, ring * inner_radius_m + half
        verts = np.vstack([outer_a, outer_b, inner_a, inner_b])
        ia, ib = 2 * segments, 3 * segments
        faces.append(np.stack([ia + s, ib + n, ia + n], axis=1))  # inner wall, facing in
        faces.append(np.stack([ia + s, ib + s, ib + n], axis=1))
        faces.append(np.stack([s, ia + n, n], axis=1))  # end a annulus
        faces.append(np.stack([s, ia + s, ia + n], axis=1))
        faces.append(np.stack([segments + s, segments + n, ib + n], axis=1))  # end b
        faces.append(np.stack([segments + s, ib + n, ib + s], axis=1))
    else:
        centres = np.vstack([-half, half])
        verts = np.vstack([outer_a, outer_b, centres])
        ca, cb = 2 * segments, 2 * segments + 1
        faces.append(np.stack([np.full(segments, ca), n, s], axis=1))  # cap a
        faces.append(np.stack([np.full(segments, cb), segments + s, segments + n], axis=1))
    return verts.astype(np.float32), np.vstack(faces).astype(np.uint32)


def plate_wxyz(angle_deg: float) -> np.ndarray:
    """Quaternion (w, x, y, z) turning the closed plate by ``angle_deg`` about −y.

    Opening lifts the plate's +x face normal towards +z: a rotation by the angle about −y
    takes x to (cos a, 0, sin a).
    """
    half = 0.5 * math.radians(angle_deg)
    return np.array([math.cos(half), 0.0, -math.sin(half), 0.0])


def plate_normal(angle_deg: float) -> np.ndarray:
    """The plate's face normal at ``angle_deg`` (unit vector, the known geometry)."""
    a = math.radians(angle_deg)
    return np.array([math.cos(a), 0.0, math.sin(a)])


def rim_point(angle_deg: float, radius_m: float = PLATE_RADIUS_M) -> np.ndarray:
    """The plate's upper rim point (on +z when closed) at ``angle_deg`` [m]: it swings
    back, against the flow, as the plate opens."""
    a = math.radians(angle_deg)
    return radius_m * np.array([-math.sin(a), 0.0, math.cos(a)])
