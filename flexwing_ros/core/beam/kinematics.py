"""Kinematics of the constant-strain beam: positions, rotations, their rates and Jacobians.

Element i (nodes i and i+1, length l_i) carries constant strains ``eps_i = [gamma_i, kappa_i]``.
With ``K_i = k_i + kappa_i`` (total curvature, initial plus elastic) and ``e_i = e1 + gamma_i``, a
point at distance ``sigma`` in [0, l_i] past node i is (the paper's Eqs. (26)-(29))::

    C(sigma) = C_i expm(sigma K_i)            C = C_BG, columns G1, G2, G3 in B
    R(sigma) = R_i + C_i Q(sigma) e_i,        Q(sigma) = int_0^sigma expm(t K_i) dt = sigma T(sigma K_i)

so the element is a helix (an arc, a straight line) and every quantity is analytic in the strains.
Variations are spatial (in B): ``delta C = skew(delta theta) C``. For element i::

    delta theta_(i+1) = C_i l T(phi) delta kappa_i                       (B_i, the paper's Eq. (42))
    delta R_(i+1)     = C_i l [T(phi) delta gamma_i + dT(phi, e_i) l delta kappa_i]   (A_i, Eq. (45))

with ``phi = l K_i`` and ``dT(phi, u) = d(T(phi) u)/d phi``; a point downstream of element i moves
rigidly with the end of element i: ``delta R = A_i - skew(R - R_(i+1)) B_i`` (Eqs. (46)-(47)).
Rates follow by the chain rule along time (Eq. (48)); accelerations add the second derivative of
``T`` along ``phi_dot``. The recursion from the root is a cumulative product of the element
rotations; everything else is vectorized over elements.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from . import _kernels, so3

FloatArray = NDArray[np.float64]

#: Use the compiled kernels of :mod:`._kernels` when numba is available. The numpy code below is
#: the reference; tests switch this off to compare the two.
USE_COMPILED: bool = _kernels.AVAILABLE
_E1 = np.array([1.0, 0.0, 0.0])


@dataclass(frozen=True)
class BeamKinematics:
    """Kinematic state at a set of points (the nodes, or stations inside elements).

    All vectors are in the wing frame B; K is the number of points ((N+1) for the nodes).

    Attributes:
        positions: (K, 3) m.
        rotations: (K, 3, 3) C_BG, columns G1, G2, G3 of the local frame in B.
        velocities: (K, 3) m/s. angular_velocities: (K, 3) rad/s (spatial, in B).
        accelerations: (K, 3) m/s^2. angular_accelerations: (K, 3) rad/s^2.
        jac_position: (K, 3, n) dR/dq over the active DOFs, or None.
        jac_rotation: (K, 3, n) d theta/dq (spatial virtual rotation), or None.
    """

    positions: FloatArray
    rotations: FloatArray
    velocities: FloatArray
    angular_velocities: FloatArray
    accelerations: FloatArray
    angular_accelerations: FloatArray
    jac_position: FloatArray | None = None
    jac_rotation: FloatArray | None = None


class ElementLocal(NamedTuple):
    """Motion of points relative to their element's start node, in that node's local frame.

    Attributes:
        E: (K, 3, 3) relative rotation. p: (K, 3) relative position.
        a, b: (K, 3, 6) d p/d eps and d theta/d eps (with ``jacobian``), else None.
        w, pd: (K, 3) relative angular velocity and velocity (with strain rates), else None.
        wd, pdd: (K, 3) their time derivatives (with strain accelerations), else None.
    """

    E: FloatArray
    p: FloatArray
    a: FloatArray | None = None
    b: FloatArray | None = None
    w: FloatArray | None = None
    pd: FloatArray | None = None
    wd: FloatArray | None = None
    pdd: FloatArray | None = None

    def rates_or(self, zero: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(w, pd, wd, pdd) with ``zero`` in place of the absent ones (the compiled kernels' inputs)."""
        z = zero
        return (
            z if self.w is None else self.w, z if self.pd is None else self.pd,
            z if self.wd is None else self.wd, z if self.pdd is None else self.pdd,
        )


def element_local(
    eps: FloatArray,
    k0: FloatArray,
    sigma: FloatArray,
    epsd: FloatArray | None = None,
    epsdd: FloatArray | None = None,
    jacobian: bool = False,
) -> ElementLocal:
    """Motion of a point at distance sigma from the start node, relative to that node's frame.

    Args:
        eps: (K, 6) strains of the element holding each point; k0: (K, 3) its initial curvature.
        sigma: (K,) distance from the element's start node, m.
        epsd, epsdd: (K, 6) strain rates and accelerations, or None.
        jacobian: also return the local Jacobians.

    Returns:
        :class:`ElementLocal`, all in the start node's local frame: ``E`` (K,3,3) relative
        rotation, ``p`` (K,3) relative position; with ``jacobian``: ``a`` and ``b`` (K,3,6) d p/d eps
        and d theta/d eps; with ``epsd``: ``w`` (relative angular velocity) and ``pd``; with
        ``epsdd``: ``wd``, ``pdd`` (the absent ones None).
    """
    if USE_COMPILED:
        K = sigma.shape[0]
        level = 0 if epsd is None else (1 if epsdd is None else 2)
        z6 = np.zeros((0, 6))
        arrs = {
            "E": np.empty((K, 3, 3)), "p": np.empty((K, 3)),
            "a": np.empty((K if jacobian else 0, 3, 6)), "b": np.empty((K if jacobian else 0, 3, 6)),
            "w": np.empty((K if level else 0, 3)), "pd": np.empty((K if level else 0, 3)),
            "wd": np.empty((K if level > 1 else 0, 3)), "pdd": np.empty((K if level > 1 else 0, 3)),
        }
        _kernels.element_local_kernel(
            np.ascontiguousarray(eps, dtype=float), np.ascontiguousarray(k0, dtype=float),
            np.ascontiguousarray(sigma, dtype=float),
            z6 if epsd is None else np.ascontiguousarray(epsd, dtype=float),
            z6 if epsdd is None else np.ascontiguousarray(epsdd, dtype=float),
            level, jacobian, *arrs.values(),
        )
        keep = {"E", "p"} | ({"a", "b"} if jacobian else set())
        keep |= ({"w", "pd"} if level else set()) | ({"wd", "pdd"} if level > 1 else set())
        return ElementLocal(**{k: v for k, v in arrs.items() if k in keep})
    return element_local_numpy(eps, k0, sigma, epsd, epsdd, jacobian)


def element_local_numpy(
    eps: FloatArray,
    k0: FloatArray,
    sigma: FloatArray,
    epsd: FloatArray | None = None,
    epsdd: FloatArray | None = None,
    jacobian: bool = False,
) -> ElementLocal:
    """The numpy reference of :func:`element_local` (same arguments and results)."""
    gam, kap = eps[:, :3], eps[:, 3:]
    s = sigma[:, None]
    phi = s * (k0 + kap)
    e = _E1 + gam
    c = so3.coefficients(np.sqrt(np.einsum("ki,ki->k", phi, phi)))
    P = so3.skew(phi)
    P2 = P @ P
    eye = np.eye(3)
    E = eye + c["s"][:, None, None] * P + c["a"][:, None, None] * P2
    T = eye + c["a"][:, None, None] * P + c["b"][:, None, None] * P2
    Te = np.einsum("kij,kj->ki", T, e)
    a = b = w = pd = wd = pdd = None
    if jacobian:
        D = so3.tangent_derivative(phi, e, c)
        a = np.concatenate([s[:, :, None] * T, (s * s)[:, :, None] * D], axis=2)
        b = np.concatenate([np.zeros_like(T), s[:, :, None] * T], axis=2)
    if epsd is not None:
        gd, phid = epsd[:, :3], s * epsd[:, 3:]
        w = np.einsum("kij,kj->ki", T, phid)
        pd = s * (so3.tangent_directional(phi, e, phid, c) + np.einsum("kij,kj->ki", T, gd))
        if epsdd is not None:
            gdd, phidd = epsdd[:, :3], s * epsdd[:, 3:]
            wd = np.einsum("kij,kj->ki", T, phidd) + so3.tangent_directional(phi, phid, phid, c)
            pdd = s * (
                so3.tangent_second_directional(phi, e, phid, c)
                + 2.0 * so3.tangent_directional(phi, gd, phid, c)
                + so3.tangent_directional(phi, e, phidd, c)
                + np.einsum("kij,kj->ki", T, gdd)
            )
    return ElementLocal(E, s * Te, a, b, w, pd, wd, pdd)


def _rotate(C: FloatArray, v: FloatArray) -> FloatArray:
    return np.einsum("kij,kj->ki", C, v)


@dataclass(frozen=True)
class NodeRecursion:
    """Node values from the root recursion plus the element-end Jacobian blocks (internal)."""

    C: FloatArray  # (N+1, 3, 3)
    R: FloatArray  # (N+1, 3)
    w: FloatArray  # (N+1, 3)
    v: FloatArray
    al: FloatArray
    a: FloatArray
    A: FloatArray | None  # (N, 3, 6) dR_(i+1)/d eps_i in B
    B: FloatArray | None  # (N, 3, 6) d theta_(i+1)/d eps_i in B


def node_recursion(
    strains: FloatArray,
    lengths: FloatArray,
    k0: FloatArray,
    root_position: FloatArray,
    root_rotation: FloatArray,
    rates: FloatArray | None = None,
    accels: FloatArray | None = None,
    jacobian: bool = False,
) -> NodeRecursion:
    """Nodal positions, rotations, rates from the clamped root outwards (Eqs. (26)-(29), (48)).

    Args:
        strains, rates, accels: (N, 6) full strains and their time derivatives (rates None = at rest).
        lengths: (N,) m. k0: (N, 3) initial curvature, 1/m.
        root_position: (3,) m in B. root_rotation: (3, 3) C_BG at the root.
        jacobian: also return the element-end Jacobian blocks A_i, B_i.
    """
    n = lengths.size
    loc = element_local(strains, k0, lengths, rates, accels if rates is not None else None, jacobian)
    if USE_COMPILED:
        level = 0 if rates is None else (1 if accels is None else 2)
        C, R = np.empty((n + 1, 3, 3)), np.empty((n + 1, 3))
        w, v, al, a = (np.empty((n + 1, 3)) for _ in range(4))
        z = np.zeros((n, 3))
        _kernels.recursion_kernel(
            np.ascontiguousarray(root_rotation, dtype=float), np.ascontiguousarray(root_position, dtype=float),
            loc.E, loc.p, *loc.rates_or(z),
            level, C, R, w, v, al, a,
        )
        if level < 2:
            al[:] = 0.0
            a[:] = 0.0
        if level < 1:
            w[:] = 0.0
            v[:] = 0.0
        A = C[:-1] @ loc.a if jacobian else None
        B = C[:-1] @ loc.b if jacobian else None
        return NodeRecursion(C, R, w, v, al, a, A, B)
    C = np.empty((n + 1, 3, 3))
    C[0] = root_rotation
    E = loc.E
    for i in range(n):
        C[i + 1] = C[i] @ E[i]
    Cs = C[:-1]
    r = _rotate(Cs, loc.p)
    R = np.empty((n + 1, 3))
    R[0] = root_position
    np.cumsum(r, axis=0, out=R[1:])
    R[1:] += root_position
    w = np.zeros((n + 1, 3))
    v = np.zeros((n + 1, 3))
    al = np.zeros((n + 1, 3))
    a = np.zeros((n + 1, 3))
    if rates is not None:
        cw = _rotate(Cs, loc.w)
        np.cumsum(cw, axis=0, out=w[1:])
        cpd = _rotate(Cs, loc.pd)
        wi = w[:-1]
        np.cumsum(so3.cross(wi, r) + cpd, axis=0, out=v[1:])
        if accels is not None:
            np.cumsum(so3.cross(wi, cw) + _rotate(Cs, loc.wd), axis=0, out=al[1:])
            ali = al[:-1]
            inc = so3.cross(ali, r) + so3.cross(wi, so3.cross(wi, r)) + 2.0 * so3.cross(wi, cpd) + _rotate(Cs, loc.pdd)
            np.cumsum(inc, axis=0, out=a[1:])
    A = Cs @ loc.a if jacobian else None
    B = Cs @ loc.b if jacobian else None
    return NodeRecursion(C, R, w, v, al, a, A, B)


def station_kinematics(
    nodes: NodeRecursion,
    strains: FloatArray,
    k0: FloatArray,
    elem: NDArray[np.intp],
    sigma: FloatArray,
    rates: FloatArray | None = None,
    accels: FloatArray | None = None,
    jacobian: bool = False,
    active: NDArray[np.bool_] | None = None,
) -> BeamKinematics:
    """Kinematics at stations (element ``elem[k]``, distance ``sigma[k]`` past its start node).

    Args:
        nodes: output of :func:`node_recursion` for the same state (with ``jacobian`` if needed).
        elem: (K,) element index of each station; sigma: (K,) m, in [0, l_elem].
        active: (N, 6) DOF mask selecting the Jacobian columns (default: all 6N strains).

    Returns:
        :class:`BeamKinematics` at the stations.
    """
    kin, Ak, Bk = station_state(nodes, strains, k0, elem, sigma, rates, accels, jacobian)
    if not jacobian:
        return kin
    JR, JT = station_jacobians(nodes, kin.positions, Ak, Bk, elem, active)
    return BeamKinematics(
        kin.positions, kin.rotations, kin.velocities, kin.angular_velocities,
        kin.accelerations, kin.angular_accelerations, JR, JT,
    )


def station_state(
    nodes: NodeRecursion,
    strains: FloatArray,
    k0: FloatArray,
    elem: NDArray[np.intp],
    sigma: FloatArray,
    rates: FloatArray | None = None,
    accels: FloatArray | None = None,
    partial_blocks: bool = False,
) -> tuple[BeamKinematics, FloatArray | None, FloatArray | None]:
    """Station kinematics without the global Jacobians, plus the partial-element blocks.

    Returns:
        the kinematics (no Jacobians) and, with ``partial_blocks``, ``Ak``, ``Bk`` (K, 3, 6):
        dR_k/d eps_elem and d theta_k/d eps_elem in B for the station's own element.
    """
    loc = element_local(
        strains[elem], k0[elem], sigma,
        None if rates is None else rates[elem],
        None if (rates is None or accels is None) else accels[elem],
        partial_blocks,
    )
    Ce = nodes.C[elem]
    if USE_COMPILED:
        K = elem.shape[0]
        level = 0 if rates is None else (1 if accels is None else 2)
        z = np.zeros((K, 3))
        Ck, Rk = np.empty((K, 3, 3)), np.empty((K, 3))
        wk, vk, alk, ak = (np.empty((K, 3)) for _ in range(4))
        _kernels.combine_kernel(
            Ce, nodes.R[elem], nodes.w[elem], nodes.v[elem], nodes.al[elem], nodes.a[elem],
            loc.E, loc.p, *loc.rates_or(z),
            level, Ck, Rk, wk, vk, alk, ak,
        )
        kin = BeamKinematics(Rk, Ck, vk, wk, ak, alk)
        if not partial_blocks:
            return kin, None, None
        return kin, Ce @ loc.a, Ce @ loc.b
    r = _rotate(Ce, loc.p)
    Rk = nodes.R[elem] + r
    Ck = Ce @ loc.E
    wk = nodes.w[elem].copy()
    vk = nodes.v[elem].copy()
    alk = nodes.al[elem].copy()
    ak = nodes.a[elem].copy()
    if rates is not None:
        w0, v0 = nodes.w[elem], nodes.v[elem]
        cw = _rotate(Ce, loc.w)
        cpd = _rotate(Ce, loc.pd)
        wk = w0 + cw
        vk = v0 + so3.cross(w0, r) + cpd
        if accels is not None:
            al0 = nodes.al[elem]
            alk = al0 + so3.cross(w0, cw) + _rotate(Ce, loc.wd)
            ak = (
                nodes.a[elem] + so3.cross(al0, r) + so3.cross(w0, so3.cross(w0, r))
                + 2.0 * so3.cross(w0, cpd) + _rotate(Ce, loc.pdd)
            )
    kin = BeamKinematics(Rk, Ck, vk, wk, ak, alk)
    if not partial_blocks:
        return kin, None, None
    return kin, Ce @ loc.a, Ce @ loc.b


def project_loads(
    nodes: NodeRecursion,
    Rk: FloatArray,
    Ak: FloatArray,
    Bk: FloatArray,
    elem: NDArray[np.intp],
    F: FloatArray,
    M: FloatArray,
) -> FloatArray:
    """Generalized force ``sum_k J_R,k^T F_k + J_theta,k^T M_k`` in O(K + N), without forming J.

    Uses the structure of Eq. (47): element i sees the resultant of everything downstream of its
    end node i+1, ``Q_i = A_i^T F+_i + B_i^T (M+_i - R_(i+1) x F+_i)`` with ``F+_i`` the sum of the
    forces and ``M+_i`` the sum of moments about the origin of all stations in elements past i,
    plus the partial-element blocks of the stations inside element i.

    Args:
        nodes: the node recursion with ``jacobian=True``.
        Rk: (K, 3) station positions; Ak, Bk: (K, 3, 6) partial-element blocks; elem: (K,).
        F, M: (K, 3) force and moment (about the station point) in B.

    Returns:
        (N, 6) generalized force per element strain.
    """
    assert nodes.A is not None and nodes.B is not None
    n = nodes.A.shape[0]
    if USE_COMPILED:
        out = np.empty((n, 6))
        _kernels.project_kernel(
            nodes.A, nodes.B, nodes.R, Rk, Ak, Bk, np.ascontiguousarray(elem),
            np.ascontiguousarray(F, dtype=float), np.ascontiguousarray(M, dtype=float), out,
        )
        return out
    own = np.einsum("kij,ki->kj", Ak, F) + np.einsum("kij,ki->kj", Bk, M)
    out = np.zeros((n, 6))
    np.add.at(out, elem, own)
    Fe = np.zeros((n, 3))
    Me = np.zeros((n, 3))
    np.add.at(Fe, elem, F)
    np.add.at(Me, elem, M + so3.cross(Rk, F))
    # Exclusive reverse cumulative sums: stations in elements i+1 .. N-1.
    Fp = np.zeros((n, 3))
    Mp = np.zeros((n, 3))
    Fp[:-1] = np.cumsum(Fe[::-1], axis=0)[::-1][1:]
    Mp[:-1] = np.cumsum(Me[::-1], axis=0)[::-1][1:]
    Mrel = Mp - so3.cross(nodes.R[1:], Fp)
    out += np.einsum("nij,ni->nj", nodes.A, Fp) + np.einsum("nij,ni->nj", nodes.B, Mrel)
    return out


def station_jacobians(
    nodes: NodeRecursion,
    Rk: FloatArray,
    Ak: FloatArray,
    Bk: FloatArray,
    elem: NDArray[np.intp],
    active: NDArray[np.bool_] | None,
) -> tuple[FloatArray, FloatArray]:
    """Assemble dR/dq and d theta/dq at stations (the paper's Eqs. (46)-(47)).

    Column block i < elem[k]: ``A_i - skew(R_k - R_(i+1)) B_i`` and ``B_i``; block elem[k]: the
    partial-element blocks ``Ak``, ``Bk``; blocks past the station are zero.
    """
    assert nodes.A is not None and nodes.B is not None
    K = Rk.shape[0]
    n = nodes.A.shape[0]
    if USE_COMPILED:
        JR = np.empty((K, 3, 6 * n))
        JT = np.empty((K, 3, 6 * n))
        _kernels.station_jacobians_kernel(
            nodes.A, nodes.B, nodes.R, np.ascontiguousarray(Rk), np.ascontiguousarray(Ak),
            np.ascontiguousarray(Bk), np.ascontiguousarray(elem), JR, JT,
        )
        if active is not None:
            cols = active.reshape(-1)
            JR, JT = JR[:, :, cols], JT[:, :, cols]
        return JR, JT
    d = Rk[:, None, :] - nodes.R[None, 1:, :]  # (K, N, 3)
    B = nodes.B
    # skew(d) @ B, written out with cross products of d with each column of B.
    dxB = np.swapaxes(so3.cross(d[:, :, None, :], np.swapaxes(B, 1, 2)[None]), 2, 3)
    JR = nodes.A[None] - dxB
    JT = np.broadcast_to(B[None], (K, n, 3, 6)).copy()
    upstream = (np.arange(n)[None, :] < elem[:, None])[:, :, None, None]
    JR *= upstream
    JT *= upstream
    idx = np.arange(K)
    JR[idx, elem] = Ak
    JT[idx, elem] = Bk
    JR = JR.transpose(0, 2, 1, 3).reshape(K, 3, 6 * n)
    JT = JT.transpose(0, 2, 1, 3).reshape(K, 3, 6 * n)
    if active is not None:
        cols = active.reshape(-1)
        JR, JT = JR[:, :, cols], JT[:, :, cols]
    return JR, JT


def offset_points(kin: BeamKinematics, offset: FloatArray) -> BeamKinematics:
    """Kinematics of material points rigidly offset from the reference line in the section.

    A point at ``xi`` (in G) from a station moves with the section: ``r = R + C xi``,
    ``v = V + omega x (C xi)``, ``a = A + alpha x (C xi) + omega x (omega x (C xi))`` (Eqs. 11-14).
    Used for sensors off the elastic axis (the accelerometer, the FBG faces).

    Args:
        kin: station kinematics (K points), e.g. from ``StrainBeam.kinematics_at``.
        offset: (3,) or (K, 3) offset in the local frame G, m.

    Returns:
        :class:`BeamKinematics` of the offset points (same rotations and angular rates; no Jacobians).
    """
    xi = np.broadcast_to(np.asarray(offset, dtype=float), kin.positions.shape)
    r = np.einsum("kij,kj->ki", kin.rotations, xi)
    w, al = kin.angular_velocities, kin.angular_accelerations
    return BeamKinematics(
        kin.positions + r,
        kin.rotations,
        kin.velocities + so3.cross(w, r),
        w,
        kin.accelerations + so3.cross(al, r) + so3.cross(w, so3.cross(w, r)),
        al,
    )


def _local_block_rates(eps: FloatArray, k0: FloatArray, sigma: FloatArray, epsd: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Time derivatives of the local Jacobian blocks a, b (K, 3, 6) along the strain rates.

    a = [sigma T(phi) | sigma^2 D(phi, e)], b = [0 | sigma T(phi)], phi = sigma (k0 + kappa): column j
    of T is T e_j, of D the directional derivative of T e along e_j, so their rates are first and
    (mixed, by polarization of the symmetric second derivative) second directional derivatives
    along phi_dot = sigma kappa_dot, plus D's linear dependence on e_dot = gamma_dot.
    """
    s = sigma[:, None]
    phi = s * (k0 + eps[:, 3:])
    e = eps[:, :3] + np.array([1.0, 0.0, 0.0])
    ed = epsd[:, :3]
    phid = s * epsd[:, 3:]
    c = so3.coefficients(np.sqrt(np.einsum("ki,ki->k", phi, phi)))
    K = sigma.size
    Td = np.empty((K, 3, 3))
    Dd = np.empty((K, 3, 3))
    for j in range(3):
        u = np.zeros((K, 3))
        u[:, j] = 1.0
        Td[:, :, j] = so3.tangent_directional(phi, u, phid, c)
        plus = so3.tangent_second_directional(phi, e, u + phid, c)
        minus = so3.tangent_second_directional(phi, e, u - phid, c)
        Dd[:, :, j] = 0.25 * (plus - minus) + so3.tangent_directional(phi, ed, u, c)
    s3 = s[:, :, None]
    ad = np.concatenate([s3 * Td, s3**2 * Dd], axis=2)
    bd = np.concatenate([np.zeros_like(Td), s3 * Td], axis=2)
    return ad, bd


def jacobian_rates(
    nodes: NodeRecursion,
    strains: FloatArray,
    rates: FloatArray,
    k0: FloatArray,
    lengths: FloatArray,
    elem: NDArray[np.intp],
    sigma: FloatArray,
    active: NDArray[np.bool_] | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Time derivatives of dR/dq and d theta/dq at stations (the paper's Eq. (48)): (K, 3, n) each.

    Differentiating the blocks of :func:`station_jacobians` along the motion: ``A_i = C_i a_i`` gives
    ``A_i' = skew(omega_i) A_i + C_i a_i'``, likewise B_i, and the arm of a station downstream
    ``R_k - R_(i+1)`` moves at ``v_k - v_(i+1)``. ``nodes`` must come from
    :func:`node_recursion` with these rates and ``jacobian=True``.
    """
    assert nodes.A is not None and nodes.B is not None
    n = lengths.size
    kin, Ak, Bk = station_state(nodes, strains, k0, elem, sigma, rates, None, True)
    assert Ak is not None and Bk is not None
    ad, bd = _local_block_rates(strains, k0, lengths, rates)
    W = so3.skew(nodes.w[:-1])  # (N, 3, 3) angular velocity of each element's start node
    Ad = W @ nodes.A + nodes.C[:-1] @ ad
    Bd = W @ nodes.B + nodes.C[:-1] @ bd
    K = elem.size
    d = kin.positions[:, None, :] - nodes.R[None, 1:, :]
    dd = kin.velocities[:, None, :] - nodes.v[None, 1:, :]
    Bt = np.swapaxes(nodes.B, 1, 2)[None]
    Bdt = np.swapaxes(Bd, 1, 2)[None]
    JRd = Ad[None] - np.swapaxes(so3.cross(dd[:, :, None, :], Bt), 2, 3) - np.swapaxes(so3.cross(d[:, :, None, :], Bdt), 2, 3)
    JTd = np.broadcast_to(Bd[None], (K, n, 3, 6)).copy()
    upstream = (np.arange(n)[None, :] < elem[:, None])[:, :, None, None]
    JRd = JRd * upstream
    JTd = JTd * upstream
    adk, bdk = _local_block_rates(strains[elem], k0[elem], sigma, rates[elem])
    We = so3.skew(nodes.w[elem])
    Ce = nodes.C[elem]
    idx = np.arange(K)
    JRd[idx, elem] = We @ Ak + Ce @ adk
    JTd[idx, elem] = We @ Bk + Ce @ bdk
    JRd = JRd.transpose(0, 2, 1, 3).reshape(K, 3, 6 * n)
    JTd = JTd.transpose(0, 2, 1, 3).reshape(K, 3, 6 * n)
    if active is not None:
        cols = active.reshape(-1)
        JRd, JTd = JRd[:, :, cols], JTd[:, :, cols]
    return JRd, JTd
