"""Geometry of the wing's 3-D scene: what a viewer draws, from the solver's own arrays.

Pure numpy, no messages: the viz node (``flexwing_ros/nodes/viz.py``) turns these arrays into
``/tf`` and ``/wing/markers``. Frames follow the solver's: B is the wing frame fixed in the tunnel
(span along +X at rest, the stream along +Y), G a section's frame (C_BG maps G to B).
Quaternions are [x, y, z, w], the ROS order.
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def quaternion(C: Array) -> Array:
    """Unit quaternion [x, y, z, w] of one rotation matrix (Shepperd's method: the largest of
    the four candidates is divided by, so no branch loses precision)."""
    m = np.asarray(C, dtype=float).tolist()  # nine floats: plain Python is faster than numpy here
    tr = m[0][0] + m[1][1] + m[2][2]
    cand = (m[0][0], m[1][1], m[2][2], tr)
    i = cand.index(max(cand))
    if i == 3:
        q = [m[2][1] - m[1][2], m[0][2] - m[2][0], m[1][0] - m[0][1], 1.0 + tr]
    else:
        j, k = (i + 1) % 3, (i + 2) % 3
        q = [0.0, 0.0, 0.0, m[k][j] - m[j][k]]
        q[i] = 1.0 - tr + 2.0 * m[i][i]
        q[j] = m[j][i] + m[i][j]
        q[k] = m[k][i] + m[i][k]
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if q[3] < 0.0:  # one sign for the same rotation: w >= 0
        norm = -norm
    return np.array([q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm])


def rotation(q: Array) -> Array:
    """Rotation matrix of a quaternion [x, y, z, w] (normalized first)."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
        [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
        [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)],
    ])


def station_frame(positions: Array, rotations: Array, fractions: Array, s: float) -> tuple[Array, Array]:
    """Position and C_BG of the spar at span fraction ``s``, between the nodes around it.

    The position is interpolated linearly, the rotation by the normalized linear blend of the two
    nodes' quaternions (over one element the sections turn by a few degrees at most, where this
    and the exact rotation field agree to far better than a drawing needs; the instruments use the
    exact kinematics).

    Args:
        positions: (K, 3) node positions in B, m. rotations: (K, 3, 3) their C_BG.
        fractions: (K,) increasing span fractions of the nodes. s: the station, 0..1.
    """
    k = min(max(bisect.bisect_right(fractions, s) - 1, 0), len(fractions) - 2)
    f0, f1 = float(fractions[k]), float(fractions[k + 1])
    tau = (s - f0) / (f1 - f0)
    p = (1.0 - tau) * positions[k] + tau * positions[k + 1]
    if tau == 0.0 or tau == 1.0:
        return p, np.array(rotations[k if tau == 0.0 else k + 1], dtype=float)
    q0, q1 = quaternion(rotations[k]), quaternion(rotations[k + 1])
    if q0 @ q1 < 0.0:
        q1 = -q1
    return p, rotation((1.0 - tau) * q0 + tau * q1)


def unit_quaternions(q: Array) -> Array:
    """Quaternions [x, y, z, w] (rows, or one) normalized with w >= 0: one sign for one rotation,
    as :func:`quaternion` gives it."""
    q = np.asarray(q, dtype=float)
    return q * (np.where(q[..., 3:] < 0.0, -1.0, 1.0) / np.sqrt(np.sum(q * q, axis=-1, keepdims=True)))


def station_weights(fractions: Array, stations: Array) -> tuple[NDArray[np.intp], Array]:
    """For each span fraction in ``stations``: the index k of the node before it and its weight
    tau on node k + 1 (as :func:`station_frame` chooses them; constant over a run)."""
    fractions = np.asarray(fractions, dtype=float)
    s = np.asarray(stations, dtype=float)
    k = np.clip(np.searchsorted(fractions, s, side="right") - 1, 0, len(fractions) - 2)
    tau = (s - fractions[k]) / (fractions[k + 1] - fractions[k])
    return k, tau


def station_quaternions(positions: Array, quaternions: Array, k: NDArray[np.intp], tau: Array) -> tuple[Array, Array]:
    """Positions (n, 3) and unit quaternions (n, 4) [x, y, z, w] of the spar at n stations at
    once, from the nodes' (K, 3) positions and (K, 4) quaternions and the stations'
    :func:`station_weights`: :func:`station_frame`'s blend, batched (quaternions with w >= 0)."""
    pa, pb = positions[k], positions[k + 1]
    qa, qb = quaternions[k], quaternions[k + 1]
    w = tau[:, None]
    sign = np.where(np.einsum("ni,ni->n", qa, qb) < 0.0, -1.0, 1.0)[:, None]  # the shorter arc
    return (1.0 - w) * pa + w * pb, unit_quaternions((1.0 - w) * qa + w * sign * qb)


def quaternion_left(a: Array) -> Array:
    """The 4x4 matrix L(a) with L(a) b = a b, the Hamilton product of quaternions [x, y, z, w]:
    the quaternion of C(a) C(b). A constant factor of a product becomes one matrix-vector product."""
    x, y, z, w = np.asarray(a, dtype=float).tolist()
    return np.array([[w, -z, y, x], [z, w, -x, y], [-y, x, w, z], [-x, -y, -z, w]])


def quaternion_right(b: Array) -> Array:
    """The 4x4 matrix R(b) with R(b) a = a b (see :func:`quaternion_left`)."""
    x, y, z, w = np.asarray(b, dtype=float).tolist()
    return np.array([[w, z, -y, x], [-z, w, x, y], [y, -x, w, z], [-x, -y, -z, w]])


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
