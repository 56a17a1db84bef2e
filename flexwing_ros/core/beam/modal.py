"""Linearisation about an equilibrium, modal analysis and structural damping matrices.

About an equilibrium q0 under loads (qd = 0), the small motions ``q = q0 + dq`` obey
``M(q0) dqdd + C dqd + (K - dQ/dq(q0)) dq = dQ_ext``: the velocity-product terms are quadratic in
qd and drop out, the tangent stiffness is the constant K minus the load Jacobian, computed
analytically (:mod:`.load_jacobian`, checked against central differences); for conservative loads
(gravity, dead forces) it is symmetric.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from .model import BeamLoads, StrainBeam

FloatArray = NDArray[np.float64]

#: Mode labels by the strain family that holds most of the mode's strain energy.
MODE_KINDS: tuple[str, ...] = ("axial", "chord", "flap", "torsion")
# Strain index -> family: gamma1 axial; gamma2, kappa3 chordwise (in-plane) bending; gamma3, kappa2
# flap bending; kappa1 torsion.
_FAMILY = np.array([0, 1, 2, 3, 2, 1])


@dataclass(frozen=True)
class LinearizedBeam:
    """The beam linearized about an equilibrium.

    Attributes:
        q0: (n,) the equilibrium strains.
        mass: (n, n) M(q0). stiffness: (n, n) tangent stiffness K - dQ/dq.
        damping: (n, n) the structural damping matrix (zeros if none).
        load_jacobian: (n, n) dQ/dq of the equilibrium loads.
        nodal_load_matrix: (n, 6(N+1)) J^T mapping nodal [force, moment] in B (node-major) to
            generalized forces, for aerodynamic loads.
        node_jacobian: (6(N+1), n) nodal [displacement, rotation] in B per unit dq (= its transpose).
    """

    q0: FloatArray
    mass: FloatArray
    stiffness: FloatArray
    damping: FloatArray
    load_jacobian: FloatArray
    nodal_load_matrix: FloatArray

    @property
    def node_jacobian(self) -> FloatArray:
        return self.nodal_load_matrix.T


def linearize(
    beam: StrainBeam,
    q0: FloatArray | None = None,
    loads: BeamLoads | None = None,
    damping: FloatArray | None = None,
) -> LinearizedBeam:
    """Mass, tangent stiffness, damping and load Jacobian about the equilibrium q0 (default undeformed)."""
    n = beam.n_dof
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, float)
    M = beam.mass_matrix(q0)
    G = beam.load_jacobian(q0, loads) if loads is not None else np.zeros((n, n))
    C = np.zeros((n, n)) if damping is None else np.asarray(damping, float)
    return LinearizedBeam(q0, M, beam.stiffness - G, C, G, beam.nodal_load_matrix(q0))


@dataclass(frozen=True)
class ModalResult:
    """Natural modes about an equilibrium, in ascending frequency.

    Attributes:
        frequencies_hz: (m,) Hz.
        shapes: (m, n) mass-normalized mode shapes in strain coordinates.
        kinds: mode labels in ``MODE_KINDS`` (the strain family with most strain energy).
        energy_fractions: (m, 4) strain-energy share of the axial, chord, flap and torsion strains.
        node_displacements: (m, N+1, 3) nodal displacement per mode in B (the shape to plot).
        node_rotations: (m, N+1, 3) nodal rotation per mode in B.
    """

    frequencies_hz: FloatArray
    shapes: FloatArray
    kinds: tuple[str, ...]
    energy_fractions: FloatArray
    node_displacements: FloatArray
    node_rotations: FloatArray


def modal_analysis(
    beam: StrainBeam,
    q0: FloatArray | None = None,
    loads: BeamLoads | None = None,
    n_modes: int = 10,
) -> ModalResult:
    """Natural frequencies and modes of the beam linearized about q0 under ``loads``.

    Solves ``K_t phi = omega^2 M phi`` (symmetric part of K_t: non-conservative follower loads
    make it non-symmetric; their modes are then the symmetric approximation). A mode that the
    preload makes unstable (omega^2 < 0, e.g. a beam compressed past buckling) is reported at 0 Hz.
    """
    lin = linearize(beam, q0, loads)
    n = beam.n_dof
    m = min(int(n_modes), n)
    if m < 1:
        raise ValueError("`n_modes` must be >= 1")
    Kt = 0.5 * (lin.stiffness + lin.stiffness.T)
    w2, phi = _lowest_modes(Kt, lin.mass, beam.dof_scale, m)
    freqs = np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi)
    shapes = phi.T  # phi^T M phi = I
    # Strain-energy content per family, with the constant K (the elastic energy of the mode).
    e = shapes * (beam.stiffness @ shapes.T).T
    fam = _FAMILY[beam.dof_strain]
    frac = np.stack([e[:, fam == k].sum(axis=1) for k in range(4)], axis=1)
    frac = frac / np.maximum(frac.sum(axis=1, keepdims=True), 1e-300)
    kinds = tuple(MODE_KINDS[int(k)] for k in np.argmax(frac, axis=1))
    J = lin.node_jacobian.reshape(beam.n_elements + 1, 6, n)
    disp = np.einsum("kin,mn->mki", J[:, :3], shapes)
    rot = np.einsum("kin,mn->mki", J[:, 3:], shapes)
    return ModalResult(freqs, shapes, kinds, frac, disp, rot)


def modal_damping_matrix(
    beam: StrainBeam, ratio: float | FloatArray, q0: FloatArray | None = None, n_modes: int | None = None
) -> FloatArray:
    """Damping matrix giving the modal damping ratio(s) ``ratio`` at q0 (default undeformed).

    ``C = M Phi diag(2 zeta_j omega_j) Phi^T M`` with mass-normalized modes Phi of (K, M(q0)), so
    that ``Phi^T C Phi = diag(2 zeta omega)``; modes past ``n_modes`` (default all) are undamped.
    """
    n = beam.n_dof
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, float)
    m = n if n_modes is None else min(int(n_modes), n)
    zeta = np.broadcast_to(np.asarray(ratio, float), (m,)) if np.ndim(ratio) == 0 else np.asarray(ratio, float)[:m]
    if np.any(zeta < 0):
        raise ValueError("damping ratios must be >= 0")
    if zeta.size == 0:
        return np.zeros((n, n))
    # With K = L L^T (scaled) and L^-1 M L^-T = V diag(mu) V^T, the mass-normalized modes are
    # Phi = L^-T V mu^-1/2 and omega = mu^-1/2, so M Phi = L V mu^1/2 and
    # C = L V diag(2 zeta mu^1/2) V^T L^T: no 1/mu, no factor of the ill-conditioned M.
    d = beam.dof_scale
    L = scipy.linalg.cholesky(d[:, None] * beam.stiffness * d, lower=True)  # K is positive definite
    A = _congruence(L, d[:, None] * beam.mass_matrix(q0) * d)
    mu, V = scipy.linalg.eigh(A, subset_by_index=[n - zeta.size, n - 1])
    mu, V = mu[::-1], V[:, ::-1]  # descending mu: ascending frequency
    P = L @ V
    Cs = (P * (2.0 * zeta * np.sqrt(np.maximum(mu, 0.0)))) @ P.T
    return (Cs / d[:, None]) / d


def _factor_shifted(Ks: FloatArray, Ms: FloatArray) -> tuple[FloatArray, float]:
    """Lower Cholesky factor of ``Ks + sigma Ms`` and the shift sigma (0 when Ks is positive definite).

    An indefinite tangent stiffness (a preload past buckling) is shifted by twice the most negative
    eigenvalue of the pencil (Ks, Ms), estimated with the direct solver, or by twice that estimate's
    error bound (eps n times the largest eigenvalue) if larger: Ks + sigma Ms then keeps a margin of
    about sigma / 2, so the shifted reversed pencil stays well separated. The shift need not be
    precise: the modes are accurate while sigma is small against their gaps over eps. Should the
    estimate still fall short, the shift grows by 4 until the factor exists.
    """
    try:
        return scipy.linalg.cholesky(Ks, lower=True), 0.0
    except np.linalg.LinAlgError:
        pass
    w = scipy.linalg.eigh(Ks, Ms, eigvals_only=True)
    sigma = 2.0 * max(-w[0], 16 * Ks.shape[0] * np.finfo(float).eps * np.abs(w).max())
    for _ in range(40):
        try:
            return scipy.linalg.cholesky(Ks + sigma * Ms, lower=True), sigma
        except np.linalg.LinAlgError:
            sigma *= 4.0
    raise np.linalg.LinAlgError("the tangent stiffness could not be shifted to positive definite")


def _congruence(L: FloatArray, Ms: FloatArray) -> FloatArray:
    """``L^-1 Ms L^-T`` for a lower-triangular L, symmetrized."""
    X = scipy.linalg.solve_triangular(L, Ms, lower=True)
    A = scipy.linalg.solve_triangular(L, X.T, lower=True)
    return 0.5 * (A + A.T)


def _lowest_modes(Kt: FloatArray, M: FloatArray, d: FloatArray, m: int) -> tuple[FloatArray, FloatArray]:
    """The m lowest eigenpairs of ``Kt phi = lambda M phi``: lambda ascending, phi (n, m) with phi^T M phi = I.

    In strain coordinates M is badly conditioned (condition 4e9 at 128 elements) and Kt is not
    (unit diagonal after the DOF scaling d). Solving with a factor of M, the low eigenvalues would
    carry a relative error of eps * lambda_max / lambda_min. Instead the reversed pencil
    ``M phi = mu Kt phi`` is solved through the Cholesky factor Kt = L L^T: its largest eigenvalues
    mu = 1 / lambda, those of the symmetric L^-1 M L^-T, are then accurate to eps relative. The
    eigenvalues reported are the Rayleigh quotients of the modes in (Kt, M) themselves, which also
    holds when Kt is indefinite and the factor is of the shifted Kt + sigma M.

    Near a buckling load lambda_0 + sigma is close to 0 and the other modes would lose
    orthogonality (by eps (lambda_j + sigma) / (lambda_0 + sigma)); the shift is then moved to
    half the first gap below lambda_0 and the modes solved again.
    """
    n = Kt.shape[0]
    Ks, Ms = d[:, None] * Kt * d, d[:, None] * M * d
    k = min(max(m, 2), n)  # one more mode than asked for when m = 1: the first gap
    L, sigma = _factor_shifted(Ks, Ms)
    lam, phi = _reversed_pencil(L, Ks, Ms, k)
    if k >= 2 and lam[0] + sigma < 1e-3 * (lam[1] - lam[0]):
        sigma = 0.5 * (lam[1] - lam[0]) - lam[0]
        try:
            lam, phi = _reversed_pencil(scipy.linalg.cholesky(Ks + sigma * Ms, lower=True), Ks, Ms, k)
        except np.linalg.LinAlgError:
            pass  # keep the first solution (a degenerate lowest pair at 0)
    return lam[:m], d[:, None] * phi[:, :m]


def _reversed_pencil(L: FloatArray, Ks: FloatArray, Ms: FloatArray, k: int) -> tuple[FloatArray, FloatArray]:
    """The k modes of the largest eigenvalues of L^-1 Ms L^-T: Rayleigh quotients in (Ks, Ms), ascending, and
    the Ms-normalized modes (scaled DOF)."""
    n = Ks.shape[0]
    _, V = scipy.linalg.eigh(_congruence(L, Ms), subset_by_index=[n - k, n - 1])
    phi = scipy.linalg.solve_triangular(L, V[:, ::-1], lower=True, trans="T")
    mass = np.einsum("im,im->m", phi, Ms @ phi)
    lam = np.einsum("im,im->m", phi, Ks @ phi) / mass
    order = np.argsort(lam, kind="stable")
    return lam[order], phi[:, order] / np.sqrt(mass[order])


def rayleigh_damping_matrix(
    beam: StrainBeam, alpha: float, beta: float, q0: FloatArray | None = None
) -> FloatArray:
    """Rayleigh damping ``C = alpha M(q0) + beta K`` (alpha in 1/s, beta in s)."""
    if alpha < 0 or beta < 0:
        raise ValueError("Rayleigh coefficients must be >= 0")
    q0 = np.zeros(beam.n_dof) if q0 is None else np.asarray(q0, float)
    return alpha * beam.mass_matrix(q0) + beta * beam.stiffness
