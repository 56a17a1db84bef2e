"""Compiled (numba) versions of the per-point kinematic kernels of :mod:`.kinematics`.

The numpy reference implementation is :func:`flexwing_ros.core.beam.kinematics.element_local_numpy`
and friends; ``test/beam/test_beam_kernels.py`` keeps the two equal to round-off. The compiled path
is used when :mod:`flexwing_ros.core._backend` compiles (numba imports and ``FLEXWING_NO_NUMBA`` is
unset): on 16 elements it makes one model evaluation about ten times faster
(``benchmarks/bench_beam.py``), since the numpy version spends its time in the overhead of ~100
small array operations.
"""

from __future__ import annotations

import math

import numpy as np

from flexwing_ros.core._backend import HAVE_NUMBA, njit

#: Whether the kernels below are compiled (else they are never called: the numpy code is used).
AVAILABLE = HAVE_NUMBA


_NT = 11  # Taylor terms, as in so3


def _series_table() -> np.ndarray:
    tab = np.zeros((7, _NT))
    for j, off in enumerate((1, 2, 2, 2, 3, 3, 3)):
        ck = [(-1) ** k / math.factorial(2 * k + off) for k in range(_NT + 2)]
        kind = (0, 0, 1, 2, 0, 1, 2)[j]
        if kind == 0:
            tab[j] = ck[:_NT]
        elif kind == 1:
            tab[j] = [2 * k * ck[k] for k in range(1, _NT + 1)]
        else:
            tab[j] = [4 * k * (k - 1) * ck[k] for k in range(2, _NT + 2)]
    return tab


_TAB = _series_table()


@njit(cache=True)
def _coeffs(t: float, out: np.ndarray) -> None:
    """out = [s, a, a1, a2, b, b1, b2] at angle t (see so3.coefficients)."""
    if t < 1.0:
        t2 = t * t
        for j in range(7):
            acc = _TAB[j, _NT - 1]
            for k in range(_NT - 2, -1, -1):
                acc = acc * t2 + _TAB[j, k]
            out[j] = acc
        return
    sn, cs = math.sin(t), math.cos(t)
    i2 = 1.0 / (t * t)
    i3 = i2 / t
    i4 = i2 * i2
    i5 = i4 / t
    da = sn * i2 - 2.0 * (1.0 - cs) * i3
    dda = cs * i2 - 4.0 * sn * i3 + 6.0 * (1.0 - cs) * i4
    db = -2.0 * i3 - cs * i3 + 3.0 * sn * i4
    ddb = 6.0 * i4 + sn * i3 + 6.0 * cs * i4 - 12.0 * sn * i5
    out[0] = sn / t
    out[1] = (1.0 - cs) * i2
    out[2] = da / t
    out[3] = (dda - da / t) * i2
    out[4] = i2 - sn * i3
    out[5] = db / t
    out[6] = (ddb - db / t) * i2


@njit(cache=True, inline="always")
def _cross(u: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    out[0] = u[1] * v[2] - u[2] * v[1]
    out[1] = u[2] * v[0] - u[0] * v[2]
    out[2] = u[0] * v[1] - u[1] * v[0]


@njit(cache=True)
def _dir1(phi: np.ndarray, u: np.ndarray, w: np.ndarray, c: np.ndarray, out: np.ndarray, tmp: np.ndarray) -> None:
    """d/dt T(phi + t w) u at t = 0 (so3.tangent_directional); tmp: (6, 3) scratch."""
    g1 = tmp[0]
    g2 = tmp[1]
    wu = tmp[2]
    wg1 = tmp[3]
    pwu = tmp[4]
    _cross(phi, u, g1)
    _cross(phi, g1, g2)
    _cross(w, u, wu)
    _cross(w, g1, wg1)
    _cross(phi, wu, pwu)
    pw = phi[0] * w[0] + phi[1] * w[1] + phi[2] * w[2]
    for i in range(3):
        out[i] = c[2] * pw * g1[i] + c[1] * wu[i] + c[5] * pw * g2[i] + c[4] * (wg1[i] + pwu[i])


@njit(cache=True)
def _dir2(phi: np.ndarray, u: np.ndarray, w: np.ndarray, c: np.ndarray, out: np.ndarray, tmp: np.ndarray) -> None:
    """d^2/dt^2 T(phi + t w) u at t = 0 (so3.tangent_second_directional); tmp: (6, 3) scratch."""
    g1 = tmp[0]
    g2 = tmp[1]
    wu = tmp[2]
    wg1 = tmp[3]
    pwu = tmp[4]
    wwu = tmp[5]
    _cross(phi, u, g1)
    _cross(phi, g1, g2)
    _cross(w, u, wu)
    _cross(w, g1, wg1)
    _cross(phi, wu, pwu)
    _cross(w, wu, wwu)
    pw = phi[0] * w[0] + phi[1] * w[1] + phi[2] * w[2]
    ww = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    att = c[3] * pw * pw + c[2] * ww
    btt = c[6] * pw * pw + c[5] * ww
    for i in range(3):
        out[i] = (att * g1[i] + 2.0 * c[2] * pw * wu[i] + btt * g2[i]
                  + 2.0 * c[5] * pw * (wg1[i] + pwu[i]) + 2.0 * c[4] * wwu[i])


@njit(cache=True)
def element_local_kernel(eps, k0, sigma, epsd, epsdd, level, jac, E, p, a, b, w, pd, wd, pdd):  # type: ignore[no-untyped-def]
    """Fill the local element quantities of kinematics.element_local for K points.

    level: 0 positions only, 1 with rates, 2 with rates and accelerations; jac: fill a and b.
    """
    K = sigma.shape[0]
    c = np.empty(7)
    phi = np.empty(3)
    e = np.empty(3)
    P = np.empty((3, 3))
    P2 = np.empty((3, 3))
    T = np.empty((3, 3))
    g1 = np.empty(3)
    g2 = np.empty(3)
    phid = np.empty(3)
    phidd = np.empty(3)
    gd = np.empty(3)
    gdd = np.empty(3)
    tmp = np.empty(3)
    tmp2 = np.empty(3)
    pw = np.empty(3)
    wg1 = np.empty(3)
    acc = np.empty(3)
    scratch = np.empty((6, 3))
    for k in range(K):
        s = sigma[k]
        for i in range(3):
            phi[i] = s * (k0[k, i] + eps[k, 3 + i])
            e[i] = eps[k, i]
        e[0] += 1.0
        t = math.sqrt(phi[0] ** 2 + phi[1] ** 2 + phi[2] ** 2)
        _coeffs(t, c)
        P[0, 0] = 0.0
        P[0, 1] = -phi[2]
        P[0, 2] = phi[1]
        P[1, 0] = phi[2]
        P[1, 1] = 0.0
        P[1, 2] = -phi[0]
        P[2, 0] = -phi[1]
        P[2, 1] = phi[0]
        P[2, 2] = 0.0
        for i in range(3):
            for j in range(3):
                P2[i, j] = P[i, 0] * P[0, j] + P[i, 1] * P[1, j] + P[i, 2] * P[2, j]
        for i in range(3):
            for j in range(3):
                d = 1.0 if i == j else 0.0
                E[k, i, j] = d + c[0] * P[i, j] + c[1] * P2[i, j]
                T[i, j] = d + c[1] * P[i, j] + c[4] * P2[i, j]
        for i in range(3):
            p[k, i] = s * (T[i, 0] * e[0] + T[i, 1] * e[1] + T[i, 2] * e[2])
        if jac:
            # D = a1 g1 phi^T - a skew(e) + b1 g2 phi^T - b (skew(g1) + P skew(e))
            _cross(phi, e, g1)
            _cross(phi, g1, g2)
            for j in range(3):
                # column j of D: derivative along the unit vector e_j
                for i in range(3):
                    tmp[i] = 0.0
                tmp[j] = 1.0
                _cross(tmp, e, tmp2)  # e_j x e = -skew(e) e_j
                # P skew(e) e_j = phi x (e x e_j) = -phi x (e_j x e)
                wxe = tmp2
                _cross(phi, wxe, pw)
                _cross(tmp, g1, wg1)  # e_j x g1 = -skew(g1) e_j
                for i in range(3):
                    Dij = c[2] * g1[i] * phi[j] + c[1] * wxe[i] + c[5] * g2[i] * phi[j] + c[4] * (wg1[i] + pw[i])
                    a[k, i, j] = s * T[i, j]
                    a[k, i, 3 + j] = s * s * Dij
                    b[k, i, j] = 0.0
                    b[k, i, 3 + j] = s * T[i, j]
        if level >= 1:
            for i in range(3):
                gd[i] = epsd[k, i]
                phid[i] = s * epsd[k, 3 + i]
            _dir1(phi, e, phid, c, tmp, scratch)
            for i in range(3):
                w[k, i] = T[i, 0] * phid[0] + T[i, 1] * phid[1] + T[i, 2] * phid[2]
                pd[k, i] = s * (tmp[i] + T[i, 0] * gd[0] + T[i, 1] * gd[1] + T[i, 2] * gd[2])
            if level >= 2:
                for i in range(3):
                    gdd[i] = epsdd[k, i]
                    phidd[i] = s * epsdd[k, 3 + i]
                _dir1(phi, phid, phid, c, tmp, scratch)
                for i in range(3):
                    wd[k, i] = T[i, 0] * phidd[0] + T[i, 1] * phidd[1] + T[i, 2] * phidd[2] + tmp[i]
                _dir2(phi, e, phid, c, tmp, scratch)
                _dir1(phi, gd, phid, c, tmp2, scratch)
                _dir1(phi, e, phidd, c, acc, scratch)
                for i in range(3):
                    pdd[k, i] = s * (tmp[i] + 2.0 * tmp2[i] + acc[i]
                                     + T[i, 0] * gdd[0] + T[i, 1] * gdd[1] + T[i, 2] * gdd[2])


@njit(cache=True)
def combine_kernel(C0, R0, w0, v0, al0, a0, E, p, w, pd, wd, pdd, level, C, R, wk, vk, alk, ak):  # type: ignore[no-untyped-def]
    """Compose a start-node state with local motions (kinematics.station_state), K points."""
    K = p.shape[0]
    r = np.empty(3)
    cw = np.empty(3)
    cpd = np.empty(3)
    t1 = np.empty(3)
    t2 = np.empty(3)
    t3 = np.empty(3)
    for k in range(K):
        for i in range(3):
            r[i] = C0[k, i, 0] * p[k, 0] + C0[k, i, 1] * p[k, 1] + C0[k, i, 2] * p[k, 2]
            R[k, i] = R0[k, i] + r[i]
            for j in range(3):
                C[k, i, j] = C0[k, i, 0] * E[k, 0, j] + C0[k, i, 1] * E[k, 1, j] + C0[k, i, 2] * E[k, 2, j]
        if level == 0:
            for i in range(3):
                wk[k, i] = w0[k, i]
                vk[k, i] = v0[k, i]
                alk[k, i] = al0[k, i]
                ak[k, i] = a0[k, i]
            continue
        for i in range(3):
            cw[i] = C0[k, i, 0] * w[k, 0] + C0[k, i, 1] * w[k, 1] + C0[k, i, 2] * w[k, 2]
            cpd[i] = C0[k, i, 0] * pd[k, 0] + C0[k, i, 1] * pd[k, 1] + C0[k, i, 2] * pd[k, 2]
        _cross(w0[k], r, t1)
        for i in range(3):
            wk[k, i] = w0[k, i] + cw[i]
            vk[k, i] = v0[k, i] + t1[i] + cpd[i]
        if level == 1:
            for i in range(3):
                alk[k, i] = al0[k, i]
                ak[k, i] = a0[k, i]
            continue
        _cross(w0[k], cw, t2)
        for i in range(3):
            alk[k, i] = al0[k, i] + t2[i] + C0[k, i, 0] * wd[k, 0] + C0[k, i, 1] * wd[k, 1] + C0[k, i, 2] * wd[k, 2]
        _cross(al0[k], r, t2)
        _cross(w0[k], t1, t3)  # w x (w x r)
        _cross(w0[k], cpd, t1)
        for i in range(3):
            ak[k, i] = (a0[k, i] + t2[i] + t3[i] + 2.0 * t1[i]
                        + C0[k, i, 0] * pdd[k, 0] + C0[k, i, 1] * pdd[k, 1] + C0[k, i, 2] * pdd[k, 2])


@njit(cache=True)
def recursion_kernel(C0, R0, E, p, w, pd, wd, pdd, level, C, R, wn, vn, aln, an):  # type: ignore[no-untyped-def]
    """Root-to-tip recursion (kinematics.node_recursion): node i+1 from node i and element i."""
    n = p.shape[0]
    for i in range(3):
        R[0, i] = R0[i]
        wn[0, i] = 0.0
        vn[0, i] = 0.0
        aln[0, i] = 0.0
        an[0, i] = 0.0
        for j in range(3):
            C[0, i, j] = C0[i, j]
    for e in range(n):
        combine_kernel(
            C[e:e + 1], R[e:e + 1], wn[e:e + 1], vn[e:e + 1], aln[e:e + 1], an[e:e + 1],
            E[e:e + 1], p[e:e + 1], w[e:e + 1], pd[e:e + 1], wd[e:e + 1], pdd[e:e + 1], level,
            C[e + 1:e + 2], R[e + 1:e + 2], wn[e + 1:e + 2], vn[e + 1:e + 2], aln[e + 1:e + 2], an[e + 1:e + 2],
        )


@njit(cache=True)
def project_kernel(A, B, Rn, Rk, Ak, Bk, elem, F, M, out):  # type: ignore[no-untyped-def]
    """kinematics.project_loads: generalized force (N, 6) from station forces and moments."""
    n = A.shape[0]
    K = Rk.shape[0]
    Fe = np.zeros((n, 3))
    Me = np.zeros((n, 3))
    for i in range(n):
        for j in range(6):
            out[i, j] = 0.0
    rf = np.empty(3)
    for k in range(K):
        e = elem[k]
        for j in range(6):
            acc = 0.0
            for i in range(3):
                acc += Ak[k, i, j] * F[k, i] + Bk[k, i, j] * M[k, i]
            out[e, j] += acc
        _cross(Rk[k], F[k], rf)
        for i in range(3):
            Fe[e, i] += F[k, i]
            Me[e, i] += M[k, i] + rf[i]
    Fp = np.zeros(3)
    Mp = np.zeros(3)
    mr = np.empty(3)
    for e in range(n - 1, -1, -1):
        # Fp, Mp hold the sums over elements e+1 .. n-1.
        _cross(Rn[e + 1], Fp, rf)
        for i in range(3):
            mr[i] = Mp[i] - rf[i]
        for j in range(6):
            acc = 0.0
            for i in range(3):
                acc += A[e, i, j] * Fp[i] + B[e, i, j] * mr[i]
            out[e, j] += acc
        for i in range(3):
            Fp[i] += Fe[e, i]
            Mp[i] += Me[e, i]


@njit(cache=True)
def inertia_kernel(C, offset, inertia, mass, w, al, a, moving, rc, IB, F, M):  # type: ignore[no-untyped-def]
    """Mass-centre offsets rc = C xi, inertia I_B = C I_G C^T and, if moving, the inertial force
    F = m a_c and moment about the reference point M = I_B al + w x I_B w + rc x F (model.evaluate)."""
    K = mass.shape[0]
    CI = np.empty((3, 3))
    ac = np.empty(3)
    t1 = np.empty(3)
    t2 = np.empty(3)
    Iw = np.empty(3)
    for k in range(K):
        for i in range(3):
            rc[k, i] = C[k, i, 0] * offset[k, 0] + C[k, i, 1] * offset[k, 1] + C[k, i, 2] * offset[k, 2]
            for j in range(3):
                CI[i, j] = C[k, i, 0] * inertia[k, 0, j] + C[k, i, 1] * inertia[k, 1, j] + C[k, i, 2] * inertia[k, 2, j]
        for i in range(3):
            for j in range(3):
                IB[k, i, j] = CI[i, 0] * C[k, j, 0] + CI[i, 1] * C[k, j, 1] + CI[i, 2] * C[k, j, 2]
        if not moving:
            continue
        _cross(al[k], rc[k], t1)
        _cross(w[k], rc[k], t2)
        _cross(w[k], t2, ac)
        for i in range(3):
            ac[i] += a[k, i] + t1[i]
            F[k, i] = mass[k] * ac[i]
        for i in range(3):
            Iw[i] = IB[k, i, 0] * w[k, 0] + IB[k, i, 1] * w[k, 1] + IB[k, i, 2] * w[k, 2]
        _cross(w[k], Iw, t1)
        _cross(rc[k], F[k], t2)
        for i in range(3):
            M[k, i] = IB[k, i, 0] * al[k, 0] + IB[k, i, 1] * al[k, 1] + IB[k, i, 2] * al[k, 2] + t1[i] + t2[i]


@njit(cache=True)
def station_jacobians_kernel(A, B, Rn, Rk, Ak, Bk, elem, JR, JT):  # type: ignore[no-untyped-def]
    """kinematics.station_jacobians: fill JR, JT (K, 3, 6N) over all strains (zeros past a station)."""
    K = Rk.shape[0]
    n = A.shape[0]
    d = np.empty(3)
    for k in range(K):
        e = elem[k]
        for i in range(3):
            for c in range(6 * n):
                JR[k, i, c] = 0.0
                JT[k, i, c] = 0.0
        for m in range(e):
            for i in range(3):
                d[i] = Rk[k, i] - Rn[m + 1, i]
            for j in range(6):
                b0, b1, b2 = B[m, 0, j], B[m, 1, j], B[m, 2, j]
                # A - skew(d) B: skew(d) b = d x b
                JR[k, 0, 6 * m + j] = A[m, 0, j] - (d[1] * b2 - d[2] * b1)
                JR[k, 1, 6 * m + j] = A[m, 1, j] - (d[2] * b0 - d[0] * b2)
                JR[k, 2, 6 * m + j] = A[m, 2, j] - (d[0] * b1 - d[1] * b0)
                JT[k, 0, 6 * m + j] = b0
                JT[k, 1, 6 * m + j] = b1
                JT[k, 2, 6 * m + j] = b2
        for i in range(3):
            for j in range(6):
                JR[k, i, 6 * e + j] = Ak[k, i, j]
                JT[k, i, 6 * e + j] = Bk[k, i, j]


@njit(cache=True, nogil=True)
def quaternions_kernel(C, out):  # type: ignore[no-untyped-def]
    """Unit quaternions [x, y, z, w] of rotation matrices C (K, 3, 3) into out (K, 4): the branch of
    the largest of (C_00, C_11, C_22, trace) per matrix, scipy's choice (and so its sign).

    Returns False (out unspecified) when a matrix is not within 1e-12 of a proper rotation
    (scipy first projects those with an SVD: the caller falls back to it)."""
    for r in range(C.shape[0]):
        for i in range(3):
            for j in range(3):
                dot = C[r, i, 0] * C[r, j, 0] + C[r, i, 1] * C[r, j, 1] + C[r, i, 2] * C[r, j, 2]
                if abs(dot - (1.0 if i == j else 0.0)) > 1e-12:
                    return False
        det = (C[r, 0, 0] * (C[r, 1, 1] * C[r, 2, 2] - C[r, 1, 2] * C[r, 2, 1])
               - C[r, 0, 1] * (C[r, 1, 0] * C[r, 2, 2] - C[r, 1, 2] * C[r, 2, 0])
               + C[r, 0, 2] * (C[r, 1, 0] * C[r, 2, 1] - C[r, 1, 1] * C[r, 2, 0]))
        if not det > 0.0:
            return False
        tr = C[r, 0, 0] + C[r, 1, 1] + C[r, 2, 2]
        best = 3
        big = tr
        for i in range(3):
            if C[r, i, i] > big:
                big = C[r, i, i]
                best = i
        if best == 3:
            out[r, 0] = C[r, 2, 1] - C[r, 1, 2]
            out[r, 1] = C[r, 0, 2] - C[r, 2, 0]
            out[r, 2] = C[r, 1, 0] - C[r, 0, 1]
            out[r, 3] = 1.0 + tr
        else:
            i = best
            j = (i + 1) % 3
            k = (i + 2) % 3
            out[r, i] = 1.0 - tr + 2.0 * C[r, i, i]
            out[r, j] = C[r, j, i] + C[r, i, j]
            out[r, k] = C[r, k, i] + C[r, i, k]
            out[r, 3] = C[r, k, j] - C[r, j, k]
        s = math.sqrt(out[r, 0] ** 2 + out[r, 1] ** 2 + out[r, 2] ** 2 + out[r, 3] ** 2)
        for c in range(4):
            out[r, c] /= s
    return True


@njit(cache=True, nogil=True)
def rotations_kernel(q, out):  # type: ignore[no-untyped-def]
    """Rotation matrices (K, 3, 3) into out of quaternions q (K, 4) [x, y, z, w], normalized first."""
    for r in range(q.shape[0]):
        s = math.sqrt(q[r, 0] ** 2 + q[r, 1] ** 2 + q[r, 2] ** 2 + q[r, 3] ** 2)
        x, y, z, w = q[r, 0] / s, q[r, 1] / s, q[r, 2] / s, q[r, 3] / s
        out[r, 0, 0] = 1.0 - 2.0 * (y * y + z * z)
        out[r, 0, 1] = 2.0 * (x * y - z * w)
        out[r, 0, 2] = 2.0 * (x * z + y * w)
        out[r, 1, 0] = 2.0 * (x * y + z * w)
        out[r, 1, 1] = 1.0 - 2.0 * (x * x + z * z)
        out[r, 1, 2] = 2.0 * (y * z - x * w)
        out[r, 2, 0] = 2.0 * (x * z - y * w)
        out[r, 2, 1] = 2.0 * (y * z + x * w)
        out[r, 2, 2] = 1.0 - 2.0 * (x * x + y * y)
