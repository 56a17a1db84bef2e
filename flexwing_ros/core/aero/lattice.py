"""Vortex-ring lattices: the bound lattice built from a surface grid, and ring-grid helpers.

The surface grid is (M+1, N+1, 3): index [0, :] is the leading edge, [M, :] the trailing edge,
[:, 0] the root and [:, N] the tip. Vortex rings follow Katz & Plotkin (*Low-Speed Aerodynamics*,
2nd ed., section 12.3) and the paper's section 2.2 (Fig. 2): the leading segment of every ring lies
on its panel's quarter-chord line, the last row of rings ends a quarter panel behind the trailing
edge, and the collocation point is at the centre of the panel's three-quarter-chord line.

Sign convention (frame-agnostic): the panel normal is ``spanwise x chordwise`` and a positive ring
circulation gives a force along the normal when the flow goes from the leading to the trailing
edge. With the project's frame B (span +X, chord +Y downstream, free stream +Y) a flat wing has
normal +Z, and at a positive angle of attack the circulation is positive and the lift is +Z.

Segments of a ring grid ``g`` of shape (R+1, N+1, 3) (rings (R, N)) are numbered spanwise first,
then chordwise:

* spanwise segment (i, j), i in 0..R, j in 0..N-1: from g[i, j+1] to g[i, j]; it carries
  gamma[i, j] - gamma[i-1, j] (leading segment of ring i, trailing segment of ring i-1);
* chordwise segment (i, j), i in 0..R-1, j in 0..N: from g[i, j] to g[i+1, j]; it carries
  gamma[i, j] - gamma[i, j-1].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from flexwing_ros.core.aero.biot_savart import segment_influence, segment_velocity
from flexwing_ros.core.aero.settings import Mirror

FloatArray = NDArray[np.float64]


def _unit(v: FloatArray) -> FloatArray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(n <= 0.0):
        raise ValueError("degenerate panel: zero-length edge or zero area")
    return v / n


def check_grid(grid: FloatArray, name: str = "grid") -> FloatArray:
    """Return ``grid`` as float64 after checking its (M+1, N+1, 3) shape and finiteness."""
    g = np.asarray(grid, dtype=np.float64)
    if g.ndim != 3 or g.shape[2] != 3 or g.shape[0] < 2 or g.shape[1] < 2:
        raise ValueError(f"`{name}` must have shape (M+1, N+1, 3) with M, N >= 1, got {g.shape}")
    if not np.all(np.isfinite(g)):
        raise ValueError(f"`{name}` contains non-finite values")
    return g


@dataclass(frozen=True, eq=False)
class VortexLattice:
    """Geometry of a bound vortex-ring lattice (all arrays in the grid's frame, metres).

    Attributes:
        grid: (M+1, N+1, 3) surface points.
        rings: (M+1, N+1, 3) ring vertices (quarter-chord lines, last row a quarter panel aft of
            the trailing edge).
        collocation: (M, N, 3) three-quarter-chord centre of each panel.
        normals: (M, N, 3) unit normals, ``spanwise x chordwise`` (from the panel diagonals).
        areas: (M, N) panel areas, m^2.
        centroids: (M, N, 3) panel centres (mean of the four corners).
        tangent_chord: (M, N, 3) unit chordwise tangent (tau_i of Eq. 55).
        tangent_span: (M, N, 3) unit spanwise tangent (tau_j of Eq. 55).
        chord_lengths: (M, N) panel chord Delta c, m. span_lengths: (M, N) panel span Delta b, m.
        quarter_chord: (M, N, 3) midpoints of the rings' leading segments (the point of action
            of the panel forces).
    """

    grid: FloatArray
    rings: FloatArray
    collocation: FloatArray
    normals: FloatArray
    areas: FloatArray
    centroids: FloatArray
    tangent_chord: FloatArray
    tangent_span: FloatArray
    chord_lengths: FloatArray
    span_lengths: FloatArray
    quarter_chord: FloatArray

    @property
    def shape(self) -> tuple[int, int]:
        """(M, N): chordwise and spanwise panel counts."""
        return self.areas.shape  # type: ignore[return-value]

    @classmethod
    def from_grid(cls, grid: FloatArray) -> "VortexLattice":
        """Build the lattice of a (possibly deformed) surface grid (M+1, N+1, 3), metres."""
        g = check_grid(grid)
        rings = np.empty_like(g)
        rings[:-1] = g[:-1] + 0.25 * (g[1:] - g[:-1])
        rings[-1] = g[-1] + 0.25 * (g[-1] - g[-2])
        three_q = g[:-1] + 0.75 * (g[1:] - g[:-1])  # (M, N+1, 3) three-quarter-chord line
        collocation = 0.5 * (three_q[:, :-1] + three_q[:, 1:])
        d1 = g[1:, 1:] - g[:-1, :-1]  # LE-root to TE-tip diagonal
        d2 = g[:-1, 1:] - g[1:, :-1]  # TE-root to LE-tip diagonal
        cross = np.stack(
            [d2[..., 1] * d1[..., 2] - d2[..., 2] * d1[..., 1], d2[..., 2] * d1[..., 0] - d2[..., 0] * d1[..., 2], d2[..., 0] * d1[..., 1] - d2[..., 1] * d1[..., 0]],
            axis=-1,
        )
        areas = 0.5 * np.linalg.norm(cross, axis=-1)
        if np.any(areas <= 0.0):
            raise ValueError("degenerate panel: zero area")
        normals = cross / (2.0 * areas[..., None])
        chord_vec = 0.5 * ((g[1:, :-1] + g[1:, 1:]) - (g[:-1, :-1] + g[:-1, 1:]))
        span_vec = 0.5 * ((g[:-1, 1:] + g[1:, 1:]) - (g[:-1, :-1] + g[1:, :-1]))
        centroids = 0.25 * (g[:-1, :-1] + g[:-1, 1:] + g[1:, :-1] + g[1:, 1:])
        quarter_chord = 0.5 * (rings[:-1, :-1] + rings[:-1, 1:])
        return cls(
            grid=g,
            rings=rings,
            collocation=collocation,
            normals=normals,
            areas=areas,
            centroids=centroids,
            tangent_chord=_unit(chord_vec),
            tangent_span=_unit(span_vec),
            chord_lengths=np.linalg.norm(chord_vec, axis=-1),
            span_lengths=np.linalg.norm(span_vec, axis=-1),
            quarter_chord=quarter_chord,
        )

    def collocation_velocity(self, grid_velocity: FloatArray | None) -> FloatArray:
        """(M, N, 3) motion velocity at the collocation points, bilinear in the grid velocity.

        Args:
            grid_velocity: (M+1, N+1, 3) velocity of the surface points, m/s, or None (at rest).
        """
        m, n = self.shape
        if grid_velocity is None:
            return np.zeros((m, n, 3))
        v = np.asarray(grid_velocity, dtype=np.float64)
        if v.shape != self.grid.shape:
            raise ValueError(f"`grid_velocity` must have shape {self.grid.shape}, got {v.shape}")
        three_q = v[:-1] + 0.75 * (v[1:] - v[:-1])
        return 0.5 * (three_q[:, :-1] + three_q[:, 1:])


def grid_segments(g: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Segments of a ring grid (R+1, N+1, 3): spanwise then chordwise, see the module doc.

    Returns:
        a, b: (S, 3) starts and ends, S = (R+1) N + R (N+1).
    """
    a = np.concatenate([g[:, 1:].reshape(-1, 3), g[:-1, :].reshape(-1, 3)])
    b = np.concatenate([g[:, :-1].reshape(-1, 3), g[1:, :].reshape(-1, 3)])
    return a, b


def segment_strengths(gamma: FloatArray) -> FloatArray:
    """(S,) segment circulations of rings ``gamma`` (R, N), in :func:`grid_segments` order."""
    r, n = gamma.shape
    span = np.zeros((r + 1, n))
    span[:-1] += gamma
    span[1:] -= gamma
    chord = np.zeros((r, n + 1))
    chord[:, :-1] += gamma
    chord[:, 1:] -= gamma
    return np.concatenate([span.ravel(), chord.ravel()])


def rings_from_segments(seg: FloatArray, r: int, n: int) -> FloatArray:
    """Combine a per-segment array (P, S, ...) into per-ring values (P, R, N, ...)."""
    p = seg.shape[0]
    tail = seg.shape[2:]
    n_span = (r + 1) * n
    sp = seg[:, :n_span].reshape(p, r + 1, n, *tail)
    ch = seg[:, n_span:].reshape(p, r, n + 1, *tail)
    return sp[:, :-1] - sp[:, 1:] + ch[:, :, :-1] - ch[:, :, 1:]


def grid_influence(
    points: FloatArray,
    g: FloatArray,
    core: float,
    kernel: str = "auto",
    mirror: Mirror | None = None,
) -> FloatArray:
    """(P, R, N, 3) velocity at ``points`` (P, 3) of each unit ring of ring grid ``g`` (R+1, N+1, 3)."""
    r, n = g.shape[0] - 1, g.shape[1] - 1
    a, b = grid_segments(g)
    seg = segment_influence(points, a, b, core, kernel)
    if mirror is not None:
        rm = mirror.matrix()
        seg = seg + segment_influence(mirror.reflect_points(points), a, b, core, kernel) @ rm
    return rings_from_segments(seg, r, n)


def grid_velocity_sum(
    points: FloatArray,
    g: FloatArray,
    gamma: FloatArray,
    core: float,
    kernel: str = "auto",
    mirror: Mirror | None = None,
) -> FloatArray:
    """(P, 3) velocity at ``points`` of the rings of grid ``g`` with circulations ``gamma`` (R, N)."""
    a, b = grid_segments(g)
    s = segment_strengths(gamma)
    keep = s != 0.0  # a uniform wake has no spanwise vorticity inside: skip those segments
    a, b, s = a[keep], b[keep], s[keep]
    v = segment_velocity(points, a, b, s, core, kernel)
    if mirror is not None:
        v = v + segment_velocity(mirror.reflect_points(points), a, b, s, core, kernel) @ mirror.matrix()
    return v
