"""Beam <-> lattice mapping (the paper's Eq. 56) and load transfer (its Eqs. 57-58).

Cross-sections are rigid (the paper's assumption): a lattice grid point at spanwise station k and
chordwise offset xi from the elastic axis sits at ``r_k + C_k @ (0, xi, 0)`` and moves with
``v_k + omega_k x (C_k @ (0, xi, 0))``, where r, C, v, omega are the beam's position, rotation
C_BG, velocity and angular velocity at that station (frame B).

Loads go back element by element: the aerodynamic force of each spanwise strip is split between the
two nodes of the beam element that carries it, in proportion to where the strip's centre lies
(halves when strips coincide with elements, as in the paper), and a nodal moment makes up the
difference so that each strip's resultant force AND resultant moment are preserved exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from flexwing_ros.core._backend import njit

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ChordwiseLayout:
    """Chordwise positions of the lattice grid lines, relative to the elastic axis.

    Attributes:
        xi: (M+1,) offsets along the local chordwise axis G2 (m), leading edge first (negative).
    """

    xi: Array

    @classmethod
    def uniform(cls, chord: float, elastic_axis: float, panels: int) -> ChordwiseLayout:
        """``panels`` equal panels; ``elastic_axis`` is the chord fraction of the spar from the LE."""
        if panels < 1 or chord <= 0 or not 0.0 <= elastic_axis <= 1.0:
            raise ValueError("need panels >= 1, chord > 0 and elastic_axis in [0, 1]")
        return cls(xi=np.linspace(-elastic_axis * chord, (1.0 - elastic_axis) * chord, panels + 1))


def surface_grid(
    positions: Array,
    rotations: Array,
    layout: ChordwiseLayout,
    velocities: Array | None = None,
    angular_velocities: Array | None = None,
) -> tuple[Array, Array]:
    """Lattice grid points and their velocities from beam stations (Eq. 56).

    Args:
        positions: (K, 3) elastic-axis positions of the spanwise grid stations, frame B (m).
        rotations: (K, 3, 3) C_BG at the stations.
        layout: chordwise offsets.
        velocities: (K, 3) station velocities in B (m/s); None = at rest.
        angular_velocities: (K, 3) station angular velocities in B (rad/s); None = zero.

    Returns:
        grid (M+1, K, 3) and grid velocity (M+1, K, 3), frame B; grid[0] is the leading edge.
    """
    chord_axis = rotations[:, :, 1]  # G2 of every station, in B: (K, 3)
    arm = layout.xi[:, None, None] * chord_axis[None, :, :]  # (M+1, K, 3)
    grid = positions[None, :, :] + arm
    vel = np.zeros_like(grid)
    if velocities is not None:
        vel += velocities[None, :, :]
    if angular_velocities is not None:
        vel += np.cross(np.broadcast_to(angular_velocities[None, :, :], arm.shape), arm)
    return grid, vel


@dataclass(frozen=True)
class StripTransfer:
    """How spanwise aerodynamic strips hand their loads to beam nodes.

    Attributes:
        element: (S,) index of the beam element carrying each strip.
        weight: (S,) share of the strip force going to the element's outer node (the rest to its
            inner node); 0.5 when strips coincide with elements.
    """

    element: NDArray[np.int64]
    weight: Array

    @classmethod
    def build(cls, strip_edges_s: Array, node_s: Array) -> StripTransfer:
        """From strip edge arc lengths (S+1,) and beam node arc lengths (N+1,)."""
        centres = 0.5 * (strip_edges_s[:-1] + strip_edges_s[1:])
        element = np.clip(np.searchsorted(node_s, centres, side="right") - 1, 0, len(node_s) - 2)
        weight = (centres - node_s[element]) / (node_s[element + 1] - node_s[element])
        return cls(element=element.astype(np.int64), weight=weight)


def strip_resultants(panel_forces: Array, panel_points: Array, strip_refs: Array) -> tuple[Array, Array]:
    """Resultant force and moment of each spanwise strip.

    Args:
        panel_forces: (M, S, 3) panel forces (N).
        panel_points: (M, S, 3) their points of action (m).
        strip_refs: (S, 3) reference point of each strip for the moment (m).

    Returns:
        forces (S, 3) and moments (S, 3) about ``strip_refs``.
    """
    forces = panel_forces.sum(axis=0)
    moments = np.cross(panel_points - strip_refs[None, :, :], panel_forces).sum(axis=0)
    return forces, moments


def transfer_loads(
    panel_forces: Array,
    panel_points: Array,
    node_positions: Array,
    transfer: StripTransfer,
    panel_moments: Array | None = None,
) -> tuple[Array, Array]:
    """Nodal forces and moments (frame B) equivalent to the panel forces (Eqs. 57-58).

    For each strip carried by element e with weight w, node e receives (1 - w) F and node e+1
    receives w F; both forces act through the point r_w = (1 - w) r_e + w r_{e+1}, so the strip's
    moment about r_w is added, split in the same proportions, as nodal moments. The sum of nodal
    forces equals the sum of panel forces, and the sum of nodal moments plus r x F equals the panel
    moment about any point.

    ``panel_moments`` (M, S, 3), N m, are couples acting on the panels besides their forces (the
    UVLM's unsteady term acts at the panel centre, not at the quarter chord); they join the strip
    moments.

    Returns:
        forces (N+1, 3) and moments (N+1, 3) at the beam nodes.
    """
    e, w = transfer.element, transfer.weight
    inner, outer = node_positions[e], node_positions[e + 1]
    through = (1.0 - w)[:, None] * inner + w[:, None] * outer
    strip_f, strip_m = strip_resultants(panel_forces, panel_points, through)
    if panel_moments is not None:
        strip_m = strip_m + np.asarray(panel_moments, float).sum(axis=0)
    forces = np.zeros_like(node_positions)
    moments = np.zeros_like(node_positions)
    np.add.at(forces, e, (1.0 - w)[:, None] * strip_f)
    np.add.at(forces, e + 1, w[:, None] * strip_f)
    np.add.at(moments, e, (1.0 - w)[:, None] * strip_m)
    np.add.at(moments, e + 1, w[:, None] * strip_m)
    return forces, moments


@njit(cache=True, nogil=True)
def surface_grid_kernel(positions, rotations, xi, velocities, angular_velocities):  # type: ignore[no-untyped-def]
    """Compiled :func:`surface_grid` with velocities (same arithmetic): one fresh (2, M+1, K, 3)
    array, [0] the grid and [1] its velocity (one boxed result instead of two)."""
    k_st = positions.shape[0]
    m1 = xi.shape[0]
    out = np.empty((2, m1, k_st, 3))
    grid = out[0]
    vel = out[1]
    for i in range(m1):
        for k in range(k_st):
            a0 = xi[i] * rotations[k, 0, 1]
            a1 = xi[i] * rotations[k, 1, 1]
            a2 = xi[i] * rotations[k, 2, 1]
            grid[i, k, 0] = positions[k, 0] + a0
            grid[i, k, 1] = positions[k, 1] + a1
            grid[i, k, 2] = positions[k, 2] + a2
            w0, w1, w2 = angular_velocities[k, 0], angular_velocities[k, 1], angular_velocities[k, 2]
            vel[i, k, 0] = (0.0 + velocities[k, 0]) + (w1 * a2 - w2 * a1)
            vel[i, k, 1] = (0.0 + velocities[k, 1]) + (w2 * a0 - w0 * a2)
            vel[i, k, 2] = (0.0 + velocities[k, 2]) + (w0 * a1 - w1 * a0)
    return out


@njit(cache=True, nogil=True)
def transfer_loads_kernel(panel_forces, panel_points, node_positions, element, weight, panel_moments):  # type: ignore[no-untyped-def]
    """Compiled :func:`transfer_loads` (same arithmetic, sums in the same order): one fresh
    (2, N+1, 3) array, [0] the nodal forces and [1] the nodal moments."""
    m, n_s = panel_forces.shape[0], panel_forces.shape[1]
    out = np.zeros((2, node_positions.shape[0], 3))
    forces = out[0]
    moments = out[1]
    thr = np.empty(3)
    sf = np.empty(3)
    sm = np.empty(3)
    for s in range(n_s):
        e = element[s]
        w = weight[s]
        for k in range(3):
            thr[k] = (1.0 - w) * node_positions[e, k] + w * node_positions[e + 1, k]
            sf[k] = 0.0
            sm[k] = 0.0
        for i in range(m):
            rx = panel_points[i, s, 0] - thr[0]
            ry = panel_points[i, s, 1] - thr[1]
            rz = panel_points[i, s, 2] - thr[2]
            fx, fy, fz = panel_forces[i, s, 0], panel_forces[i, s, 1], panel_forces[i, s, 2]
            sf[0] += fx
            sf[1] += fy
            sf[2] += fz
            sm[0] += ry * fz - rz * fy
            sm[1] += rz * fx - rx * fz
            sm[2] += rx * fy - ry * fx
        for k in range(3):
            c = 0.0
            for i in range(m):
                c += panel_moments[i, s, k]
            mk = sm[k] + c
            forces[e, k] += (1.0 - w) * sf[k]
            forces[e + 1, k] += w * sf[k]
            moments[e, k] += (1.0 - w) * mk
            moments[e + 1, k] += w * mk
    return out


__all__ = [
    "ChordwiseLayout",
    "StripTransfer",
    "strip_resultants",
    "surface_grid",
    "surface_grid_kernel",
    "transfer_loads",
    "transfer_loads_kernel",
]
