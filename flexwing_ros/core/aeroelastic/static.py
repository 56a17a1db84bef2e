"""Static aeroelastic equilibrium, loosely coupled as in the paper (section 2.4).

Each outer iteration maps the beam to the lattice (Eq. 56), solves the steady VLM on the deformed
wing, transfers the loads to the nodes (Eqs. 57-58) and solves the nonlinear static beam under
them (follower aerodynamic loads plus gravity). The iterates are relaxed with Aitken's dynamic
factor (Irons & Tuck 1969; Kuettler & Wall 2008):
``omega_k = -omega_(k-1) r_(k-1).(r_k - r_(k-1)) / |r_k - r_(k-1)|^2`` with r the change the
structure asks for, which turns the fixed-point iteration into a secant method on the one
dominant (bending-twist) direction of the coupling.

``linear=True`` replaces the structure by its small-displacement version (the paper's Nastran SOL
144 comparison, its Fig. 18): the undeformed stiffness, loads projected with the undeformed
Jacobians, and the lattice moved by the linearized nodal displacements and rotations.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from flexwing_ros.core.beam import BeamLoads, StaticSolver, StrainBeam, so3
from flexwing_ros.errors import ConvergenceError

from .coupling import AeroLoads, WingKinematics
from .model import AeroelasticModel

Array = NDArray[np.float64]
log = logging.getLogger(__name__)


def rotation_from_vector(theta: Array) -> Array:
    """(K, 3, 3) rotation matrices exp(skew(theta)) of rotation vectors theta (K, 3) (so3.expm)."""
    return so3.expm(np.atleast_2d(np.asarray(theta, dtype=np.float64)))


def pitch_angle(rotations: Array) -> Array:
    """(K,) nose-up pitch of the chord line G2 of sections C_BG (K, 3, 3), rad (positive raises the LE)."""
    g2 = rotations[:, :, 1]
    return np.arctan2(-g2[:, 2], g2[:, 1])


class LinearStructure:
    """Small-displacement kinematics and loads of a beam about its undeformed state.

    Nodal displacements and rotations are ``J0 q`` (the Jacobians at q = 0), generalized loads
    ``J0^T [F; M]``; the stiffness is the beam's constant K.
    """

    def __init__(self, beam: StrainBeam) -> None:
        self.beam = beam
        q0 = np.zeros(beam.n_dof)
        k0 = beam.kinematics(q0)
        self.positions0 = k0.positions
        self.rotations0 = k0.rotations
        n_nodes = k0.positions.shape[0]
        self.load_matrix = beam.nodal_load_matrix(q0)  # (n, 6 (N+1))
        J = self.load_matrix.T.reshape(n_nodes, 6, beam.n_dof)
        self.jac_position, self.jac_rotation = J[:, :3], J[:, 3:]

    def kinematics(self, q: Array) -> WingKinematics:
        u = np.einsum("kin,n->ki", self.jac_position, q)
        th = np.einsum("kin,n->ki", self.jac_rotation, q)
        z = np.zeros_like(u)
        return WingKinematics(0.0, self.positions0 + u, rotation_from_vector(th) @ self.rotations0, z, z.copy())

    def generalized_force(self, forces: Array, moments: Array) -> Array:
        return self.load_matrix @ np.concatenate([forces, moments], axis=1).reshape(-1)


@dataclass(frozen=True)
class StaticAeroResult:
    """A static aeroelastic equilibrium.

    Attributes:
        speed: free-stream speed, m/s.
        q: (n,) equilibrium strains.
        kinematics: nodal positions and rotations at equilibrium (frame B).
        loads: the aerodynamic loads at equilibrium (its ``result`` holds the panel loads).
        iterations: outer (aero-structure) iterations.
        residuals: (iterations,) scaled norm of the structural update at each iteration.
        converged: whether the update fell below the tolerance.
        linear: small-displacement structure.
        undeformed_positions: (N+1, 3) node positions of the undeformed wing, m.
    """

    speed: float
    q: Array
    kinematics: WingKinematics
    loads: AeroLoads
    iterations: int
    residuals: tuple[float, ...]
    converged: bool
    linear: bool
    undeformed_positions: Array

    @property
    def tip_displacement(self) -> Array:
        """(3,) displacement of the tip node from the undeformed state, m (frame B)."""
        return self.kinematics.positions[-1] - self.undeformed_positions[-1]

    @property
    def displacements(self) -> Array:
        """(N+1, 3) nodal displacements from the undeformed state, m (frame B)."""
        return self.kinematics.positions - self.undeformed_positions

    @property
    def tip_twist(self) -> float:
        """Tip pitch relative to the root section, rad (nose-up positive)."""
        p = pitch_angle(self.kinematics.rotations)
        return float(p[-1] - p[0])


def solve_static_aero(
    model: AeroelasticModel,
    speed: float,
    *,
    linear: bool = False,
    q0: Array | None = None,
    tol: float = 1e-8,
    max_iterations: int = 80,
    relaxation: float = 0.5,
    raise_on_failure: bool = True,
) -> StaticAeroResult:
    """Static aeroelastic equilibrium at free-stream ``speed`` (m/s) with gravity.

    Args:
        model: the coupled model (root angle of attack in the beam's root rotation).
        speed: m/s, > 0.
        linear: small-displacement structure (see the module doc).
        q0: (n,) starting strains (e.g. the equilibrium at a nearby speed); default undeformed.
        tol: convergence when the scaled structural update is below ``tol`` times the scaled
            strains (scaled by :attr:`StrainBeam.dof_scale`, so bending and extension weigh alike).
        max_iterations: outer iterations.
        relaxation: first relaxation factor (Aitken adapts it afterwards).

    Raises:
        ConvergenceError: no convergence in ``max_iterations`` (unless ``raise_on_failure`` is False).
    """
    beam = model.beam
    aero = model.aero_part(speed)
    D = beam.dof_scale
    n = beam.n_dof
    q = np.zeros(n) if q0 is None else np.asarray(q0, float).copy()
    lin = LinearStructure(beam) if linear else None
    solver = None if linear else StaticSolver(beam, tol=1e-11)
    if lin is not None:
        Qg = beam.applied_force(np.zeros(n), BeamLoads(gravity=model.gravity))
        chol = np.linalg.cholesky(beam.stiffness)
    omega = relaxation
    r_prev: Array | None = None
    residuals: list[float] = []
    converged = False
    loads = None
    kin = None
    for it in range(1, max_iterations + 1):
        kin = lin.kinematics(q) if lin is not None else WingKinematics.of_beam(beam, q)
        loads = aero.steady_loads(kin)
        if lin is not None:
            rhs = lin.generalized_force(loads.forces, loads.moments) + Qg
            target = np.linalg.solve(chol.T, np.linalg.solve(chol, rhs))
        else:
            assert solver is not None
            target = solver.solve(loads.beam_loads(model.gravity), steps=1, q0=q).q
        r = (target - q) / D
        res = float(np.linalg.norm(r))
        scale = max(float(np.linalg.norm(target / D)), 1e-30)
        residuals.append(res / scale)
        log.debug("static aero %.3f m/s it %d: update %.3e (omega %.3f)", speed, it, res / scale, omega)
        if res <= tol * scale:
            q = target
            converged = True
            break
        if r_prev is not None:
            dr = r - r_prev
            denom = float(dr @ dr)
            if denom > 0:
                omega = float(np.clip(-omega * float(r_prev @ dr) / denom, 0.05, 2.0))
        q = q + omega * r * D
        r_prev = r
    assert loads is not None and kin is not None
    if converged:
        kin = lin.kinematics(q) if lin is not None else WingKinematics.of_beam(beam, q)
        loads = aero.steady_loads(kin)
    elif raise_on_failure:
        raise ConvergenceError(
            f"static aeroelastic iteration at {speed:.4g} m/s did not converge",
            step=0, iterations=len(residuals), residual=residuals[-1],
        )
    undeformed = beam.kinematics(np.zeros(n)).positions
    return StaticAeroResult(speed, q, kin, loads, len(residuals), tuple(residuals), converged, linear, undeformed)




def aerodynamic_stiffness(model: AeroelasticModel, speed: float, rel_step: float = 1e-6) -> Array:
    """(n, n) steady aerodynamic stiffness dQ_aero/dq about the undeformed wing at ``speed``.

    Q_aero(q) = J0^T [F; M] of the steady VLM loads on the lattice moved by the linearized
    displacements (:class:`LinearStructure`); central differences of step ``rel_step`` per unit
    strain times the element length scale (the loads are linear in q up to O(q^2), so the step only
    trades truncation for round-off).
    """
    beam = model.beam
    lin = LinearStructure(beam)
    aero = model.aero_part(speed)
    n = beam.n_dof
    A = np.empty((n, n))
    h = rel_step / beam.sections.lengths[beam.dof_element]
    for j in range(n):
        dq = np.zeros(n)
        dq[j] = h[j]
        fp = aero.steady_loads(lin.kinematics(dq))
        fm = aero.steady_loads(lin.kinematics(-dq))
        A[:, j] = (lin.generalized_force(fp.forces, fp.moments) - lin.generalized_force(fm.forces, fm.moments)) / (2 * h[j])
    return A


def divergence_speed(model: AeroelasticModel, reference_speed: float = 10.0) -> float:
    """Static divergence speed (m/s) of the linear wing: the smallest dynamic-pressure factor
    lambda with (K - lambda A_ref) x = 0, A_ref the aerodynamic stiffness at ``reference_speed``
    (A scales with the dynamic pressure, so V_D = reference_speed sqrt(lambda)). inf if none.
    """
    A = aerodynamic_stiffness(model, reference_speed)
    lam = np.linalg.eigvals(np.linalg.solve(model.beam.stiffness, A))
    # K x = lambda A x  <=>  K^-1 A x = (1 / lambda) x
    mu = lam[(np.abs(lam.imag) < 1e-9 * np.abs(lam).max()) & (lam.real > 0)].real
    if mu.size == 0:
        return float("inf")
    return float(reference_speed * np.sqrt(1.0 / mu.max()))


__all__ = ["LinearStructure", "StaticAeroResult", "aerodynamic_stiffness", "divergence_speed", "pitch_angle",
           "rotation_from_vector", "solve_static_aero"]
