"""The beam's evaluation and Newmark-Newton step compiled whole (numba; issue 12).

:func:`evaluate_kernel` does in one pass what :meth:`StrainBeam.evaluate` does with ~100 numpy
operations: the root-to-tip node recursion, the station states (nodes, quadrature points, point
masses), the inertial forces, the applied loads (dead and follower nodal loads, distributed loads,
gravity), their projection ``J^T`` and, when asked, the mass matrix. :func:`newmark_kernel` runs
the whole modified-Newton loop of :meth:`NewmarkIntegrator._attempt` around it, with its own
Cholesky factorization (no BLAS: the result does not depend on the BLAS kernel).

All scratch lives in one flat buffer per beam (:class:`Workspace`), carved into views inside the
kernels, so a step allocates nothing but its outputs. The numpy reference is
:meth:`StrainBeam.evaluate` with ``kinematics.USE_COMPILED`` off and ``NewmarkIntegrator._attempt``'s
Python loop; ``test/beam/test_beam_compiled_step.py`` holds them equal to round-off.

The mass matrix is built by composite sums instead of forming the station Jacobians: for element
blocks ``i < j`` every mass station past element j moves with ``Jc,i = A'_i - [p] B_i`` (with
``A'_i = A_i + [R_(i+1)] B_i`` and p the absolute mass centre), so
``M_ij = A'_i^T Z_j[:3] + B_i^T Z_j[3:]`` with ``Z_j`` the inertial wrench (force, moment about
the origin) of unit strain accelerations of element j: O(N^2) 6x6 products instead of O(N^3).
"""

from __future__ import annotations

import math

import numpy as np

from flexwing_ros.core._backend import njit

from ._kernels import combine_kernel, element_local_kernel, inertia_kernel, project_kernel, recursion_kernel


def buffer_size(N: int, K: int, Km: int) -> int:
    """Length of the flat scratch buffer carved by :func:`_views` (N elements, K stations, Km masses)."""
    elem = 3 * 6 + 9 + 3 + 2 * 18 + 4 * 3 + 2 * 18 + 2 * 36 + 1 + 3 + 9 + 18 + 6
    node = 9 + 5 * 3
    station = 3 * 6 + 3 + 9 + 3 + 2 * 18 + 4 * 3 + 9 + 15 + 9 + 15 + 2 * 18 + 2 * 3
    masses = 3 + 9 + 2 * 3
    return N * elem + (N + 1) * node + K * station + Km * masses + 36 * N * N


@njit(cache=True)
def _t2(buf, o, a, b):  # type: ignore[no-untyped-def]
    return buf[o:o + a * b].reshape((a, b)), o + a * b


@njit(cache=True)
def _t3(buf, o, a, b, c):  # type: ignore[no-untyped-def]
    return buf[o:o + a * b * c].reshape((a, b, c)), o + a * b * c


@njit(cache=True)
def _t4(buf, o, a, b, c, d):  # type: ignore[no-untyped-def]
    return buf[o:o + a * b * c * d].reshape((a, b, c, d)), o + a * b * c * d


@njit(cache=True)
def _views(buf, N, K, Km):  # type: ignore[no-untyped-def]
    """Carve the scratch arrays out of ``buf`` (layout fixed by N, K, Km); arrays used side by side
    are carved as one stack and split."""
    o = 0
    e3, o = _t3(buf, o, 3, N, 6)  # element strains, rates, accelerations
    nE, o = _t3(buf, o, N, 3, 3)  # element-end locals
    n5, o = _t3(buf, o, 5, N, 3)
    nab, o = _t4(buf, o, 2, N, 3, 6)
    C, o = _t3(buf, o, N + 1, 3, 3)  # node recursion
    r5, o = _t3(buf, o, 5, N + 1, 3)
    AB, o = _t4(buf, o, 2, N, 3, 6)
    s3, o = _t3(buf, o, 3, K, 6)  # stations: gathered strains and node states, locals, results
    sk0, o = _t2(buf, o, K, 3)
    sE, o = _t3(buf, o, K, 3, 3)
    s5, o = _t3(buf, o, 5, K, 3)
    sab, o = _t4(buf, o, 2, K, 3, 6)
    gC, o = _t3(buf, o, K, 3, 3)
    g5, o = _t3(buf, o, 5, K, 3)
    kC, o = _t3(buf, o, K, 3, 3)
    k5, o = _t3(buf, o, 5, K, 3)
    kAB, o = _t4(buf, o, 2, K, 3, 6)
    FM, o = _t3(buf, o, 2, K, 3)
    rc, o = _t2(buf, o, Km, 3)  # mass stations
    IB, o = _t3(buf, o, Km, 3, 3)
    fm, o = _t3(buf, o, 2, Km, 3)
    ZM, o = _t4(buf, o, 2, N, 6, 6)  # mass-matrix composites, generalized force per element strain
    cm = buf[o:o + N]
    o += N
    cs, o = _t2(buf, o, N, 3)
    cJ, o = _t3(buf, o, N, 3, 3)
    Ap, o = _t3(buf, o, N, 3, 6)
    out6, o = _t2(buf, o, N, 6)
    Mfull, o = _t2(buf, o, 6 * N, 6 * N)
    return (e3, nE, n5[0], nab[0], nab[1], n5[1], n5[2], n5[3], n5[4], C, r5, AB[0], AB[1], s3, sk0, sE,
            s5[0], sab[0], sab[1], s5[1], s5[2], s5[3], s5[4], gC, g5, kC, k5, kAB[0], kAB[1], FM[0], FM[1],
            rc, IB, fm[0], fm[1], ZM[0], ZM[1], cm, cs, cJ, Ap, out6, Mfull)


@njit(cache=True)
def _project_dofs(A, B, R, kR, Ak, Bk, elem, F, Mo, out6, cols, dest):  # type: ignore[no-untyped-def]
    """dest (n,) = the station wrenches (F, Mo) projected on the generalized DOFs (J^T)."""
    project_kernel(A, B, R, kR, Ak, Bk, elem, F, Mo, out6)
    for a in range(cols.shape[0]):
        c = cols[a]
        dest[a] = out6[c // 6, c % 6]


@njit(cache=True)
def _rotate_jacobians(Cr, a, b, outA, outB):  # type: ignore[no-untyped-def]
    """outA[k] = Cr[k] a[k], outB[k] = Cr[k] b[k]: (3, 6) Jacobian blocks turned by (3, 3) rotations."""
    for k in range(outA.shape[0]):
        for i in range(3):
            for j in range(6):
                sA = 0.0
                sB = 0.0
                for m in range(3):
                    sA += Cr[k, i, m] * a[k, m, j]
                    sB += Cr[k, i, m] * b[k, m, j]
                outA[k, i, j] = sA
                outB[k, i, j] = sB


@njit(cache=True, nogil=True)
def evaluate_kernel(  # type: ignore[no-untyped-def]
    q, qd, qdd, moving, want_mass, want_applied,
    lengths, k0, R0, C0, elem, sigma, n_nodes, mass, offset, inertia, qw, cols,
    lnode, ldist, lgrav, lflag, buf, inertial, applied, Mout, nodes_out, rot_out, energy,
):
    """One evaluation at (q, qd, qdd) (generalized DOFs; qd, qdd ignored unless ``moving``).

    Fills ``inertial`` (n,) (zero unless moving), ``applied`` (n,) (zero unless ``want_applied``),
    ``Mout`` (n, n) when ``want_mass``, ``nodes_out`` (5, N+1, 3): positions, velocities, angular
    velocities, accelerations, angular accelerations at the nodes, ``rot_out`` (N+1, 3, 3) their
    C_BG and, when moving, ``energy[0]`` the kinetic energy (StrainBeam.kinetic_energy: it depends
    on q and qd only, and these velocities are computed before, and apart from, the accelerations).

    Loads: ``lnode`` (4, N+1, 3) nodal forces, nodal moments, follower forces, follower moments;
    ``ldist`` (2, N, 3) distributed forces and moments; ``lgrav`` (3,); ``lflag`` (7,) which are on.
    """
    N = lengths.shape[0]
    K = elem.shape[0]
    Km = mass.shape[0]
    n = cols.shape[0]
    (e3, nE, npp, na, nb, nw, npd, nwd, npdd, C, r5, A, B, s3, sk0, sE, sp, sa, sb, sw, spd, swd, spdd,
     gC, g5, kC, k5, Ak, Bk, F, Mo, rc, IB, fin, min_, Zown, Mdiag, cm, cs, cJ, Ap, out6, Mfull) = _views(buf, N, K, Km)
    eps, epsd, epsdd = e3[0], e3[1], e3[2]
    seps, sepsd, sepsdd = s3[0], s3[1], s3[2]
    R, w, v, al, ac = r5[0], r5[1], r5[2], r5[3], r5[4]  # node states (g5 and k5 in the same order)
    kR, kw, kv, kal, ka = k5[0], k5[1], k5[2], k5[3], k5[4]
    level = 2 if moving else 0
    # full strains (rigid ones zero)
    for e in range(N):
        for j in range(6):
            eps[e, j] = 0.0
            epsd[e, j] = 0.0
            epsdd[e, j] = 0.0
    for a in range(n):
        c = cols[a]
        e = c // 6
        j = c - 6 * e
        eps[e, j] = q[a]
        if moving:
            epsd[e, j] = qd[a]
            epsdd[e, j] = qdd[a]
    # element ends and the recursion from the root
    element_local_kernel(eps, k0, lengths, epsd, epsdd, level, True, nE, npp, na, nb, nw, npd, nwd, npdd)
    recursion_kernel(C0, R0, nE, npp, nw, npd, nwd, npdd, level, C, R, w, v, al, ac)
    _rotate_jacobians(C, na, nb, A, B)
    # Stations. The first n_nodes are the nodes themselves (element 0 at sigma 0, then each
    # element's end): the recursion already holds them, bit for bit what the station pass gives.
    nn = n_nodes
    k5[:, :nn] = r5[:, :nn]
    kC[:nn] = C[:nn]
    Ak[0] = 0.0
    Bk[0] = 0.0
    Ak[1:nn] = A[:nn - 1]
    Bk[1:nn] = B[:nn - 1]
    # The mass stations: own element's local motion composed with its start node's state.
    for k in range(nn, K):
        e = elem[k]
        s3[:, k] = e3[:, e]
        sk0[k] = k0[e]
        g5[:, k] = r5[:, e]
        gC[k] = C[e]
    element_local_kernel(seps[nn:], sk0[nn:], sigma[nn:], sepsd[nn:], sepsdd[nn:], level, True, sE[nn:], sp[nn:],
                         sa[nn:], sb[nn:], sw[nn:], spd[nn:], swd[nn:], spdd[nn:])
    combine_kernel(gC[nn:], g5[0, nn:], g5[1, nn:], g5[2, nn:], g5[3, nn:], g5[4, nn:], sE[nn:], sp[nn:], sw[nn:],
                   spd[nn:], swd[nn:], spdd[nn:], level, kC[nn:], kR[nn:], kw[nn:], kv[nn:], kal[nn:], ka[nn:])
    _rotate_jacobians(gC[nn:], sa[nn:], sb[nn:], Ak[nn:], Bk[nn:])
    inertia_kernel(kC[nn:], offset, inertia, mass, kw[nn:], kal[nn:], ka[nn:], moving, rc, IB, fin, min_)
    # inertial forces
    if moving:
        F[:] = 0.0
        Mo[:] = 0.0
        F[nn:nn + Km] = fin
        Mo[nn:nn + Km] = min_
        _project_dofs(A, B, R, kR, Ak, Bk, elem, F, Mo, out6, cols, inertial)
    else:
        for a in range(n):
            inertial[a] = 0.0
    # applied loads
    if want_applied:
        F[:] = 0.0
        Mo[:] = 0.0
        for k in range(nn):
            for i in range(3):
                if lflag[0]:
                    F[k, i] += lnode[0, k, i]
                if lflag[1]:
                    Mo[k, i] += lnode[1, k, i]
                if lflag[2]:
                    F[k, i] += kC[k, i, 0] * lnode[2, k, 0] + kC[k, i, 1] * lnode[2, k, 1] + kC[k, i, 2] * lnode[2, k, 2]
                if lflag[3]:
                    Mo[k, i] += kC[k, i, 0] * lnode[3, k, 0] + kC[k, i, 1] * lnode[3, k, 1] + kC[k, i, 2] * lnode[3, k, 2]
        nq = qw.shape[0]
        for j in range(nq):
            k = nn + j
            e = elem[k]
            for i in range(3):
                if lflag[4]:
                    F[k, i] += ldist[0, e, i] * qw[j]
                if lflag[5]:
                    Mo[k, i] += ldist[1, e, i] * qw[j]
        if lflag[6]:
            for m in range(Km):
                k = nn + m
                f0 = mass[m] * lgrav[0]
                f1 = mass[m] * lgrav[1]
                f2 = mass[m] * lgrav[2]
                F[k, 0] += f0
                F[k, 1] += f1
                F[k, 2] += f2
                Mo[k, 0] += rc[m, 1] * f2 - rc[m, 2] * f1
                Mo[k, 1] += rc[m, 2] * f0 - rc[m, 0] * f2
                Mo[k, 2] += rc[m, 0] * f1 - rc[m, 1] * f0
        _project_dofs(A, B, R, kR, Ak, Bk, elem, F, Mo, out6, cols, applied)
    else:
        for a in range(n):
            applied[a] = 0.0
    if want_mass:
        _mass_matrix(N, nn, R, A, B, kR, Ak, Bk, elem, mass, rc, IB, Zown, Mdiag, cm, cs, cJ, Ap, Mfull)
        for a in range(n):
            for b in range(n):
                Mout[a, b] = Mfull[cols[a], cols[b]]
    if moving:
        T = 0.0
        for m in range(Km):
            k = nn + m
            wx, wy, wz = kw[k, 0], kw[k, 1], kw[k, 2]
            vx = kv[k, 0] + (wy * rc[m, 2] - wz * rc[m, 1])
            vy = kv[k, 1] + (wz * rc[m, 0] - wx * rc[m, 2])
            vz = kv[k, 2] + (wx * rc[m, 1] - wy * rc[m, 0])
            rot = 0.0
            for i in range(3):
                rot += kw[k, i] * (IB[m, i, 0] * wx + IB[m, i, 1] * wy + IB[m, i, 2] * wz)
            T += mass[m] * (vx * vx + vy * vy + vz * vz) + rot
        energy[0] = 0.5 * T
    nodes_out[0] = kR[:nn]
    nodes_out[1] = kv[:nn]
    nodes_out[2] = kw[:nn]
    nodes_out[3] = ka[:nn]
    nodes_out[4] = kal[:nn]
    rot_out[:] = kC[:nn]


@njit(cache=True)
def _mass_matrix(N, nn, R, A, B, kR, Ak, Bk, elem, mass, rc, IB, Zown, Mdiag, cm, cs, cJ, Ap, Mfull):  # type: ignore[no-untyped-def]
    """Full (6N, 6N) mass matrix by composite sums (module docstring)."""
    Km = mass.shape[0]
    Jc = np.empty((3, 6))
    p = np.empty(3)
    Z = np.empty((6, 6))
    mS = 0.0
    sS = np.zeros(3)
    JS = np.zeros((3, 3))
    for e in range(N):
        cm[e] = 0.0
        for i in range(3):
            cs[e, i] = 0.0
            for j in range(3):
                cJ[e, i, j] = 0.0
        for i in range(6):
            for j in range(6):
                Zown[e, i, j] = 0.0
                Mdiag[e, i, j] = 0.0
        # A' = A + [R_(e+1)] B
        r = R[e + 1]
        for j in range(6):
            b0, b1, b2 = B[e, 0, j], B[e, 1, j], B[e, 2, j]
            Ap[e, 0, j] = A[e, 0, j] + (r[1] * b2 - r[2] * b1)
            Ap[e, 1, j] = A[e, 1, j] + (r[2] * b0 - r[0] * b2)
            Ap[e, 2, j] = A[e, 2, j] + (r[0] * b1 - r[1] * b0)
    for m in range(Km):
        k = nn + m
        e = elem[k]
        mk = mass[m]
        for i in range(3):
            p[i] = kR[k, i] + rc[m, i]
        # own-element mass-centre Jacobian Jc = Ak - [rc] Bk
        for j in range(6):
            b0, b1, b2 = Bk[k, 0, j], Bk[k, 1, j], Bk[k, 2, j]
            Jc[0, j] = Ak[k, 0, j] - (rc[m, 1] * b2 - rc[m, 2] * b1)
            Jc[1, j] = Ak[k, 1, j] - (rc[m, 2] * b0 - rc[m, 0] * b2)
            Jc[2, j] = Ak[k, 2, j] - (rc[m, 0] * b1 - rc[m, 1] * b0)
        for j in range(6):
            f0, f1, f2 = mk * Jc[0, j], mk * Jc[1, j], mk * Jc[2, j]
            Zown[e, 0, j] += f0
            Zown[e, 1, j] += f1
            Zown[e, 2, j] += f2
            Zown[e, 3, j] += p[1] * f2 - p[2] * f1 + IB[m, 0, 0] * Bk[k, 0, j] + IB[m, 0, 1] * Bk[k, 1, j] + IB[m, 0, 2] * Bk[k, 2, j]
            Zown[e, 4, j] += p[2] * f0 - p[0] * f2 + IB[m, 1, 0] * Bk[k, 0, j] + IB[m, 1, 1] * Bk[k, 1, j] + IB[m, 1, 2] * Bk[k, 2, j]
            Zown[e, 5, j] += p[0] * f1 - p[1] * f0 + IB[m, 2, 0] * Bk[k, 0, j] + IB[m, 2, 1] * Bk[k, 1, j] + IB[m, 2, 2] * Bk[k, 2, j]
        for i in range(6):
            for j in range(6):
                acc = mk * (Jc[0, i] * Jc[0, j] + Jc[1, i] * Jc[1, j] + Jc[2, i] * Jc[2, j])
                for s in range(3):
                    acc += Bk[k, s, i] * (IB[m, s, 0] * Bk[k, 0, j] + IB[m, s, 1] * Bk[k, 1, j] + IB[m, s, 2] * Bk[k, 2, j])
                Mdiag[e, i, j] += acc
        cm[e] += mk
        pp = p[0] * p[0] + p[1] * p[1] + p[2] * p[2]
        for i in range(3):
            cs[e, i] += mk * p[i]
            # IB - m [p]^2 = IB + m (|p|^2 I - p p^T)
            for j in range(3):
                cJ[e, i, j] += IB[m, i, j] + mk * ((pp if i == j else 0.0) - p[i] * p[j])
    for e in range(N - 1, -1, -1):
        # Z = composite of the stations past element e, then those inside it.
        for j in range(6):
            a0, a1, a2 = Ap[e, 0, j], Ap[e, 1, j], Ap[e, 2, j]
            b0, b1, b2 = B[e, 0, j], B[e, 1, j], B[e, 2, j]
            Z[0, j] = mS * a0 - (sS[1] * b2 - sS[2] * b1)
            Z[1, j] = mS * a1 - (sS[2] * b0 - sS[0] * b2)
            Z[2, j] = mS * a2 - (sS[0] * b1 - sS[1] * b0)
            Z[3, j] = (sS[1] * a2 - sS[2] * a1) + JS[0, 0] * b0 + JS[0, 1] * b1 + JS[0, 2] * b2
            Z[4, j] = (sS[2] * a0 - sS[0] * a2) + JS[1, 0] * b0 + JS[1, 1] * b1 + JS[1, 2] * b2
            Z[5, j] = (sS[0] * a1 - sS[1] * a0) + JS[2, 0] * b0 + JS[2, 1] * b1 + JS[2, 2] * b2
        o = 6 * e
        for i in range(6):
            for j in range(6):
                Mfull[o + i, o + j] = (Ap[e, 0, i] * Z[0, j] + Ap[e, 1, i] * Z[1, j] + Ap[e, 2, i] * Z[2, j]
                                       + B[e, 0, i] * Z[3, j] + B[e, 1, i] * Z[4, j] + B[e, 2, i] * Z[5, j]
                                       + Mdiag[e, i, j])
        for i in range(6):
            for j in range(i + 1, 6):
                s = 0.5 * (Mfull[o + i, o + j] + Mfull[o + j, o + i])
                Mfull[o + i, o + j] = s
                Mfull[o + j, o + i] = s
        for i in range(6):
            for j in range(6):
                Z[i, j] += Zown[e, i, j]
        for u in range(e):
            ou = 6 * u
            for i in range(6):
                for j in range(6):
                    s = (Ap[u, 0, i] * Z[0, j] + Ap[u, 1, i] * Z[1, j] + Ap[u, 2, i] * Z[2, j]
                         + B[u, 0, i] * Z[3, j] + B[u, 1, i] * Z[4, j] + B[u, 2, i] * Z[5, j])
                    Mfull[ou + i, o + j] = s
                    Mfull[o + j, ou + i] = s
        mS += cm[e]
        for i in range(3):
            sS[i] += cs[e, i]
            for j in range(3):
                JS[i, j] += cJ[e, i, j]


@njit(cache=True)
def _matvec_add(Mx, x, out):  # type: ignore[no-untyped-def]
    """out += Mx @ x."""
    n = x.shape[0]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += Mx[i, j] * x[j]
        out[i] += acc


@njit(cache=True)
def cholesky_inplace(S):  # type: ignore[no-untyped-def]
    """Upper Cholesky factor U (S = U^T U) of the SPD matrix S, in place in the upper triangle;
    False if S is not positive definite.

    Written out (no LAPACK) so that the factor does not depend on the BLAS kernel in use; the
    row-oriented outer-product form updates contiguous rows (the compiler vectorizes them).
    """
    n = S.shape[0]
    for j in range(n):
        d = S[j, j]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        S[j, j] = d
        inv = 1.0 / d
        for k in range(j + 1, n):
            S[j, k] *= inv
        for i in range(j + 1, n):
            u = S[j, i]
            for k in range(i, n):
                S[i, k] -= u * S[j, k]
    return True


@njit(cache=True)
def cholesky_solve(U, b, x):  # type: ignore[no-untyped-def]
    """x = (U^T U)^-1 b with U from :func:`cholesky_inplace`."""
    n = b.shape[0]
    for i in range(n):
        x[i] = b[i]
    for i in range(n):  # U^T y = b: column i of U^T is row i of U
        xi = x[i] / U[i, i]
        x[i] = xi
        for k in range(i + 1, n):
            x[k] -= U[i, k] * xi
    for i in range(n - 1, -1, -1):  # U x = y
        s = x[i]
        for k in range(i + 1, n):
            s -= U[i, k] * x[k]
        x[i] = s / U[i, i]


@njit(cache=True)
def _norm(x):  # type: ignore[no-untyped-def]
    s = 0.0
    for i in range(x.shape[0]):
        s += x[i] * x[i]
    return math.sqrt(s)


@njit(cache=True, nogil=True)
def pack_follower_kernel(rotations, forces, moments, gravity, lnode, lgrav, lflag):  # type: ignore[no-untyped-def]
    """The workspace's loads from nodal forces and moments in B (N+1, 3) turned into follower
    loads in each node's frame G (``C_BG^T f``, AeroLoads.beam_loads), plus ``gravity`` (3,) when
    it has 3 entries (none when empty)."""
    nn = forces.shape[0]
    for k in range(nn):
        for i in range(3):
            lnode[2, k, i] = rotations[k, 0, i] * forces[k, 0] + rotations[k, 1, i] * forces[k, 1] + rotations[k, 2, i] * forces[k, 2]
            lnode[3, k, i] = rotations[k, 0, i] * moments[k, 0] + rotations[k, 1, i] * moments[k, 1] + rotations[k, 2, i] * moments[k, 2]
    for i in range(7):
        lflag[i] = False
    lflag[2] = True
    lflag[3] = True
    if gravity.shape[0] == 3:
        for i in range(3):
            lgrav[i] = gravity[i]
        lflag[6] = True


@njit(cache=True)
def _scatter_strains(cols, q, qd, qdd, out):  # type: ignore[no-untyped-def]
    """out (3, N, 6): the full strains, rates and accelerations of the DOF vectors (rigid ones 0)."""
    out[:] = 0.0
    for a in range(cols.shape[0]):
        c = cols[a]
        e = c // 6
        j = c - 6 * e
        out[0, e, j] = q[a]
        out[1, e, j] = qd[a]
        out[2, e, j] = qdd[a]


@njit(cache=True, nogil=True)
def newmark_kernel(  # type: ignore[no-untyped-def]
    q0, qd0, qdd0, dt, alpha, beta, gamma, Kmat, Cmat, D, old, tol, max_iterations, refresh_after,
    lengths, k0, R0, C0, elem, sigma, n_nodes, mass, offset, inertia, qw, cols,
    lnode, ldist, lgrav, lflag, have_loads, buf, inertial, applied, Mm, S, held, rho, vec, nodes_out, rot_out, energy,
    q, qd, qdd, strains_out, info,
):
    """One Newmark attempt with modified Newton (NewmarkIntegrator._attempt, same semantics).

    ``old`` (n,) is the HHT term at t_n (zeros when alpha = 0). ``S`` (n, n) holds the factor of
    the iteration matrix: with ``held`` it already holds one from an earlier step (same dt), used
    while each iteration cuts the residual by ``rho`` or more, else rebuilt at the current iterate.
    Writes the final iterate to q, qd, qdd, the nodal kinematics of the last evaluation to
    ``nodes_out`` and ``info`` = [converged, iterations, residual, S holds a factor, factorizations,
    strain energy]; when converged, also the full (N, 6) strains, rates and accelerations to
    ``strains_out`` (3, N, 6) and the strain energy ``1/2 q^T K q`` to info[5] (what the state's
    message carries). ``vec`` is (3, n) scratch.
    """
    n = q0.shape[0]
    a, b, g = alpha, beta, gamma
    elastic = vec[0]
    r = vec[1]
    x = vec[2]
    for i in range(n):
        qdd[i] = qdd0[i]
        q[i] = q0[i] + dt * qd0[i] + dt * dt * ((0.5 - b) * qdd0[i] + b * qdd[i])
        qd[i] = qd0[i] + dt * ((1.0 - g) * qdd0[i] + g * qdd[i])
    have_chol = held
    stale = held  # the factor is an earlier step's: watch its contraction
    factorizations = 0
    res = np.inf
    res_prev = np.inf
    cq = g / (b * dt)
    ca = 1.0 / (b * dt * dt)
    info[3] = 0.0
    for it in range(1, max_iterations + 1):
        refresh = (not have_chol) or it == refresh_after + 1
        evaluate_kernel(q, qd, qdd, True, refresh, have_loads, lengths, k0, R0, C0, elem, sigma, n_nodes,
                        mass, offset, inertia, qw, cols, lnode, ldist, lgrav, lflag, buf, inertial, applied,
                        Mm, nodes_out, rot_out, energy)
        for i in range(n):
            elastic[i] = 0.0
        _matvec_add(Cmat, qd, elastic)
        _matvec_add(Kmat, q, elastic)
        for i in range(n):
            r[i] = D[i] * (inertial[i] + (1.0 + a) * (elastic[i] - applied[i]) - a * old[i])
        res = _norm(r)
        if not math.isfinite(res):
            break
        ni = 0.0
        ne = 0.0
        na_ = 0.0
        for i in range(n):
            ni += (D[i] * inertial[i]) ** 2
            ne += (D[i] * elastic[i]) ** 2
            na_ += (D[i] * applied[i]) ** 2
        ref = max(math.sqrt(ni), math.sqrt(ne), math.sqrt(na_))
        if res <= tol * ref + tol * 1e-8:
            info[0] = 1.0
            info[1] = it - 1
            info[2] = res
            info[3] = 1.0 if have_chol else 0.0
            info[4] = factorizations
            _scatter_strains(cols, q, qd, qdd, strains_out)
            u = 0.0
            for i in range(n):
                ki = 0.0
                for j in range(n):
                    ki += Kmat[i, j] * q[j]
                u += q[i] * ki
            info[5] = 0.5 * u
            return
        if stale and not refresh and res > rho * res_prev:
            # the held factor no longer contracts fast: rebuild it here (the same iterate,
            # evaluated again for its mass matrix)
            refresh = True
            evaluate_kernel(q, qd, qdd, True, True, have_loads, lengths, k0, R0, C0, elem, sigma, n_nodes,
                            mass, offset, inertia, qw, cols, lnode, ldist, lgrav, lflag, buf, inertial, applied,
                            Mm, nodes_out, rot_out, energy)
        res_prev = res
        if refresh:
            for i in range(n):
                for j in range(n):
                    S[i, j] = D[i] * (Mm[i, j] * ca + (1.0 + a) * (cq * Cmat[i, j] + Kmat[i, j])) * D[j]
            factorizations += 1
            stale = False
            if not cholesky_inplace(S):
                have_chol = False
                break
            have_chol = True
        cholesky_solve(S, r, x)
        for i in range(n):
            dq = -D[i] * x[i]
            q[i] += dq
            qd[i] += cq * dq
            qdd[i] += dq * ca
    info[0] = 0.0
    info[1] = max_iterations
    info[2] = res
    info[3] = 1.0 if have_chol else 0.0
    info[4] = factorizations


class NewmarkOut:
    """What :meth:`Workspace.newmark` returns: the final iterate (q, qd, qdd), the nodal kinematics
    of its last evaluation (``nodes`` (5, N+1, 3) as in evaluate_kernel, ``rot`` (N+1, 3, 3)), and,
    when converged, the full strains (3, N, 6) and the (kinetic, strain) energies of the state."""

    __slots__ = ("q", "qd", "qdd", "nodes", "rot", "strains", "converged", "iterations", "residual",
                 "factor_valid", "factorizations", "energies")

    def __init__(self, q, qd, qdd, nodes, rot, strains) -> None:  # type: ignore[no-untyped-def]
        self.q, self.qd, self.qdd, self.nodes, self.rot, self.strains = q, qd, qdd, nodes, rot, strains
        self.converged = False
        self.iterations = 0
        self.residual = math.inf
        self.factor_valid = False
        self.factorizations = 0
        self.energies: tuple[float, float] | None = None

    def kinematics(self):  # type: ignore[no-untyped-def]
        """The nodal kinematics as a BeamKinematics (views of the output arrays, no copies)."""
        from .kinematics import BeamKinematics

        nd = self.nodes
        return BeamKinematics(nd[0], self.rot, nd[1], nd[2], nd[3], nd[4])


class Workspace:
    """The constant arrays of one beam and the scratch of its compiled evaluation and step.

    Built once per :class:`~flexwing_ros.core.beam.model.StrainBeam` (lazily); not thread-safe:
    one beam evaluates on one thread at a time (as the nodes and analyses use it).
    """

    def __init__(self, lengths, k0, root_position, root_rotation, elem, sigma, n_nodes, mass, offset,  # type: ignore[no-untyped-def]
                 inertia, quad_weight, cols) -> None:
        c = np.ascontiguousarray
        self.lengths = c(lengths, dtype=float)
        self.k0 = c(k0, dtype=float)
        self.R0 = c(root_position, dtype=float)
        self.C0 = c(root_rotation, dtype=float)
        self.elem = c(elem, dtype=np.intp)
        self.sigma = c(sigma, dtype=float)
        self.n_nodes = int(n_nodes)
        self.mass = c(mass, dtype=float)
        self.offset = c(offset, dtype=float)
        self.inertia = c(inertia, dtype=float)
        self.qw = c(quad_weight, dtype=float)
        self.cols = c(cols, dtype=np.intp)
        N, K, Km, n = self.lengths.size, self.elem.size, self.mass.size, self.cols.size
        self.buf = np.zeros(buffer_size(N, K, Km))
        self.inertial = np.zeros(n)
        self.applied = np.zeros(n)
        self.M = np.zeros((n, n))
        self.vec = np.zeros((3, n))
        self.nodes = np.zeros((5, N + 1, 3))
        self.rot = np.zeros((N + 1, 3, 3))
        self.info = np.zeros(6)
        # the kinetic energy of the last moving evaluation, and the (q, qd) it was at
        self.energy = np.zeros(1)
        self.energy_q = np.full(n, np.nan)
        self.energy_qd = np.full(n, np.nan)
        self.zero = np.zeros(n)
        # the loads of the current call (packed once per step)
        self.lnode = np.zeros((4, N + 1, 3))
        self.ldist = np.zeros((2, N, 3))
        self.lgrav = np.zeros(3)
        self.lflag = np.zeros(7, dtype=np.bool_)

    def geometry(self) -> tuple:  # type: ignore[type-arg]
        return (self.lengths, self.k0, self.R0, self.C0, self.elem, self.sigma, self.n_nodes, self.mass,
                self.offset, self.inertia, self.qw, self.cols)

    def evaluate(self, q, qd, qdd, moving: bool, want_mass: bool, want_applied: bool) -> None:  # type: ignore[no-untyped-def]
        """Fill self.inertial, self.applied, self.M (if want_mass), self.nodes, self.rot."""
        z = self.zero
        evaluate_kernel(
            q, z if qd is None else qd, z if qdd is None else qdd, moving, want_mass, want_applied,
            *self.geometry(), self.lnode, self.ldist, self.lgrav, self.lflag, self.buf,
            self.inertial, self.applied, self.M, self.nodes, self.rot, self.energy,
        )
        if moving:
            self._energy_at(q, qd)
        else:
            self.energy_q[:] = np.nan

    def _energy_at(self, q, qd) -> None:  # type: ignore[no-untyped-def]
        self.energy_q[:] = q
        if qd is None:
            self.energy_qd[:] = 0.0
        else:
            self.energy_qd[:] = qd

    def kinetic_energy(self, q, qd) -> float:  # type: ignore[no-untyped-def]
        """T(q, qd), J: from the last evaluation when it was at (q, qd) (a pure function memoized:
        the value is the same bits either way), else from a new one."""
        if not (np.array_equal(q, self.energy_q) and np.array_equal(qd, self.energy_qd)):
            self.evaluate(q, qd, None, True, False, False)
        return float(self.energy[0])

    def newmark(self, q0, qd0, qdd0, dt, alpha, beta, gamma, K, C, D, old, tol, max_iterations,  # type: ignore[no-untyped-def]
                refresh_after, have_loads, factor, held, rho):
        """One Newmark attempt into fresh output arrays: returns a :class:`NewmarkOut`. ``factor``
        (n, n) is the caller's iteration-matrix factor, held (``held``) from an earlier step or
        rebuilt (newmark_kernel)."""
        n = q0.size
        N1 = self.nodes.shape[1]
        out = NewmarkOut(np.empty(n), np.empty(n), np.empty(n), np.empty((5, N1, 3)), np.empty((N1, 3, 3)),
                         np.empty((3, N1 - 1, 6)))
        info = self.info
        newmark_kernel(
            q0, qd0, qdd0, float(dt), float(alpha), float(beta), float(gamma), K, C, D, old, float(tol),
            int(max_iterations), int(refresh_after), *self.geometry(), self.lnode, self.ldist, self.lgrav,
            self.lflag, bool(have_loads), self.buf, self.inertial, self.applied, self.M, factor, bool(held),
            float(rho), self.vec, out.nodes, out.rot, self.energy, out.q, out.qd, out.qdd, out.strains, info,
        )
        out.converged = bool(info[0] > 0.5)
        out.iterations = int(info[1])
        out.residual = float(info[2])
        out.factor_valid = bool(info[3] > 0.5)
        out.factorizations = int(info[4])
        if out.converged:  # the last evaluation was at the returned iterate
            self._energy_at(out.q, out.qd)
            out.energies = (float(self.energy[0]), float(info[5]))
        else:
            self.energy_q[:] = np.nan
        return out

    def node_kinematics(self):  # type: ignore[no-untyped-def]
        """Copies of the last evaluation's nodal kinematics, as a BeamKinematics."""
        from .kinematics import BeamKinematics

        nd = self.nodes
        return BeamKinematics(nd[0].copy(), self.rot.copy(), nd[1].copy(), nd[2].copy(), nd[3].copy(), nd[4].copy())
