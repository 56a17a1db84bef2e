"""The compiled step's lattice Biot-Savart kernels (core/aero/_step.py) against the numpy reference.

The kernels share work between segments: each vertex's distance to each point once
(``vertex_distances``) and each segment's own terms once (``biot_savart.segment_constants``). These
tests hold them to ``segment_influence_numpy``/``segment_velocity_numpy`` on a ring lattice, with
points placed on a vertex, on a segment and on a segment's line beyond its end (the cut-off cases
the sharing must keep: such a term is zero), and far away.

Tolerance: 1e-13 of the largest velocity. Each term is O(10) flops from the same inputs in another
order (r0 = b - a here, r0 . r2 from r0 . r1), so each differs by a few ulp (~1e-16 relative) of
terms no larger than the largest; sums of ~100 terms keep that below 1e-14.
Without numba the kernels run as plain Python (the same code), so the lattice is small.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexwing_ros.core.aero import _step, segment_influence_numpy, segment_velocity_numpy
from flexwing_ros.core.aero.biot_savart import segment_velocity_numba
from flexwing_ros.core.aero import HAVE_NUMBA

REL = 1e-13
CORE = 1e-4


def _lattice(rows: int = 4, strips: int = 5):
    """A slightly warped ring lattice: vertices (3, V) and segments in the solve kernel's order."""
    n1 = strips + 1
    x, y = np.meshgrid(np.linspace(0.0, 0.9, n1), np.linspace(0.0, 0.3, rows + 1))
    z = 0.01 * np.sin(3.0 * x) * y
    verts = np.ascontiguousarray(np.stack([x.ravel(), y.ravel(), z.ravel()]))
    ends = [(r * n1 + j + 1, r * n1 + j) for r in range(rows + 1) for j in range(strips)]
    ends += [(r * n1 + j, (r + 1) * n1 + j) for r in range(rows) for j in range(n1)]
    e = np.array(ends, dtype=np.int64)
    return verts, np.ascontiguousarray(e[:, 0]), np.ascontiguousarray(e[:, 1])


def _points(verts: np.ndarray) -> np.ndarray:
    rng = np.random.default_rng(3)
    p = np.column_stack([rng.uniform(0.0, 0.9, 9), rng.uniform(-0.2, 0.5, 9), rng.uniform(-0.05, 0.05, 9)])
    on_vertex = verts[:, 7]
    on_segment = 0.5 * (verts[:, 0] + verts[:, 1])
    on_line_beyond = verts[:, 0] + 0.5 * (verts[:, 0] - verts[:, 1])  # in line with a segment, outside it
    near_vertex = verts[:, 8] + np.array([0.0, 0.5 * CORE, 0.0])  # inside the cut-off of a vertex only
    return np.ascontiguousarray(np.vstack([p, on_vertex, on_segment, on_line_beyond, near_vertex]).T)


def test_unit_field_equals_the_reference_influence() -> None:
    verts, ia, ib = _lattice()
    pts = _points(verts)
    n_p, n_s = pts.shape[1], ia.shape[0]
    dist = np.empty((verts.shape[1], n_p))
    out = np.empty((n_s, 3, n_p))
    _step.vertex_distances(pts, verts, verts.shape[1], CORE * CORE, dist)
    _step.unit_field(pts, verts, ia, ib, n_s, dist, CORE * CORE, out)
    ref = segment_influence_numpy(pts.T, verts[:, ia].T, verts[:, ib].T, CORE)  # (P, S, 3)
    got = out.transpose(2, 0, 1)
    np.testing.assert_allclose(got, ref, rtol=0, atol=REL * np.abs(ref).max())
    # the cut-off cases (a point on a vertex, on a segment or its line, near a vertex) are exact
    # zeros, the same (point, segment) pairs as in the reference
    cut = np.all(ref == 0.0, axis=-1)
    assert cut[-4:].sum() >= 6
    assert np.array_equal(np.all(got == 0.0, axis=-1), cut)


def test_lattice_velocity_equals_the_reference_sum() -> None:
    verts, ia, ib = _lattice()
    pts = _points(verts)
    gam = np.random.default_rng(5).normal(size=ia.shape[0])
    dist = np.empty((verts.shape[1], pts.shape[1]))
    v = np.zeros((3, pts.shape[1]))
    _step.lattice_velocity(pts, verts, verts.shape[1], ia, ib, gam, ia.shape[0], CORE * CORE, dist, v)
    ref = segment_velocity_numpy(pts.T, verts[:, ia].T, verts[:, ib].T, gam, CORE)
    np.testing.assert_allclose(v.T, ref, rtol=0, atol=REL * np.abs(ref).max())


def test_lattice_velocity_adds_only_the_first_segments() -> None:
    verts, ia, ib = _lattice()
    pts = _points(verts)
    gam = np.random.default_rng(6).normal(size=ia.shape[0])
    dist = np.empty((verts.shape[1], pts.shape[1]))
    v = np.ones((3, pts.shape[1]))
    _step.lattice_velocity(pts, verts, verts.shape[1], ia, ib, gam, 10, CORE * CORE, dist, v)
    ref = 1.0 + segment_velocity_numpy(pts.T, verts[:, ia[:10]].T, verts[:, ib[:10]].T, gam[:10], CORE)
    np.testing.assert_allclose(v.T, ref, rtol=0, atol=REL * np.abs(ref).max())


@pytest.mark.skipif(not HAVE_NUMBA, reason="the stand-alone numba kernel needs numba")
def test_stand_alone_kernel_shares_the_term() -> None:
    verts, ia, ib = _lattice()
    pts = _points(verts)
    gam = np.random.default_rng(7).normal(size=ia.shape[0])
    a, b = verts[:, ia].T, verts[:, ib].T
    ref = segment_velocity_numpy(pts.T, a, b, gam, CORE)
    np.testing.assert_allclose(segment_velocity_numba(pts.T, a, b, gam, CORE), ref, rtol=0, atol=REL * np.abs(ref).max())
