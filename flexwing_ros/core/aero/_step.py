"""The unsteady vortex-lattice step compiled whole (docs/uvlm.md, "The compiled step").

Two kernels per step, with the buffers of one lattice shape allocated once (:class:`StepBuffers`):

* :func:`geometry_kernel`: rings, collocation points, normals, areas and the kinematic velocity
  V_inf - v_motion at the collocation points (the gust, a Python callable, is added between the
  two kernels);
* :func:`solve_kernel`: the bound segments' unit influences (each segment once, shared by the two
  rings it bounds), the influence matrix, the wake convection and merge (``wake_merge_ratio``),
  the velocity of the merged wake's segments at the collocation points (each unique segment once,
  carrying its net circulation), the solve with a held inverse and iterative refinement, the
  velocity of Eq. 55, dGamma/dt and the Eq. 55 loads.

Everything is the arithmetic of the numpy engine in :mod:`.solver` (the reference, kept and
selectable with ``UVLMConfig.step_kernel = "reference"``), in the same order where it matters;
``test/aero/test_aero_compiled_step.py`` holds the two equal.

The solve. The lattice deforms every step, so its influence matrix A changes, but only a little.
The kernel keeps the inverse M of an earlier A and solves the current one exactly by iterative
refinement x <- x + M (b - A x) until ||b - A x|| <= REFINE_TOL ||b||. The contraction per sweep is
||I - M A||, small while the geometry stays close to the factored one; when REFINE_SWEEPS sweeps
do not reach the tolerance, or a sweep stops contracting (the residual falls by less than half),
A is inverted afresh. REFINE_TOL = 1e-13: ten times the round-off floor of the residual of a
64..256-square system with O(1) entries (~sqrt(P) eps |A| |x|), and below the round-off of a fresh
LU solve (cond(A) eps ~ 1e-14), so the refined solution is as good as a fresh one.

The Biot-Savart loops run over the evaluation points innermost (structure of arrays): each point
accumulates its own sum in segment order, so the loop vectorizes without reassociating any sum
(fastmath only contracts multiply-adds, allows reciprocals and ignores the sign of zero), and
``error_model="numpy"`` drops the division-by-zero check that would otherwise keep every loop
scalar (the denominators are guarded: the cut-off, the panel-area check). Segments are vertex
index pairs into a lattice's vertices, so each vertex's distance to each point is computed once
(:func:`vertex_distances`) and shared by the segments that meet there, and the term itself is
:func:`.biot_savart.segment_term`, the one every compiled Biot-Savart kernel inlines.
"""

from __future__ import annotations

import math

import numpy as np

from flexwing_ros.core._backend import njit
from flexwing_ros.core.aero.biot_savart import distance, segment_constants, segment_term

FOUR_PI = 4.0 * math.pi
#: Relative residual the refined solve reaches (module doc).
REFINE_TOL = 1.0e-13
#: Refinement sweeps allowed before the held inverse is renewed.
REFINE_SWEEPS = 3

_FM = {"contract", "arcp", "nsz"}

# Indices of the int64 counter array held by StepBuffers.
HAVE_INV, FACTORIZATIONS, SWEEPS, LAST_SWEEPS, SOLVES = 0, 1, 2, 3, 4
# Indices of the float parameter array passed to solve_kernel.
P_CORE, P_RHO, P_DT, P_SECOND, P_MIRROR, P_AREA, P_CHORD = 0, 1, 2, 3, 4, 5, 6
# Rows of the (8, 3) vector array: v_inf, mirror matrix (3 rows), mirror point, moment point, pitch axis,
# lift axis.
V_INF, V_R0, V_O, V_REF, V_AXIS, V_UP = 0, 1, 4, 5, 6, 7


@njit(cache=True, nogil=True, fastmath=_FM, error_model="numpy")
def vertex_distances(pts, verts, n_v, core2, dist):  # type: ignore[no-untyped-def]
    """dist[v, p] = |pts[:, p] - verts[:, v]| beyond the cut-off, else 0 (biot_savart.distance),
    for the first n_v vertices (3, V): computed once per vertex and point, shared by the two to
    four segments that meet at the vertex (the square root is the costly part of a term)."""
    px, py, pz = pts[0], pts[1], pts[2]
    for v in range(n_v):
        ax, ay, az = verts[0, v], verts[1, v], verts[2, v]
        row = dist[v]
        for p in range(px.shape[0]):
            row[p] = distance(px[p], py[p], pz[p], ax, ay, az, core2)


@njit(cache=True, nogil=True, fastmath=_FM, error_model="numpy")
def unit_field(pts, verts, ia, ib, n_seg, dist, core2, out):  # type: ignore[no-untyped-def]
    """out[s, :, p]: velocity at the points pts (3, P) of the unit segment s from vertex ia[s] to
    vertex ib[s] of verts (3, V), for the first n_seg segments (1/m); dist from
    :func:`vertex_distances`. The loop over the points is innermost and vectorizes."""
    px, py, pz = pts[0], pts[1], pts[2]
    for s in range(n_seg):
        a, b = ia[s], ib[s]
        ax, ay, az, bx, by, bz = verts[0, a], verts[1, a], verts[2, a], verts[0, b], verts[1, b], verts[2, b]
        k = segment_constants(ax, ay, az, bx, by, bz, core2)
        da, db = dist[a], dist[b]
        for p in range(px.shape[0]):
            f, cx, cy, cz = segment_term(px[p], py[p], pz[p], ax, ay, az, bx, by, bz, k, da[p], db[p])
            f = f / FOUR_PI
            out[s, 0, p] = f * cx
            out[s, 1, p] = f * cy
            out[s, 2, p] = f * cz


@njit(cache=True, nogil=True, fastmath=_FM, error_model="numpy")
def add_field(pts, verts, ia, ib, gam, n_seg, dist, core2, v):  # type: ignore[no-untyped-def]
    """v (3, P) += velocity at the points pts (3, P) of the first n_seg segments ia[s] -> ib[s]
    of verts (3, V) carrying gam[s] (m/s): the wake's Biot-Savart loop (each point sums in
    segment order, so the vectorized loop reassociates nothing)."""
    px, py, pz = pts[0], pts[1], pts[2]
    vx, vy, vz = v[0], v[1], v[2]
    for s in range(n_seg):
        a, b = ia[s], ib[s]
        ax, ay, az, bx, by, bz = verts[0, a], verts[1, a], verts[2, a], verts[0, b], verts[1, b], verts[2, b]
        k = segment_constants(ax, ay, az, bx, by, bz, core2)
        da, db = dist[a], dist[b]
        g = gam[s] / FOUR_PI
        for p in range(px.shape[0]):
            f, cx, cy, cz = segment_term(px[p], py[p], pz[p], ax, ay, az, bx, by, bz, k, da[p], db[p])
            f = g * f
            vx[p] += f * cx
            vy[p] += f * cy
            vz[p] += f * cz


@njit(cache=True, nogil=True, error_model="numpy")
def lattice_velocity(pts, verts, n_v, ia, ib, gam, n_seg, core2, dist, v):  # type: ignore[no-untyped-def]
    """v (3, P) += velocity at pts of the segments ia -> ib (carrying gam) of a lattice whose
    n_v vertices are verts (3, V): the distances, then the terms (benchmarks/bench_uvlm.py)."""
    vertex_distances(pts, verts, n_v, core2, dist)
    add_field(pts, verts, ia, ib, gam, n_seg, dist, core2, v)


@njit(cache=True, nogil=True, error_model="numpy")
def geometry_kernel(grid, gvel, moving, v_inf, rings, colloc, normals, areas, kin):  # type: ignore[no-untyped-def]
    """Lattice geometry of ``grid`` (M+1, N+1, 3) into the buffers, and V_inf - v_motion.

    Returns the grid's mean chord (settings.mean_chord), m, or -2.0 for a non-finite grid, -1.0
    for a degenerate panel (zero area or zero-length edge).
    """
    m1, n1 = grid.shape[0], grid.shape[1]
    m, n = m1 - 1, n1 - 1
    finite = True
    for i in range(m1):
        for j in range(n1):
            for k in range(3):
                if not math.isfinite(grid[i, j, k]):
                    finite = False
    if not finite:
        return -2.0
    chord = 0.0
    for j in range(n1):
        dx = grid[m, j, 0] - grid[0, j, 0]
        dy = grid[m, j, 1] - grid[0, j, 1]
        dz = grid[m, j, 2] - grid[0, j, 2]
        chord += math.sqrt(dx * dx + dy * dy + dz * dz)
    chord /= n1
    for i in range(m):
        for j in range(n1):
            for k in range(3):
                rings[i, j, k] = grid[i, j, k] + 0.25 * (grid[i + 1, j, k] - grid[i, j, k])
    for j in range(n1):
        for k in range(3):
            rings[m, j, k] = grid[m, j, k] + 0.25 * (grid[m, j, k] - grid[m - 1, j, k])
    bad = 0
    for i in range(m):
        for j in range(n):
            for k in range(3):
                a = grid[i, j, k] + 0.75 * (grid[i + 1, j, k] - grid[i, j, k])
                b = grid[i, j + 1, k] + 0.75 * (grid[i + 1, j + 1, k] - grid[i, j + 1, k])
                colloc[i, j, k] = 0.5 * (a + b)
                if moving:
                    va = gvel[i, j, k] + 0.75 * (gvel[i + 1, j, k] - gvel[i, j, k])
                    vb = gvel[i, j + 1, k] + 0.75 * (gvel[i + 1, j + 1, k] - gvel[i, j + 1, k])
                    kin[i, j, k] = v_inf[k] - 0.5 * (va + vb)
                else:
                    kin[i, j, k] = v_inf[k] - 0.0
            d1x = grid[i + 1, j + 1, 0] - grid[i, j, 0]
            d1y = grid[i + 1, j + 1, 1] - grid[i, j, 1]
            d1z = grid[i + 1, j + 1, 2] - grid[i, j, 2]
            d2x = grid[i, j + 1, 0] - grid[i + 1, j, 0]
            d2y = grid[i, j + 1, 1] - grid[i + 1, j, 1]
            d2z = grid[i, j + 1, 2] - grid[i + 1, j, 2]
            cx = d2y * d1z - d2z * d1y
            cy = d2z * d1x - d2x * d1z
            cz = d2x * d1y - d2y * d1x
            ar = 0.5 * math.sqrt(cx * cx + cy * cy + cz * cz)
            if not ar > 0.0:
                bad = 1
                ar = 1.0
            areas[i, j] = ar
            normals[i, j, 0] = cx / (2.0 * ar)
            normals[i, j, 1] = cy / (2.0 * ar)
            normals[i, j, 2] = cz / (2.0 * ar)
            ch = 0.0
            sp = 0.0
            for k in range(3):
                c = 0.5 * ((grid[i + 1, j, k] + grid[i + 1, j + 1, k]) - (grid[i, j, k] + grid[i, j + 1, k]))
                s = 0.5 * ((grid[i, j + 1, k] + grid[i + 1, j + 1, k]) - (grid[i, j, k] + grid[i + 1, j, k]))
                ch += c * c
                sp += s * s
            if not (ch > 0.0 and sp > 0.0):
                bad = 1
    return -1.0 if bad else chord


@njit(cache=True, nogil=True, error_model="numpy")
def _cross(ax, ay, az, bx, by, bz):  # type: ignore[no-untyped-def]
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(cache=True, nogil=True, fastmath=_FM, error_model="numpy")
def _segment_field(pts, vecs, mirror, core2, verts, n_v, ia, ib, n_seg, dist, infl, img, imgpts):  # type: ignore[no-untyped-def]
    """infl[s, :, p] for the n_seg segments ia -> ib of verts: unit influences, with the image wing."""
    vertex_distances(pts, verts, n_v, core2, dist)
    unit_field(pts, verts, ia, ib, n_seg, dist, core2, infl)
    if mirror:
        vertex_distances(imgpts, verts, n_v, core2, dist)
        n_p = pts.shape[1]
        for s in range(n_seg):
            unit_field(imgpts, verts, ia[s:s + 1], ib[s:s + 1], 1, dist, core2, img)
            for k in range(3):
                r0 = vecs[V_R0, k]
                r1 = vecs[V_R0 + 1, k]
                r2 = vecs[V_R0 + 2, k]
                for p in range(n_p):
                    # (seg_img @ R)[k] = sum_l seg_img[l] R[l, k]
                    infl[s, k, p] = infl[s, k, p] + (img[0, 0, p] * r0 + img[0, 1, p] * r1 + img[0, 2, p] * r2)


@njit(cache=True, nogil=True, error_model="numpy")
def _matvec_t(mat_t, x, out):  # type: ignore[no-untyped-def]
    """out = mat @ x with mat held transposed (mat_t[l, p] = mat[p, l])."""
    n = x.shape[0]
    for p in range(out.shape[0]):
        out[p] = 0.0
    for l in range(n):
        xl = x[l]
        for p in range(out.shape[0]):
            out[p] += mat_t[l, p] * xl


@njit(cache=True, nogil=True, error_model="numpy")
def _norm(v):  # type: ignore[no-untyped-def]
    s = 0.0
    for i in range(v.shape[0]):
        s += v[i] * v[i]
    return math.sqrt(s)


@njit(cache=True, nogil=True, error_model="numpy")
def _held_solve(aic_t, minv_t, b, counters, x, r, dx):  # type: ignore[no-untyped-def]
    """x = A^-1 b by refinement with the held inverse (module doc); A and M held transposed."""
    nb = _norm(b)
    fresh = counters[HAVE_INV] == 0
    done = False
    sweeps = 0
    for attempt in range(2):
        if fresh:
            # minv_t = inv(A^T) = inv(A)^T
            minv_t[:, :] = np.linalg.inv(aic_t)
            counters[HAVE_INV] = 1
            counters[FACTORIZATIONS] += 1
        # x = M b with M = minv_t^T
        _apply_inv(minv_t, b, x)
        prev = math.inf
        sweeps = 0
        while True:
            _matvec_t(aic_t, x, r)
            for p in range(b.shape[0]):
                r[p] = b[p] - r[p]
            nr = _norm(r)
            if nr <= REFINE_TOL * nb:
                done = True
                break
            if sweeps >= REFINE_SWEEPS or nr > 0.5 * prev:
                break
            _apply_inv(minv_t, r, dx)
            for p in range(b.shape[0]):
                x[p] += dx[p]
            sweeps += 1
            prev = nr
        if done or fresh:
            break
        fresh = True
    counters[SWEEPS] += sweeps
    counters[LAST_SWEEPS] = sweeps
    counters[SOLVES] += 1
    return done


@njit(cache=True, nogil=True, error_model="numpy")
def _apply_inv(minv_t, r, out):  # type: ignore[no-untyped-def]
    """out = M r with M = minv_t^T: out[l] = sum_p minv_t[p, l] r[p]."""
    n = r.shape[0]
    for l in range(n):
        out[l] = 0.0
    for p in range(n):
        rp = r[p]
        for l in range(n):
            out[l] += minv_t[p, l] * rp


@njit(cache=True, nogil=True, error_model="numpy")
def packed_size(m, n, kw):  # type: ignore[no-untyped-def]
    """Length of the one array :func:`solve_kernel` returns (one boxed result, not twelve)."""
    return 2 * m * n + kw * n + 12 * m * n + m * n + 3 + 3 + 9 + n


@njit(cache=True, nogil=True, error_model="numpy")
def unpack(flat, m, n, kw):  # type: ignore[no-untyped-def]
    """Views of the packed result: gamma, dgamma_dt (M, N), gamma_wake (K, N), velocity, forces,
    points, couples (M, N, 3), delta_p (M, N), force, moment (3,), scalars (9,) (the loads'
    eight, then 1.0 when the refined solve converged), spanwise_cl (N,)."""
    mn = m * n
    o = 0
    gamma = flat[o : o + mn].reshape((m, n))
    o += mn
    dgdt = flat[o : o + mn].reshape((m, n))
    o += mn
    gw = flat[o : o + kw * n].reshape((kw, n))
    o += kw * n
    vel = flat[o : o + 3 * mn].reshape((m, n, 3))
    o += 3 * mn
    forces = flat[o : o + 3 * mn].reshape((m, n, 3))
    o += 3 * mn
    pts = flat[o : o + 3 * mn].reshape((m, n, 3))
    o += 3 * mn
    couples = flat[o : o + 3 * mn].reshape((m, n, 3))
    o += 3 * mn
    delta_p = flat[o : o + mn].reshape((m, n))
    o += mn
    total = flat[o : o + 3]
    o += 3
    moment = flat[o : o + 3]
    o += 3
    scalars = flat[o : o + 9]
    o += 9
    spanwise = flat[o : o + n]
    return gamma, dgdt, gw, vel, forces, pts, couples, delta_p, total, moment, scalars, spanwise


@njit(cache=True, nogil=True, error_model="numpy")
def solve_kernel(grid, rings, colloc, normals, areas, kin, gamma_old, gamma_prev, gw_old, wake_grid, starts,
                 prm, vecs, infl, img, aic_t, minv_t, counters, verts, bia, bib, wverts, wia, wib, ws, dist,
                 work):  # type: ignore[no-untyped-def]
    """The rest of the unsteady step (module doc); returns one fresh array (not a buffer) that
    :func:`unpack` splits into the step's results."""
    m, n = gamma_old.shape
    n_p = m * n
    core = prm[P_CORE]
    core2 = core * core
    mirror = prm[P_MIRROR] != 0.0
    # Points as structure of arrays, and their images.
    pts = work[0:3]
    ipts = work[3:6]
    for i in range(m):
        for j in range(n):
            p = i * n + j
            for k in range(3):
                pts[k, p] = colloc[i, j, k]
    if mirror:
        for p in range(n_p):
            d0 = pts[0, p] - vecs[V_O, 0]
            d1 = pts[1, p] - vecs[V_O, 1]
            d2 = pts[2, p] - vecs[V_O, 2]
            for k in range(3):
                ipts[k, p] = d0 * vecs[V_R0, k] + d1 * vecs[V_R0 + 1, k] + d2 * vecs[V_R0 + 2, k] + vecs[V_O, k]
    # Bound segments (lattice.grid_segments order, StepBuffers.bia/bib): spanwise (i, j)
    # r[i, j+1] -> r[i, j], then chordwise (i, j) r[i, j] -> r[i+1, j]; vertex (i, j) is i (N+1) + j.
    n_span = (m + 1) * n
    n1 = n + 1
    for i in range(m + 1):
        for j in range(n1):
            for k in range(3):
                verts[k, i * n1 + j] = rings[i, j, k]
    n_bound = bia.shape[0]
    _segment_field(pts, vecs, mirror, core2, verts, (m + 1) * n1, bia, bib, n_bound, dist, infl, img, ipts)
    # Influence matrix, transposed: aic_t[l, p] = (ring l's velocity at p) . n_p.
    for i in range(m):
        for j in range(n):
            l = i * n + j
            s_lead = i * n + j
            s_back = (i + 1) * n + j
            s_left = n_span + i * (n + 1) + j
            s_right = s_left + 1
            for q in range(m):
                for r_ in range(n):
                    p = q * n + r_
                    acc = 0.0
                    for k in range(3):
                        v = infl[s_lead, k, p] - infl[s_back, k, p] + infl[s_left, k, p] - infl[s_right, k, p]
                        acc += v * normals[q, r_, k]
                    aic_t[l, p] = acc
    # Convect the wake: row k takes row k-1, the row just shed the old trailing-edge circulation.
    kw = gw_old.shape[0]
    flat = np.empty(packed_size(m, n, kw))
    views = unpack(flat, m, n, kw)
    gamma, dgdt, gamma_wake, velocity = views[0], views[1], views[2], views[3]
    for j in range(n):
        gamma_wake[0, j] = gamma_old[m - 1, j]
    for r_ in range(1, kw):
        for j in range(n):
            gamma_wake[r_, j] = gw_old[r_ - 1, j]
    # Merged groups: coarse ring grid rows wake[starts] + wake[kw] (row 0 on the trailing edge),
    # vertex (gi, j) at gi (N+1) + j of wverts.
    n_groups = starts.shape[0]
    cgam = np.empty((n_groups, n))
    for gi in range(n_groups + 1):
        row = starts[gi] if gi < n_groups else kw
        for j in range(n1):
            for k in range(3):
                wverts[k, gi * n1 + j] = rings[m, j, k] if row == 0 else wake_grid[row, j, k]
    for gi in range(n_groups):
        lo = starts[gi]
        hi = starts[gi + 1] if gi + 1 < n_groups else kw
        for j in range(n):
            acc = 0.0
            for r_ in range(lo, hi):
                acc += gamma_wake[r_, j]
            cgam[gi, j] = acc / (hi - lo)
    # Wake segments with non-zero net circulation (lattice.segment_strengths order).
    sw = 0
    for gi in range(n_groups + 1):
        for j in range(n):
            g = (cgam[gi, j] if gi < n_groups else 0.0) - (cgam[gi - 1, j] if gi > 0 else 0.0)
            if g != 0.0:
                wia[sw] = gi * n1 + j + 1
                wib[sw] = gi * n1 + j
                ws[sw] = g
                sw += 1
    for gi in range(n_groups):
        for j in range(n1):
            g = (cgam[gi, j] if j < n else 0.0) - (cgam[gi, j - 1] if j > 0 else 0.0)
            if g != 0.0:
                wia[sw] = gi * n1 + j
                wib[sw] = (gi + 1) * n1 + j
                ws[sw] = g
                sw += 1
    n_wv = (n_groups + 1) * n1
    vw = work[6:9]
    vi = work[9:12]
    vw[:, :] = 0.0
    lattice_velocity(pts, wverts, n_wv, wia, wib, ws, sw, core2, dist, vw)
    if mirror:
        vi[:, :] = 0.0
        lattice_velocity(ipts, wverts, n_wv, wia, wib, ws, sw, core2, dist, vi)
        for p in range(n_p):
            a0, a1, a2 = vi[0, p], vi[1, p], vi[2, p]
            for k in range(3):
                vw[k, p] += a0 * vecs[V_R0, k] + a1 * vecs[V_R0 + 1, k] + a2 * vecs[V_R0 + 2, k]
    # Right-hand side and the solve.
    b = work[12]
    x = work[13]
    r = work[14]
    dx = work[15]
    for i in range(m):
        for j in range(n):
            p = i * n + j
            acc = 0.0
            for k in range(3):
                acc += (kin[i, j, k] + vw[k, p]) * normals[i, j, k]
            b[p] = -acc
    converged = _held_solve(aic_t, minv_t, b, counters, x, r, dx)
    for i in range(m):
        for j in range(n):
            gamma[i, j] = x[i * n + j]
    # Velocity of Eq. 55: kinematic + wake + bound chordwise segments + trailing-edge segments.
    for p in range(n_p):
        for k in range(3):
            vi[k, p] = 0.0
    for i in range(m):
        for j in range(n + 1):
            g = (gamma[i, j] if j < n else 0.0) - (gamma[i, j - 1] if j > 0 else 0.0)
            s2 = n_span + i * (n + 1) + j
            for k in range(3):
                for p in range(n_p):
                    vi[k, p] += infl[s2, k, p] * g
    ind = work[16:19]
    for p in range(n_p):
        for k in range(3):
            ind[k, p] = 0.0
    for j in range(n):
        g = -gamma[m - 1, j]
        s2 = m * n + j
        for k in range(3):
            for p in range(n_p):
                ind[k, p] += infl[s2, k, p] * g
    for i in range(m):
        for j in range(n):
            p = i * n + j
            for k in range(3):
                velocity[i, j, k] = kin[i, j, k] + ((vw[k, p] + vi[k, p]) + ind[k, p])
    # dGamma/dt.
    dt = prm[P_DT]
    for i in range(m):
        for j in range(n):
            if prm[P_SECOND] != 0.0:
                dgdt[i, j] = (3.0 * gamma[i, j] - 4.0 * gamma_old[i, j] + gamma_prev[i, j]) / (2.0 * dt)
            else:
                dgdt[i, j] = (gamma[i, j] - gamma_old[i, j]) / dt
    loads_kernel(grid, rings, normals, areas, gamma, dgdt, velocity, prm, vecs, views[4], views[5], views[6],
                 views[7], views[8], views[9], views[10], views[11])
    views[10][8] = 1.0 if converged else 0.0
    return flat


@njit(cache=True, nogil=True, error_model="numpy")
def loads_kernel(grid, rings, normals, areas, gamma, dgdt, velocity, prm, vecs, forces, pts, couples, delta_p,
                 total, moment, scalars, spanwise):  # type: ignore[no-untyped-def]
    """The Eq. 55 loads of :meth:`.solver._Engine.loads`, term by term in the same order, into
    forces, pts, couples (M, N, 3), delta_p (M, N), total, moment (3,), scalars (8+) = (lift,
    drag, CL, CDi, CM, q, area, chord) and spanwise (N,)."""
    m, n = gamma.shape
    rho = prm[P_RHO]
    mirror = prm[P_MIRROR] != 0.0
    vx, vy, vz = vecs[V_INF, 0], vecs[V_INF, 1], vecs[V_INF, 2]
    u = math.sqrt(vx * vx + vy * vy + vz * vz)
    ex, ey, ez = vx / u, vy / u, vz / u
    q = 0.5 * rho * u * u
    # Chordwise segments' forces and midpoints (m, n+1).
    f_chord = np.empty((m, n + 1, 3))
    mid_chord = np.empty((m, n + 1, 3))
    for i in range(m):
        for j in range(n + 1):
            d = (gamma[i, j] if j < n else 0.0) - (gamma[i, j - 1] if j > 0 else 0.0)
            if mirror and j == 0:
                d = 0.0
            if j == 0:
                wx, wy, wz = velocity[i, 0, 0], velocity[i, 0, 1], velocity[i, 0, 2]
            elif j == n:
                wx, wy, wz = velocity[i, n - 1, 0], velocity[i, n - 1, 1], velocity[i, n - 1, 2]
            else:
                wx = 0.5 * (velocity[i, j, 0] + velocity[i, j - 1, 0])
                wy = 0.5 * (velocity[i, j, 1] + velocity[i, j - 1, 1])
                wz = 0.5 * (velocity[i, j, 2] + velocity[i, j - 1, 2])
            lx = rings[i + 1, j, 0] - rings[i, j, 0]
            ly = rings[i + 1, j, 1] - rings[i, j, 1]
            lz = rings[i + 1, j, 2] - rings[i, j, 2]
            cx, cy, cz = _cross(wx, wy, wz, lx, ly, lz)
            f = rho * d
            f_chord[i, j, 0] = f * cx
            f_chord[i, j, 1] = f * cy
            f_chord[i, j, 2] = f * cz
            for k in range(3):
                mid_chord[i, j, k] = 0.5 * (rings[i + 1, j, k] + rings[i, j, k])
    fl = np.empty(3)
    ff = np.empty(3)
    fb = np.empty(3)
    fcl = np.empty(3)
    fcr = np.empty(3)
    ax = np.empty(3)
    bx = np.empty(3)
    for i in range(m):
        for j in range(n):
            d_lead = gamma[i, j] - (gamma[i - 1, j] if i > 0 else 0.0)
            lx = rings[i, j, 0] - rings[i, j + 1, 0]
            ly = rings[i, j, 1] - rings[i, j + 1, 1]
            lz = rings[i, j, 2] - rings[i, j + 1, 2]
            cx, cy, cz = _cross(velocity[i, j, 0], velocity[i, j, 1], velocity[i, j, 2], lx, ly, lz)
            f = rho * d_lead
            fl[0], fl[1], fl[2] = f * cx, f * cy, f * cz
            front = dgdt[i - 1, j] if i > 0 else 0.0
            a_front = rho * (0.25 * front * areas[i, j])
            a_back = rho * (0.75 * dgdt[i, j] * areas[i, j])
            sl = 1.0 if j == 0 else 0.5
            sr = 1.0 if j == n - 1 else 0.5
            for k in range(3):
                ff[k] = a_front * normals[i, j, k]
                fb[k] = a_back * normals[i, j, k]
                fcl[k] = sl * f_chord[i, j, k]
                fcr[k] = sr * f_chord[i, j + 1, k]
                forces[i, j, k] = fl[k] + (ff[k] + fb[k]) + fcl[k] + fcr[k]
                pts[i, j, k] = 0.5 * (rings[i, j, k] + rings[i, j + 1, k])
            for k in range(3):
                le = 0.5 * (grid[i, j, k] + grid[i, j + 1, k])
                te = 0.5 * (grid[i + 1, j, k] + grid[i + 1, j + 1, k])
                ax[k] = le + 0.125 * (te - le) - pts[i, j, k]
                bx[k] = le + 0.625 * (te - le) - pts[i, j, k]
            c1 = _cross(ax[0], ax[1], ax[2], ff[0], ff[1], ff[2])
            c2 = _cross(bx[0], bx[1], bx[2], fb[0], fb[1], fb[2])
            c3 = _cross(mid_chord[i, j, 0] - pts[i, j, 0], mid_chord[i, j, 1] - pts[i, j, 1],
                        mid_chord[i, j, 2] - pts[i, j, 2], fcl[0], fcl[1], fcl[2])
            c4 = _cross(mid_chord[i, j + 1, 0] - pts[i, j, 0], mid_chord[i, j + 1, 1] - pts[i, j, 1],
                        mid_chord[i, j + 1, 2] - pts[i, j, 2], fcr[0], fcr[1], fcr[2])
            for k in range(3):
                couples[i, j, k] = c1[k] + c2[k] + c3[k] + c4[k]
            delta_p[i, j] = (forces[i, j, 0] * normals[i, j, 0] + forces[i, j, 1] * normals[i, j, 1]
                             + forces[i, j, 2] * normals[i, j, 2]) / areas[i, j]
    total[:] = 0.0
    moment[:] = 0.0
    for i in range(m):
        for j in range(n):
            for k in range(3):
                total[k] += forces[i, j, k]
            c = _cross(pts[i, j, 0] - vecs[V_REF, 0], pts[i, j, 1] - vecs[V_REF, 1], pts[i, j, 2] - vecs[V_REF, 2],
                       forces[i, j, 0], forces[i, j, 1], forces[i, j, 2])
            for k in range(3):
                moment[k] += c[k] + couples[i, j, k]
    upx, upy, upz = vecs[V_UP, 0], vecs[V_UP, 1], vecs[V_UP, 2]
    de = upx * ex + upy * ey + upz * ez
    lx, ly, lz = upx - de * ex, upy - de * ey, upz - de * ez
    ln = math.sqrt(lx * lx + ly * ly + lz * lz)
    lx, ly, lz = lx / ln, ly / ln, lz / ln
    area = prm[P_AREA]
    if not area > 0.0:
        area = 0.0
        for i in range(m):
            for j in range(n):
                area += areas[i, j]
    chord = prm[P_CHORD]
    axx, axy, axz = vecs[V_AXIS, 0], vecs[V_AXIS, 1], vecs[V_AXIS, 2]
    an = math.sqrt(axx * axx + axy * axy + axz * axz)
    lift = total[0] * lx + total[1] * ly + total[2] * lz
    drag = total[0] * ex + total[1] * ey + total[2] * ez
    cm = (moment[0] * axx / an + moment[1] * axy / an + moment[2] * axz / an) / (q * area * chord)
    for j in range(n):
        sl_ = 0.0
        sa = 0.0
        for i in range(m):
            sl_ += forces[i, j, 0] * lx + forces[i, j, 1] * ly + forces[i, j, 2] * lz
            sa += areas[i, j]
        spanwise[j] = sl_ / (q * sa)
    scalars[0] = lift
    scalars[1] = drag
    scalars[2] = lift / (q * area)
    scalars[3] = drag / (q * area)
    scalars[4] = cm
    scalars[5] = q
    scalars[6] = area
    scalars[7] = chord
    return 0


class StepBuffers:
    """Work arrays of one lattice shape (M, N) and wake (K rows, ``starts`` groups), and the held
    inverse. Only the kernels write them; no array handed out aliases them."""

    def __init__(self, m: int, n: int, k_wake: int, starts: np.ndarray) -> None:
        p = m * n
        self.shape = (m, n, k_wake, tuple(int(s) for s in starts))
        self.starts = np.ascontiguousarray(starts, dtype=np.int64)
        g = self.starts.shape[0]
        n_bound = (m + 1) * n + m * (n + 1)
        n_wake = (g + 1) * n + g * (n + 1)
        self.rings = np.empty((m + 1, n + 1, 3))
        self.colloc = np.empty((m, n, 3))
        self.normals = np.empty((m, n, 3))
        self.areas = np.empty((m, n))
        self.kin = np.empty((m, n, 3))
        self.infl = np.empty((n_bound, 3, p))
        self.img = np.empty((1, 3, p))
        self.aic_t = np.empty((p, p))
        self.minv_t = np.empty((p, p))
        n1 = n + 1
        # Bound lattice vertices (3, (M+1)(N+1)) and its segments' vertex indices (solve_kernel).
        self.verts = np.empty((3, (m + 1) * n1))
        span = [(i * n1 + j + 1, i * n1 + j) for i in range(m + 1) for j in range(n)]
        chord = [(i * n1 + j, (i + 1) * n1 + j) for i in range(m) for j in range(n1)]
        ends = np.array(span + chord, dtype=np.int64).reshape(-1, 2)
        self.bia = np.ascontiguousarray(ends[:, 0])
        self.bib = np.ascontiguousarray(ends[:, 1])
        self.wverts = np.empty((3, (g + 1) * n1))
        self.wia = np.empty(n_wake, dtype=np.int64)
        self.wib = np.empty(n_wake, dtype=np.int64)
        self.ws = np.empty(n_wake)
        self.dist = np.empty((max(self.verts.shape[1], self.wverts.shape[1]), p))
        self.work = np.empty((19, p))
        self.zeros_grid = np.zeros((m + 1, n + 1, 3))
        # Python slices of the packed result (solve_kernel / unpack), computed once.
        mn = m * n
        sizes = [(mn, (m, n)), (mn, (m, n)), (k_wake * n, (k_wake, n))] + [(3 * mn, (m, n, 3))] * 4 + [
            (mn, (m, n)), (3, (3,)), (3, (3,)), (9, (9,)), (n, (n,))]
        self._slices = []
        o = 0
        for size, shape in sizes:
            self._slices.append((o, o + size, shape))
            o += size

    def unpack(self, flat: np.ndarray) -> list[np.ndarray]:
        """Views of the packed result in :func:`unpack`'s order (one fresh array per step)."""
        return [flat[a:b].reshape(shape) for a, b, shape in self._slices]


__all__ = ["REFINE_SWEEPS", "REFINE_TOL", "StepBuffers", "geometry_kernel", "loads_kernel", "lattice_velocity", "solve_kernel"]
