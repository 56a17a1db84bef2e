"""Biot-Savart kernels for straight vortex segments, on flat arrays.

A straight segment from ``a`` to ``b`` carrying circulation ``gamma`` induces at ``p`` (Katz &
Plotkin, *Low-Speed Aerodynamics*, 2nd ed., Eq. 10.115)::

    v = gamma / (4 pi) * (r1 x r2) / |r1 x r2|^2 * r0 . (r1/|r1| - r2/|r2|),
    r0 = b - a,  r1 = p - a,  r2 = p - b.

The vortex-core cut-off sets the velocity to zero where the point is closer than ``core`` (m) to
the segment's line or to one of its ends; the lattice never places a collocation point there, so
the cut-off only guards the singular self-terms (a point on its own segment induces nothing).

Two implementations give the same numbers to rounding: the vectorized numpy reference and a
compiled numba kernel (serial) used when :mod:`flexwing_ros.core._backend` compiles (numba imports
and ``FLEXWING_NO_NUMBA`` is unset). ``test/aero/test_aero_biot_savart.py`` keeps them equal.
Choose with ``kernel="numpy" | "numba" | "auto"``.
"""

from __future__ import annotations

import logging
import math

import numpy as np
from numpy.typing import NDArray

logger = logging.getLogger(__name__)

FOUR_PI = 4.0 * math.pi
#: Upper bound on the temporary (points x segments x 3) array of the numpy kernel, in elements.
_CHUNK_ELEMENTS = 2_000_000

from flexwing_ros.core._backend import HAVE_NUMBA, njit, why_not


def _check(points: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64]) -> None:
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"`points` must have shape (P, 3), got {points.shape}")
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"`a` and `b` must both have shape (S, 3), got {a.shape} and {b.shape}")


def segment_influence_numpy(
    points: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64], core: float
) -> NDArray[np.float64]:
    """Velocity induced at each point by each unit-strength segment (numpy reference).

    Args:
        points: (P, 3) evaluation points, m.
        a, b: (S, 3) segment start and end points, m (circulation positive from a to b by the
            right-hand rule).
        core: cut-off radius, m (>= 0).

    Returns:
        (P, S, 3) velocity per unit circulation, 1/m.
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    _check(points, a, b)
    n_p, n_s = points.shape[0], a.shape[0]
    out = np.empty((n_p, n_s, 3))
    step = max(1, _CHUNK_ELEMENTS // max(1, 3 * n_s))
    r0 = b - a
    core2_r0 = core * core * np.einsum("sk,sk->s", r0, r0)
    for lo in range(0, n_p, step):
        p = points[lo : lo + step, None, :]
        r1 = p - a[None]
        r2 = p - b[None]
        cr = np.cross(r1, r2)
        cr2 = np.einsum("psk,psk->ps", cr, cr)
        n1 = np.sqrt(np.einsum("psk,psk->ps", r1, r1))
        n2 = np.sqrt(np.einsum("psk,psk->ps", r2, r2))
        bad = (cr2 <= core2_r0[None]) | (n1 <= core) | (n2 <= core)
        with np.errstate(divide="ignore", invalid="ignore"):
            proj = (np.einsum("sk,psk->ps", r0, r1) / n1 - np.einsum("sk,psk->ps", r0, r2) / n2) / (
                FOUR_PI * cr2
            )
        proj[bad] = 0.0
        out[lo : lo + step] = cr * proj[..., None]
    return out


def segment_velocity_numpy(
    points: NDArray[np.float64],
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    gamma: NDArray[np.float64],
    core: float,
) -> NDArray[np.float64]:
    """Velocity induced at each point by all segments with circulations ``gamma`` (numpy).

    Args:
        points: (P, 3), m. a, b: (S, 3), m. gamma: (S,) circulation, m^2/s. core: m.

    Returns:
        (P, 3) velocity, m/s.
    """
    gamma = np.asarray(gamma, dtype=np.float64)
    if gamma.shape != (a.shape[0],):
        raise ValueError(f"`gamma` must have shape ({a.shape[0]},), got {gamma.shape}")
    return np.einsum("psk,s->pk", segment_influence_numpy(points, a, b, core), gamma)


_FM = {"contract", "arcp", "nsz"}


@njit(cache=True, nogil=True, fastmath=_FM, error_model="numpy")
def segment_constants(ax, ay, az, bx, by, bz, core2):  # type: ignore[no-untyped-def]
    """What :func:`segment_term` needs of the segment a -> b alone, computed once per segment:
    r0 = b - a, |r0|^2 and the cut-off's bound core^2 |r0|^2 on |r1 x r2|^2."""
    r0x = bx - ax
    r0y = by - ay
    r0z = bz - az
    r0sq = r0x * r0x + r0y * r0y + r0z * r0z
    return r0x, r0y, r0z, r0sq, core2 * r0sq


@njit(cache=True, nogil=True, fastmath=_FM, error_model="numpy")
def segment_term(px, py, pz, ax, ay, az, bx, by, bz, k, n1, n2):  # type: ignore[no-untyped-def]
    """The one Biot-Savart term every compiled kernel inlines: (f, r1 x r2) with 4 pi f the factor
    r0 . (r1/|r1| - r2/|r2|) / |r1 x r2|^2, so the unit segment a -> b induces f (r1 x r2) / (4 pi)
    at p (1/m; the callers apply 1/(4 pi) once per segment or per result). ``k`` is
    :func:`segment_constants` of the segment; ``n1``, ``n2`` are |p - a|, |p - b| when they
    exceed the cut-off and 0 otherwise (:func:`distance`): each lattice vertex's distance is
    computed once per point and shared by the segments that meet there. r0 . r2 = r0 . r1 - |r0|^2
    (r2 = r1 - r0) and one division over a common denominator; branch-free (selects), so the
    callers' loops vectorize."""
    r1x = px - ax
    r1y = py - ay
    r1z = pz - az
    r2x = px - bx
    r2y = py - by
    r2z = pz - bz
    cx = r1y * r2z - r1z * r2y
    cy = r1z * r2x - r1x * r2z
    cz = r1x * r2y - r1y * r2x
    cr2 = cx * cx + cy * cy + cz * cz
    ok = (cr2 > k[4]) & (n1 > 0.0) & (n2 > 0.0)
    d1 = k[0] * r1x + k[1] * r1y + k[2] * r1z
    den = cr2 * n1 * n2
    proj = (d1 * n2 - (d1 - k[3]) * n1) / (den if ok else 1.0)
    return (proj if ok else 0.0), cx, cy, cz


@njit(cache=True, nogil=True, fastmath=_FM, error_model="numpy")
def distance(px, py, pz, ax, ay, az, core2):  # type: ignore[no-untyped-def]
    """|p - a| when it exceeds the cut-off radius (core2 = core^2), else 0 (the segments that end
    at a then induce nothing at p: :func:`segment_term`)."""
    dx = px - ax
    dy = py - ay
    dz = pz - az
    nsq = dx * dx + dy * dy + dz * dz
    return math.sqrt(nsq) if nsq > core2 else 0.0


if HAVE_NUMBA:

    # Serial on purpose: with two threads on a busy 2-core machine (the tunnel's other nodes, or
    # parallel tests) OpenMP threads spin and throughput collapsed from 63 to 14 M interactions/s
    # (measured, benchmarks/bench_uvlm.py); the kernels are small enough for one core.
    # Segments as structure of arrays (sa, sb: (3, S)), the segment loop innermost; fastmath only
    # allows fused multiply-adds, reciprocals and signed zeros (no reassociation, no NaN
    # assumptions): equal to the reference within 1e-12.
    @njit(cache=True, fastmath=_FM)
    def _influence_nb(points, sa, sb, core):  # type: ignore[no-untyped-def]
        n_p, n_s = points.shape[0], sa.shape[1]
        out = np.empty((n_p, 3, n_s))
        core2 = core * core
        for i in range(n_p):
            px, py, pz = points[i, 0], points[i, 1], points[i, 2]
            for s in range(n_s):
                ax, ay, az, bx, by, bz = sa[0, s], sa[1, s], sa[2, s], sb[0, s], sb[1, s], sb[2, s]
                f, cx, cy, cz = segment_term(px, py, pz, ax, ay, az, bx, by, bz, segment_constants(ax, ay, az, bx, by, bz, core2),
                                             distance(px, py, pz, ax, ay, az, core2), distance(px, py, pz, bx, by, bz, core2))
                f = f / FOUR_PI
                out[i, 0, s] = f * cx
                out[i, 1, s] = f * cy
                out[i, 2, s] = f * cz
        return out

    @njit(cache=True, fastmath=_FM)
    def _velocity_nb(points, sa, sb, gamma, core):  # type: ignore[no-untyped-def]
        n_p, n_s = points.shape[0], sa.shape[1]
        out = np.zeros((n_p, 3))
        core2 = core * core
        for i in range(n_p):
            px, py, pz = points[i, 0], points[i, 1], points[i, 2]
            sx = 0.0
            sy = 0.0
            sz = 0.0
            for s in range(n_s):
                ax, ay, az, bx, by, bz = sa[0, s], sa[1, s], sa[2, s], sb[0, s], sb[1, s], sb[2, s]
                f, cx, cy, cz = segment_term(px, py, pz, ax, ay, az, bx, by, bz, segment_constants(ax, ay, az, bx, by, bz, core2),
                                             distance(px, py, pz, ax, ay, az, core2), distance(px, py, pz, bx, by, bz, core2))
                f = (gamma[s] / FOUR_PI) * f
                sx += f * cx
                sy += f * cy
                sz += f * cz
            out[i, 0] = sx
            out[i, 1] = sy
            out[i, 2] = sz
        return out


def segment_influence_numba(
    points: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64], core: float
) -> NDArray[np.float64]:
    """Compiled twin of :func:`segment_influence_numpy` (same arguments and result)."""
    if not HAVE_NUMBA:
        raise ValueError(f"the numba kernel is off ({why_not()}); use kernel='numpy'")
    points = np.ascontiguousarray(points, dtype=np.float64)
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    _check(points, a, b)
    out = _influence_nb(points, np.ascontiguousarray(a.T), np.ascontiguousarray(b.T), float(core))
    return out.transpose(0, 2, 1)  # (P, S, 3) view of the (P, 3, S) result


def segment_velocity_numba(
    points: NDArray[np.float64],
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    gamma: NDArray[np.float64],
    core: float,
) -> NDArray[np.float64]:
    """Compiled twin of :func:`segment_velocity_numpy` (same arguments and result)."""
    if not HAVE_NUMBA:
        raise ValueError(f"the numba kernel is off ({why_not()}); use kernel='numpy'")
    points = np.ascontiguousarray(points, dtype=np.float64)
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    gamma = np.ascontiguousarray(gamma, dtype=np.float64)
    _check(points, a, b)
    if gamma.shape != (a.shape[0],):
        raise ValueError(f"`gamma` must have shape ({a.shape[0]},), got {gamma.shape}")
    return _velocity_nb(points, np.ascontiguousarray(a.T), np.ascontiguousarray(b.T), gamma, float(core))


#: The kernel pairs by name: (influence, velocity).
KERNELS = {
    "numpy": (segment_influence_numpy, segment_velocity_numpy),
    "numba": (segment_influence_numba, segment_velocity_numba),
}


def resolve_kernel(name: str) -> str:
    """Map ``"auto"`` to ``"numba"`` when numba imports, else ``"numpy"``; check other names."""
    if name == "auto":
        return "numba" if HAVE_NUMBA else "numpy"
    if name not in KERNELS:
        raise ValueError(f"`kernel` must be one of auto, {', '.join(KERNELS)}; got {name!r}")
    if name == "numba" and not HAVE_NUMBA:
        raise ValueError(f"kernel='numba' requested but the numba kernel is off ({why_not()})")
    return name


def segment_influence(
    points: NDArray[np.float64],
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    core: float,
    kernel: str = "auto",
) -> NDArray[np.float64]:
    """(P, S, 3) unit-strength segment influence with the chosen kernel (see module doc)."""
    return KERNELS[resolve_kernel(kernel)][0](points, a, b, core)


def segment_velocity(
    points: NDArray[np.float64],
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    gamma: NDArray[np.float64],
    core: float,
    kernel: str = "auto",
) -> NDArray[np.float64]:
    """(P, 3) velocity of segments with circulations ``gamma`` with the chosen kernel."""
    return KERNELS[resolve_kernel(kernel)][1](points, a, b, gamma, core)


def ring_vertices_segments(rings: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The four segments of each closed ring.

    Args:
        rings: (R, 4, 3) vertices in circulation order, m.

    Returns:
        a, b: (4 R, 3) segment starts and ends, ring r owning rows 4r..4r+3.
    """
    rings = np.asarray(rings, dtype=np.float64)
    if rings.ndim != 3 or rings.shape[1:] != (4, 3):
        raise ValueError(f"`rings` must have shape (R, 4, 3), got {rings.shape}")
    a = rings.reshape(-1, 3)
    b = np.roll(rings, -1, axis=1).reshape(-1, 3)
    return a, b


def ring_influence(
    points: NDArray[np.float64], rings: NDArray[np.float64], core: float, kernel: str = "auto"
) -> NDArray[np.float64]:
    """(P, R, 3) velocity at each point of each unit-strength closed ring (vertices (R, 4, 3))."""
    a, b = ring_vertices_segments(rings)
    seg = segment_influence(points, a, b, core, kernel)
    return seg.reshape(points.shape[0], -1, 4, 3).sum(axis=2)
