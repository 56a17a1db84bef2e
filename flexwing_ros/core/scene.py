"""Geometry of the wing's 3-D scene: what a viewer draws, from the solver's own arrays.

Pure numpy, no messages: the viz node (``flexwing_ros/nodes/viz.py``) turns these arrays into
``/tf`` and ``/wing/markers``. Frames follow the solver's: B is the wing frame fixed in the tunnel
(span along +X at rest, the stream along +Y), G a section's frame (C_BG maps G to B).
Quaternions are [x, y, z, w], the ROS order.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def quaternion(C: Array) -> Array:
    """Unit quaternion [x, y, z, w] of one rotation matrix (Shepperd's method: the largest of
    the four candidates is divided by, so no branch loses precision)."""
    C = np.asarray(C, dtype=float)
    tr = C[0, 0] + C[1, 1] + C[2, 2]
    i = int(np.argmax([C[0, 0], C[1, 1], C[2, 2], tr]))
    q = np.empty(4)
    if i == 3:
        q[:] = (C[2, 1] - C[1, 2], C[0, 2] - C[2, 0], C[1, 0] - C[0, 1], 1.0 + tr)
    else:
        j, k = (i + 1) % 3, (i + 2) % 3
        q[i] = 1.0 - tr + 2.0 * C[i, i]
        q[j] = C[j, i] + C[i, j]
        q[k] = C[k, i] + C[i, k]
        q[3] = C[k, j] - C[j, k]
    q /= np.linalg.norm(q)
    return q if q[3] >= 0.0 else -q  # one sign for the same rotation: w >= 0


def rotation(q: Array) -> Array:
    """Rotation matrix of a quaternion [x, y, z, w] (normalized first)."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
        [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
        [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)],
    ])


def _log(C: Array) -> Array:
    """Rotation vector of a rotation matrix (angle below pi)."""
    cos = np.clip(0.5 * (np.trace(C) - 1.0), -1.0, 1.0)
    angle = float(np.arccos(cos))
    v = 0.5 * np.array([C[2, 1] - C[1, 2], C[0, 2] - C[2, 0], C[1, 0] - C[0, 1]])
    if angle < 1e-8:
        return v  # sin(angle) / angle -> 1
    return v * (angle / np.sin(angle))


def _expm(phi: Array) -> Array:
    angle = float(np.linalg.norm(phi))
    K = np.array([[0.0, -phi[2], phi[1]], [phi[2], 0.0, -phi[0]], [-phi[1], phi[0], 0.0]])
    if angle < 1e-8:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + (np.sin(angle) / angle) * K + ((1.0 - np.cos(angle)) / angle**2) * (K @ K)


def station_frame(positions: Array, rotations: Array, fractions: Array, s: float) -> tuple[Array, Array]:
    """Position and C_BG of the spar at span fraction ``s``, between the nodes around it.

    The position is interpolated linearly, the rotation along the geodesic between the two nodes'
    sections (the element's own rotation field is not linear in s, but over one element the two
    agree to the element's curvature squared: this is for drawing, not for measuring).

    Args:
        positions: (K, 3) node positions in B, m. rotations: (K, 3, 3) their C_BG.
        fractions: (K,) increasing span fractions of the nodes. s: the station, 0..1.
    """
    k = int(np.clip(np.searchsorted(fractions, s, side="right") - 1, 0, len(fractions) - 2))
    tau = float((s - fractions[k]) / (fractions[k + 1] - fractions[k]))
    p = (1.0 - tau) * positions[k] + tau * positions[k + 1]
    C0 = rotations[k]
    C = C0 @ _expm(tau * _log(C0.T @ rotations[k + 1]))
    return p, C


def view_rotation(gravity: Array) -> Array:
    """C_TB: the tunnel frame of a viewer (Z up, the stream along +X) from the wing frame B.

    With gravity along g in B, "up" is -g; the stream (+Y of B) becomes +X as far as it is
    perpendicular to up. Without gravity (or with gravity along the stream) T is B itself.
    """
    g = np.asarray(gravity, dtype=float)
    stream = np.array([0.0, 1.0, 0.0])
    if not np.linalg.norm(g) > 0.0:
        return np.eye(3)
    up = -g / np.linalg.norm(g)
    fwd = stream - (stream @ up) * up
    if np.linalg.norm(fwd) < 1e-9:
        return np.eye(3)
    fwd /= np.linalg.norm(fwd)
    side = np.cross(up, fwd)  # T's Y = Z x X
    return np.vstack((fwd, side, up))  # rows: T's axes in B, so C_TB v_B = v_T


def surface_triangles(grid: Array) -> Array:
    """Vertices of the lattice surface as a triangle list: two triangles per panel.

    Args:
        grid: (M+1, S+1, 3) lattice grid points (chordwise rows, leading edge first).

    Returns:
        (6 M S, 3) vertices: panel (i, j) in row-major order gives the triangles
        (g[i, j], g[i+1, j], g[i+1, j+1]) and (g[i, j], g[i+1, j+1], g[i, j+1]).
    """
    g = np.asarray(grid, dtype=float)
    a, b = g[:-1, :-1], g[1:, :-1]
    c, d = g[1:, 1:], g[:-1, 1:]
    return np.stack((a, b, c, a, c, d), axis=2).reshape(-1, 3)


def diverging_colors(values: Array, limit: float) -> Array:
    """RGBA (n, 4) in [0, 1] of ``values`` on a blue - white - red scale saturating at +-limit."""
    v = np.asarray(values, dtype=float).ravel()
    x = np.clip(v / limit, -1.0, 1.0) if limit > 0.0 else np.zeros_like(v)
    pos, neg = np.clip(x, 0.0, 1.0), np.clip(-x, 0.0, 1.0)
    rgba = np.empty((v.size, 4))
    rgba[:, 0] = 1.0 - neg  # red stays for positive, fades for negative
    rgba[:, 1] = 1.0 - pos - neg
    rgba[:, 2] = 1.0 - pos
    rgba[:, 3] = 1.0
    return rgba


def surface_colors(delta_p: Array, limit: float) -> Array:
    """Per-vertex RGBA (6 M S, 4) of :func:`surface_triangles`: each panel in its delta-p colour."""
    rgba = diverging_colors(delta_p, limit)
    return np.repeat(rgba, 6, axis=0)


__all__ = ["diverging_colors", "quaternion", "rotation", "station_frame", "surface_colors",
           "surface_triangles", "view_rotation"]
