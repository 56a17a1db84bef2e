"""The strain-based beam model: DOF layout, stiffness, mass, inertial and applied generalized forces.

The generalized coordinates q are the active element strains, element-major
(element 0's active strains first). The equations of motion (the paper's Eqs. (23), (49)-(50)) are::

    M(q) qdd + h(q, qd) + C qd + K q = Q(q, loads)

* ``K`` is constant: blockdiag(l_i K_section,i) on the active strains (strain energy
  ``U = 1/2 q^T K q``, strains measured from the undeformed state);
* ``M(q) = sum_k w_k [m Jc^T Jc + Jt^T I_B Jt]`` over quadrature points and point masses, with
  ``Jc = J_R - skew(C xi) J_theta`` the Jacobian of the mass centre and ``I_B = C I_G C^T``;
* ``h`` the velocity-product (centrifugal, Coriolis, gyroscopic) forces, evaluated exactly from the
  recursive accelerations: the generalized inertial force is
  ``sum_k w_k [Jc^T m a_c + Jt^T (I_B alpha + omega x I_B omega)]``;
* ``Q`` the generalized applied forces ``sum J_R^T F + J_theta^T M`` of dead and follower loads.

The mass of an element is integrated by Gauss-Legendre quadrature along the exact helix (3 points by
default: the integrand is smooth, the error is far below the O(l^2) error of constant strains).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from . import _kernels, _step, so3
from . import kinematics as kin_mod
from .kinematics import (
    BeamKinematics,
    NodeRecursion,
    station_jacobians,
    node_recursion,
    project_loads,
    station_kinematics,
    station_state,
)
from .sections import STRAIN_NAMES, BeamSections

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class BeamLoads:
    """Applied loads; any field may be None (no such load).

    Attributes:
        nodal_forces: (N+1, 3) dead forces at the nodes, in B, N.
        nodal_moments: (N+1, 3) dead moments at the nodes, in B, N m.
        follower_forces: (N+1, 3) forces fixed in the local frame G of their node, N.
        follower_moments: (N+1, 3) moments fixed in G of their node, N m.
        distributed_forces: (N, 3) dead force per unit length on each element's reference line, in B, N/m.
        distributed_moments: (N, 3) dead moment per unit length, in B, N.
        gravity: (3,) gravitational acceleration in B, m/s^2 (acts on the distributed and point masses).
    """

    nodal_forces: FloatArray | None = None
    nodal_moments: FloatArray | None = None
    follower_forces: FloatArray | None = None
    follower_moments: FloatArray | None = None
    distributed_forces: FloatArray | None = None
    distributed_moments: FloatArray | None = None
    gravity: FloatArray | None = None

    def scaled(self, factor: float) -> BeamLoads:
        """These loads multiplied by ``factor`` (used for load stepping)."""
        kw = {k: None if getattr(self, k) is None else factor * np.asarray(getattr(self, k), float) for k in _LOAD_FIELDS}
        return BeamLoads(**kw)

    def __add__(self, other: BeamLoads) -> BeamLoads:
        kw = {}
        for k in _LOAD_FIELDS:
            a, b = getattr(self, k), getattr(other, k)
            kw[k] = a if b is None else b if a is None else np.asarray(a, float) + np.asarray(b, float)
        return BeamLoads(**kw)

    @classmethod
    def tip(
        cls,
        n_elements: int,
        force: FloatArray | None = None,
        moment: FloatArray | None = None,
        follower: bool = False,
    ) -> BeamLoads:
        """A force and/or moment at the tip node (dead in B, or follower in the tip's G)."""
        def at_tip(v: FloatArray | None) -> FloatArray | None:
            if v is None:
                return None
            out = np.zeros((n_elements + 1, 3))
            out[-1] = np.asarray(v, float)
            return out
        if follower:
            return cls(follower_forces=at_tip(force), follower_moments=at_tip(moment))
        return cls(nodal_forces=at_tip(force), nodal_moments=at_tip(moment))


_LOAD_FIELDS = (
    "nodal_forces", "nodal_moments", "follower_forces", "follower_moments",
    "distributed_forces", "distributed_moments", "gravity",
)


@dataclass(frozen=True)
class _Stations:
    """Points where the model evaluates kinematics: nodes, quadrature points, point masses."""

    elem: NDArray[np.intp]
    sigma: FloatArray
    n_nodes: int
    n_quad: int
    quad_weight: FloatArray  # (n_quad,) quadrature weight times element length, m
    # Mass properties of every mass-carrying station (quadrature points then point masses).
    mass: FloatArray  # (Km,) kg (per-length mass times weight, or the point mass)
    offset: FloatArray  # (Km, 3) mass-centre offset in G, m
    inertia: FloatArray  # (Km, 3, 3) about the mass centre in G, kg m^2

    @property
    def mass_slice(self) -> slice:
        return slice(self.n_nodes, self.elem.size)

    @property
    def quad_slice(self) -> slice:
        return slice(self.n_nodes, self.n_nodes + self.n_quad)


@dataclass(frozen=True)
class Evaluation:
    """Everything one pass over the stations yields at a state (internal to the solvers).

    Attributes:
        inertial: (n,) generalized inertial force M qdd + h, N or N m.
        applied: (n,) generalized applied force Q.
        mass: (n, n) mass matrix, or None.
    """

    inertial: FloatArray
    applied: FloatArray
    mass: FloatArray | None
    nodes: BeamKinematics


class StrainBeam:
    """A cantilevered strain-based geometrically exact beam (the paper's section 2.1).

    Args:
        sections: the per-element properties, root position and rotation, point masses.
        quadrature_points: Gauss points per element for the mass and distributed loads.
    """

    def __init__(self, sections: BeamSections, quadrature_points: int = 3) -> None:
        if quadrature_points < 1:
            raise ValueError("`quadrature_points` must be >= 1")
        self.sections = sections
        n = sections.n_elements
        self.n_elements = n
        self.active = sections.active.copy()
        self.n_dof = int(self.active.sum())
        #: (n,) element index and strain index (0..5) of each DOF.
        self.dof_element, self.dof_strain = (a.astype(np.intp) for a in np.nonzero(self.active))
        lengths = sections.lengths
        Kfull = np.zeros((n, 6, n, 6))
        Kfull[np.arange(n), :, np.arange(n), :] = lengths[:, None, None] * sections.stiffness
        cols = self.active.reshape(-1)
        #: (n, n) constant stiffness matrix.
        self.stiffness = Kfull.reshape(6 * n, 6 * n)[np.ix_(cols, cols)]
        #: (n,) DOF scale 1/sqrt(K_ii) that makes the scaled stiffness unit-diagonal; the Newton
        #: iterations measure residuals and solve in these units so that the stiff axial strains
        #: (EA ~ 1e7 N against EI ~ 2 N m^2) do not dominate the norms.
        self.dof_scale = 1.0 / np.sqrt(np.diag(self.stiffness))
        self._stations = self._make_stations(quadrature_points)

    # ----------------------------------------------------------------------------- layout
    def full_strains(self, q: FloatArray) -> FloatArray:
        """(n,) DOF vector -> (N, 6) strains, zero where a strain is rigid."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n_dof,):
            raise ValueError(f"`q` must have shape ({self.n_dof},), got {q.shape}")
        out = np.zeros((self.n_elements, 6))
        out[self.active] = q
        return out

    def dofs_from_strains(self, strains: FloatArray) -> FloatArray:
        """(N, 6) strains -> (n,) DOF vector (rigid strains dropped)."""
        return np.asarray(strains, float).reshape(self.n_elements, 6)[self.active].copy()

    def dof_names(self) -> list[str]:
        """Human-readable name of each DOF, e.g. ``kappa2[3]``."""
        return [f"{STRAIN_NAMES[j]}[{i}]" for i, j in zip(self.dof_element, self.dof_strain, strict=True)]

    def locate(self, s: FloatArray) -> tuple[NDArray[np.intp], FloatArray]:
        """Element index and distance past its start node for arc lengths s (K,), m."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        S = self.sections.node_arc_lengths
        L = S[-1]
        if np.any(s < -1e-12 * L) or np.any(s > L * (1 + 1e-12)):
            raise ValueError(f"arc lengths must lie in [0, {L}] m")
        e = np.clip(np.searchsorted(S, s, side="right") - 1, 0, self.n_elements - 1)
        return e.astype(np.intp), np.clip(s - S[e], 0.0, self.sections.lengths[e])

    def _make_stations(self, nq: int) -> _Stations:
        sec = self.sections
        n = self.n_elements
        lengths = sec.lengths
        gx, gw = np.polynomial.legendre.leggauss(nq)
        q_elem = np.repeat(np.arange(n), nq)
        q_sigma = (np.tile((gx + 1.0) / 2.0, n)) * lengths[q_elem]
        q_w = np.tile(gw / 2.0, n) * lengths[q_elem]
        node_elem = np.concatenate([[0], np.arange(n)])
        node_sigma = np.concatenate([[0.0], lengths])
        pms = sec.point_masses
        pm_elem, pm_sigma = self.locate(np.array([p.s for p in pms])) if pms else (np.zeros(0, np.intp), np.zeros(0))
        mass = np.concatenate([sec.mass[q_elem] * q_w, [p.mass for p in pms]])
        off_q = np.zeros((q_elem.size, 3))
        off_q[:, 1:] = sec.cg_offset[q_elem]
        offset = np.concatenate([off_q, np.array([p.offset for p in pms]).reshape(-1, 3)])
        inertia = np.concatenate(
            [sec.inertia[q_elem] * q_w[:, None, None], np.array([p.inertia for p in pms]).reshape(-1, 3, 3)]
        )
        return _Stations(
            elem=np.concatenate([node_elem, q_elem, pm_elem]).astype(np.intp),
            sigma=np.concatenate([node_sigma, q_sigma, pm_sigma]),
            n_nodes=n + 1,
            n_quad=q_elem.size,
            quad_weight=q_w,
            mass=mass,
            offset=offset,
            inertia=inertia,
        )

    # ----------------------------------------------------------------------------- kinematics
    def _recursion(
        self, strains: FloatArray, rates: FloatArray | None, accels: FloatArray | None, jacobian: bool
    ) -> NodeRecursion:
        sec = self.sections
        return node_recursion(
            strains, sec.lengths, sec.initial_curvature, sec.root_position, sec.root_rotation,
            rates, accels, jacobian,
        )

    def _full_or_none(self, x: FloatArray | None) -> FloatArray | None:
        return None if x is None else self.full_strains(x)

    def kinematics(
        self, q: FloatArray, qd: FloatArray | None = None, qdd: FloatArray | None = None, jacobians: bool = False
    ) -> BeamKinematics:
        """Kinematics at the N+1 nodes (positions, C_BG, velocities, accelerations, in B).

        ``qd``/``qdd`` None means zero. With ``jacobians`` the result carries dR/dq and d theta/dq
        ((N+1, 3, n) each, the paper's Eq. (46)).
        """
        st = self._stations
        return self._at(q, qd, qdd, st.elem[: st.n_nodes], st.sigma[: st.n_nodes], jacobians)

    def kinematics_at(
        self,
        q: FloatArray,
        qd: FloatArray | None,
        qdd: FloatArray | None,
        s: FloatArray,
        jacobians: bool = False,
    ) -> BeamKinematics:
        """Kinematics at arbitrary arc lengths s (K,), m, from the root (sensor stations)."""
        e, sig = self.locate(s)
        return self._at(q, qd, qdd, e, sig, jacobians)

    def _at(
        self, q: FloatArray, qd: FloatArray | None, qdd: FloatArray | None,
        elem: NDArray[np.intp], sigma: FloatArray, jacobians: bool,
    ) -> BeamKinematics:
        eps = self.full_strains(q)
        epsd = self._full_or_none(qd)
        epsdd = self._full_or_none(qdd) if qd is not None else None
        if qd is None and qdd is not None:
            epsd = np.zeros_like(eps)
            epsdd = self.full_strains(qdd)
        nodes = self._recursion(eps, epsd, epsdd, jacobians)
        return station_kinematics(
            nodes, eps, self.sections.initial_curvature, elem, sigma, epsd, epsdd, jacobians, self.active
        )

    def jacobians(self, q: FloatArray, s: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
        """dR/dq and d theta/dq ((K, 3, n) each) at the nodes, or at arc lengths s."""
        k = self.kinematics(q, jacobians=True) if s is None else self.kinematics_at(q, None, None, s, True)
        assert k.jac_position is not None and k.jac_rotation is not None
        return k.jac_position, k.jac_rotation

    def jacobian_rates(
        self, q: FloatArray, qd: FloatArray, s: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """Time derivatives of dR/dq and d theta/dq along qd ((K, 3, n) each), at the nodes or at s.

        ``accelerations = J qdd + Jdot qd`` (the paper's Eq. (48)).
        """
        from .kinematics import jacobian_rates

        if s is None:
            st = self._stations
            elem, sigma = st.elem[: st.n_nodes], st.sigma[: st.n_nodes]
        else:
            elem, sigma = self.locate(s)
        eps, epsd = self.full_strains(q), self.full_strains(qd)
        nodes = self._recursion(eps, epsd, None, True)
        sec = self.sections
        return jacobian_rates(nodes, eps, epsd, sec.initial_curvature, sec.lengths, elem, sigma, self.active)

    def curvatures(self, q: FloatArray) -> FloatArray:
        """(N, 3) total curvature K = k0 + kappa of each element, in G, 1/m (Eq. (9))."""
        return self.sections.initial_curvature + self.full_strains(q)[:, 3:]

    # ----------------------------------------------------------------------------- forces
    def evaluate(
        self,
        q: FloatArray,
        qd: FloatArray | None,
        qdd: FloatArray | None,
        loads: BeamLoads | None,
        mass_matrix: bool = False,
    ) -> Evaluation:
        """Generalized inertial and applied forces (and optionally M(q)) in one kinematic pass.

        With the compiled kernels on, one call of :func:`._step.evaluate_kernel` does it all.
        """
        if kin_mod.USE_COMPILED:
            return self._evaluate_compiled(q, qd, qdd, loads, mass_matrix)
        st = self._stations
        n = self.n_elements
        eps = self.full_strains(q)
        moving = qd is not None or qdd is not None
        epsd = self.full_strains(qd) if qd is not None else (np.zeros_like(eps) if moving else None)
        epsdd = self.full_strains(qdd) if qdd is not None else (np.zeros_like(eps) if moving else None)
        nodes = self._recursion(eps, epsd, epsdd, True)
        k0 = self.sections.initial_curvature
        # The quadrature and point-mass stations are needed only for inertia, gravity and
        # distributed loads; nodal loads alone use the N+1 nodes (four times fewer stations).
        needs_mass = moving or mass_matrix or (
            loads is not None
            and (loads.gravity is not None or loads.distributed_forces is not None or loads.distributed_moments is not None)
        )
        kk = st.elem.size if needs_mass else st.n_nodes
        elem = st.elem[:kk]
        kin, Ak, Bk = station_state(nodes, eps, k0, elem, st.sigma[:kk], epsd, epsdd, True)
        assert Ak is not None and Bk is not None
        cols = self.active.reshape(-1)

        def project(F: FloatArray, Mo: FloatArray) -> FloatArray:
            return project_loads(nodes, kin.positions, Ak, Bk, elem, F, Mo).reshape(-1)[cols]

        ms = st.mass_slice
        # Per-station force F (applied at the reference point) and moment M about it, in B.
        F = np.zeros((kk, 3))
        Mo = np.zeros((kk, 3))
        if needs_mass:
            km = st.mass.size
            rc, IB = np.empty((km, 3)), np.empty((km, 3, 3))
            if kin_mod.USE_COMPILED:
                f_in, m_in = np.zeros((km, 3)), np.zeros((km, 3))
                _kernels.inertia_kernel(
                    kin.rotations[ms], st.offset, st.inertia, st.mass, kin.angular_velocities[ms],
                    kin.angular_accelerations[ms], kin.accelerations[ms], moving, rc, IB, f_in, m_in,
                )
            else:
                Cm = kin.rotations[ms]
                rc = np.einsum("kij,kj->ki", Cm, st.offset)  # mass-centre offsets in B
                IB = Cm @ st.inertia @ np.swapaxes(Cm, 1, 2)
                if moving:
                    w, al = kin.angular_velocities[ms], kin.angular_accelerations[ms]
                    ac = kin.accelerations[ms] + so3.cross(al, rc) + so3.cross(w, so3.cross(w, rc))
                    f_in = st.mass[:, None] * ac
                    Iw = np.einsum("kij,kj->ki", IB, w)
                    m_in = np.einsum("kij,kj->ki", IB, al) + so3.cross(w, Iw) + so3.cross(rc, f_in)
        if moving:
            F[ms] = f_in
            Mo[ms] = m_in
            inertial = project(F, Mo)
        else:
            inertial = np.zeros(self.n_dof)
        applied = np.zeros(self.n_dof)
        if loads is not None:
            F[:] = 0.0
            Mo[:] = 0.0
            nn = st.n_nodes
            Cn = kin.rotations[:nn]
            if loads.nodal_forces is not None:
                F[:nn] += _shape(loads.nodal_forces, (nn, 3), "nodal_forces")
            if loads.nodal_moments is not None:
                Mo[:nn] += _shape(loads.nodal_moments, (nn, 3), "nodal_moments")
            if loads.follower_forces is not None:
                F[:nn] += np.einsum("kij,kj->ki", Cn, _shape(loads.follower_forces, (nn, 3), "follower_forces"))
            if loads.follower_moments is not None:
                Mo[:nn] += np.einsum("kij,kj->ki", Cn, _shape(loads.follower_moments, (nn, 3), "follower_moments"))
            qs = st.quad_slice
            qe = st.elem[qs]
            if loads.distributed_forces is not None:
                F[qs] += _shape(loads.distributed_forces, (n, 3), "distributed_forces")[qe] * st.quad_weight[:, None]
            if loads.distributed_moments is not None:
                Mo[qs] += _shape(loads.distributed_moments, (n, 3), "distributed_moments")[qe] * st.quad_weight[:, None]
            if loads.gravity is not None:
                g = _shape(loads.gravity, (3,), "gravity")
                fg = st.mass[:, None] * g
                F[ms] += fg
                Mo[ms] += so3.cross(rc, fg)
            applied = project(F, Mo)
        M = None
        if mass_matrix:
            JRm, JTm = station_jacobians(nodes, kin.positions[ms], Ak[ms], Bk[ms], st.elem[ms], self.active)
            Jc = JRm - so3.skew(rc) @ JTm
            X = np.sqrt(st.mass)[:, None, None] * Jc
            Xf = X.reshape(-1, self.n_dof)
            Y = (IB @ JTm).reshape(-1, self.n_dof)
            M = Xf.T @ Xf + JTm.reshape(-1, self.n_dof).T @ Y
            M = 0.5 * (M + M.T)
        nn = st.n_nodes
        node_kin = BeamKinematics(
            kin.positions[:nn], kin.rotations[:nn], kin.velocities[:nn],
            kin.angular_velocities[:nn], kin.accelerations[:nn], kin.angular_accelerations[:nn],
        )
        return Evaluation(inertial, applied, M, node_kin)

    # ----------------------------------------------------------------------------- compiled path
    def workspace(self) -> _step.Workspace:
        """The compiled evaluation's constant arrays and scratch, built on first use."""
        ws = self.__dict__.get("_workspace")
        if ws is None:
            st = self._stations
            sec = self.sections
            ws = _step.Workspace(
                sec.lengths, sec.initial_curvature, sec.root_position, sec.root_rotation, st.elem, st.sigma,
                st.n_nodes, st.mass, st.offset, st.inertia, st.quad_weight, np.flatnonzero(self.active.reshape(-1)),
            )
            self._workspace = ws
        return ws

    def pack_loads(self, loads: BeamLoads | None) -> bool:
        """Copy ``loads`` into the workspace's load arrays (validating shapes); False if None."""
        ws = self.workspace()
        ws.lflag[:] = False
        if loads is None:
            return False
        nn, n = self.n_elements + 1, self.n_elements
        for i, (name, shape) in enumerate((
            ("nodal_forces", (nn, 3)), ("nodal_moments", (nn, 3)), ("follower_forces", (nn, 3)),
            ("follower_moments", (nn, 3)), ("distributed_forces", (n, 3)), ("distributed_moments", (n, 3)),
            ("gravity", (3,)),
        )):
            x = getattr(loads, name)
            if x is None:
                continue
            x = _shape(x, shape, name)
            if i < 4:
                ws.lnode[i] = x
            elif i < 6:
                ws.ldist[i - 4] = x
            else:
                ws.lgrav[:] = x
            ws.lflag[i] = True
        return True

    def pack_follower(self, forces: FloatArray, moments: FloatArray, rotations: FloatArray,
                      gravity: FloatArray | None) -> bool:
        """Pack nodal forces and moments in B, held as followers of the nodes' frames at
        ``rotations`` (N+1, 3, 3), plus ``gravity`` (3,) or None, into the workspace (the compiled
        :meth:`pack_loads` of ``AeroLoads.beam_loads``); True (there are loads)."""
        nn = self.n_elements + 1
        f = _shape(forces, (nn, 3), "forces")
        m = _shape(moments, (nn, 3), "moments")
        C = _shape(rotations, (nn, 3, 3), "rotations")
        g = _NO_GRAVITY if gravity is None else _shape(gravity, (3,), "gravity")
        ws = self.workspace()
        c = np.ascontiguousarray
        _step.pack_follower_kernel(c(C), c(f), c(m), c(g), ws.lnode, ws.lgrav, ws.lflag)
        return True

    def _evaluate_compiled(
        self, q: FloatArray, qd: FloatArray | None, qdd: FloatArray | None, loads: BeamLoads | None,
        mass_matrix: bool,
    ) -> Evaluation:
        ws = self.workspace()
        q = _dofs(q, self.n_dof, "q")
        moving = qd is not None or qdd is not None
        qd = None if qd is None else _dofs(qd, self.n_dof, "qd")
        qdd = None if qdd is None else _dofs(qdd, self.n_dof, "qdd")
        have_loads = self.pack_loads(loads)
        ws.evaluate(q, qd, qdd, moving, mass_matrix, have_loads)
        return Evaluation(
            ws.inertial.copy(), ws.applied.copy(), ws.M.copy() if mass_matrix else None, ws.node_kinematics(),
        )

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        """(n, n) mass matrix M(q), symmetric positive definite."""
        M = self.evaluate(q, None, None, None, mass_matrix=True).mass
        assert M is not None
        return M

    def inertial_force(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """(n,) generalized inertial force ``M(q) qdd + h(q, qd)``."""
        return self.evaluate(q, qd, qdd, None).inertial

    def gyroscopic_force(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """(n,) velocity-product forces ``h(q, qd)`` (centrifugal, Coriolis, gyroscopic)."""
        return self.evaluate(q, qd, np.zeros(self.n_dof), None).inertial

    def applied_force(self, q: FloatArray, loads: BeamLoads) -> FloatArray:
        """(n,) generalized applied force Q(q) of the loads (Eq. (50) right-hand side)."""
        return self.evaluate(q, None, None, loads).applied

    def nodal_load_matrix(self, q: FloatArray) -> FloatArray:
        """(n, 6(N+1)) map from nodal [force, moment] in B (node-major) to generalized force: J^T."""
        JR, JT = self.jacobians(q)
        J = np.concatenate([JR, JT], axis=1)  # (N+1, 6, n)
        return J.reshape(-1, self.n_dof).T

    def load_jacobian(self, q: FloatArray, loads: BeamLoads) -> FloatArray:
        """(n, n) analytic dQ/dq of the applied loads at q (the load stiffness is ``-dQ/dq``).

        See :mod:`.load_jacobian`; symmetric for conservative loads (gravity, dead forces).
        """
        from .load_jacobian import applied_force_jacobian

        return applied_force_jacobian(self, q, loads)

    def load_jacobian_fd(self, q: FloatArray, loads: BeamLoads, rel_step: float = 1e-6) -> FloatArray:
        """(n, n) dQ/dq by central differences (the check of :meth:`load_jacobian`).

        Central differences of the analytic generalized force. The step is ``rel_step`` for a force
        strain and ``rel_step / l`` for a moment strain (an element rotation of ``rel_step`` rad),
        which balances truncation (~h^2) against round-off (~eps/h) at about 1e-10 relative.
        """
        n = self.n_dof
        out = np.empty((n, n))
        steps = np.where(self.dof_strain >= 3, rel_step / self.sections.lengths[self.dof_element], rel_step)
        for j in range(n):
            h = steps[j]
            dq = np.zeros(n)
            dq[j] = h
            out[:, j] = (self.applied_force(q + dq, loads) - self.applied_force(q - dq, loads)) / (2 * h)
        return out

    # ----------------------------------------------------------------------------- energies
    def strain_energy(self, q: FloatArray) -> float:
        """U = 1/2 q^T K q, J."""
        return 0.5 * float(q @ self.stiffness @ q)

    def kinetic_energy(self, q: FloatArray, qd: FloatArray) -> float:
        """T = 1/2 qd^T M(q) qd, J, summed from the station velocities in O(N) (no mass matrix):
        ``1/2 sum w (m |v + omega x C xi|^2 + omega . I_B omega)``.

        With the compiled kernels on, from the compiled evaluation (free right after a Newmark
        step, whose last evaluation is at the new state).
        """
        if kin_mod.USE_COMPILED:
            return self.workspace().kinetic_energy(_dofs(q, self.n_dof, "q"), _dofs(qd, self.n_dof, "qd"))
        st = self._stations
        ms = st.mass_slice
        kin = self._at(q, np.asarray(qd, float), None, st.elem[ms], st.sigma[ms], False)
        C = kin.rotations
        rc = np.einsum("kij,kj->ki", C, st.offset)
        w = kin.angular_velocities
        vc = kin.velocities + so3.cross(w, rc)
        wG = np.einsum("kji,kj->ki", C, w)  # omega in G
        rot = np.einsum("ki,kij,kj->k", wG, st.inertia, wG)
        return 0.5 * float(np.sum(st.mass * np.einsum("ki,ki->k", vc, vc) + rot))

    def applied_power(self, q: FloatArray, qd: FloatArray, loads: BeamLoads) -> float:
        """Power of the applied loads ``Q(q) . qd``, W (integrate it for the work in energy balances)."""
        return float(self.applied_force(q, loads) @ np.asarray(qd, float))

    def gravity_potential(self, q: FloatArray, gravity: FloatArray) -> float:
        """Potential of uniform gravity ``-sum m g . r_c``, J (for energy balances)."""
        st = self._stations
        kin = self._at(q, None, None, st.elem[st.mass_slice], st.sigma[st.mass_slice], False)
        rc = kin.positions + np.einsum("kij,kj->ki", kin.rotations, st.offset)
        return -float(np.sum(st.mass * (rc @ np.asarray(gravity, float))))

    @property
    def total_mass(self) -> float:
        """kg, distributed plus point masses."""
        return float(self._stations.mass.sum())


def _dofs(x: FloatArray, n: int, name: str) -> FloatArray:
    a = np.ascontiguousarray(x, dtype=float)
    if a.shape != (n,):
        raise ValueError(f"`{name}` must have shape ({n},), got {a.shape}")
    return a


def _shape(x: FloatArray, shape: tuple[int, ...], name: str) -> FloatArray:
    a = np.asarray(x, dtype=float)
    if a.shape != shape:
        raise ValueError(f"`{name}` must have shape {shape}, got {a.shape}")
    return a


_NO_GRAVITY = np.zeros(0)

__all__ = ["BeamLoads", "Evaluation", "StrainBeam"]
