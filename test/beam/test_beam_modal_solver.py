"""The modal eigensolver: exact eigenpairs of (K_t, M), also past buckling, and the modal damping."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from flexwing_ros.core.beam import (
    BeamLoads,
    BeamSections,
    StrainBeam,
    linearize,
    modal_analysis,
    modal_damping_matrix,
    solve_static,
)

from beam_fixtures import general_beam


def ruler(n: int = 10) -> StrainBeam:
    return StrainBeam(BeamSections.uniform(0.9, n, EA=1.1e7, GA2=None, GA3=None, GJ=3.2, EI2=2.07,
                                           EI3=1125.0, mass=0.41, inertia=(4e-4, 0, 0)))


def standing(g: float) -> BeamLoads:
    """Gravity g along -x: the ruler stands on its root, compressed by its weight (buckles at 54.3)."""
    return BeamLoads(gravity=np.array([-g, 0.0, 0.0]))


def check_eigenpairs(beam: StrainBeam, q0: np.ndarray | None, loads: BeamLoads | None, m: int) -> np.ndarray:
    """Assert that modal_analysis returns eigenpairs of the symmetric tangent pencil; returns lambda."""
    lin = linearize(beam, q0, loads)
    Kt, M = 0.5 * (lin.stiffness + lin.stiffness.T), lin.mass
    res = modal_analysis(beam, q0, loads, n_modes=m)
    phi = res.shapes.T
    d = beam.dof_scale
    Ks, Ms, y = d[:, None] * Kt * d, d[:, None] * M * d, phi / d[:, None]
    # Rounding of a product with Ks in the scaled DOF y = q / d (unit-diagonal K), per mode.
    floor = 100 * len(d) * np.finfo(float).eps * np.linalg.norm(Ks, 2) * np.linalg.norm(y, axis=0)
    lam = np.einsum("im,im->m", phi, Kt @ phi)  # Rayleigh quotients (phi^T M phi = 1)
    # omega^2 is the Rayleigh quotient to rounding; relative 1e-10, or the rounding floor of a
    # mode whose tangent stiffness nearly vanishes (at a buckling load).
    w2 = (2 * np.pi * res.frequencies_hz) ** 2
    assert np.all(np.abs(w2 - np.maximum(lam, 0.0)) <= 1e-10 * np.abs(lam) + floor * np.linalg.norm(y, axis=0))
    # Mass-normalized and M-orthogonal to rounding (eps times the retained frequency spread).
    np.testing.assert_allclose(phi.T @ M @ phi, np.eye(m), atol=1e-10)
    # Residual relative to its two terms: rounding level. For a mode whose tangent stiffness nearly
    # vanishes the terms are themselves tiny, and the floor is the rounding of Ks y.
    r = np.linalg.norm(Ks @ y - (Ms @ y) * lam, axis=0)
    size = np.linalg.norm(Ks @ y, axis=0) + np.abs(lam) * np.linalg.norm(Ms @ y, axis=0)
    assert np.all(r < 1e-10 * size + floor), (r, size, floor)
    assert np.all(np.diff(res.frequencies_hz) >= 0)
    return lam


@pytest.mark.parametrize("g", [0.0, 54.0, 55.0, 98.1])
def test_modes_below_and_past_buckling(g: float) -> None:
    """Standing ruler: as many unstable (0 Hz) modes as the tangent stiffness has negative eigenvalues."""
    beam = ruler()
    loads = standing(g) if g else None
    lam = check_eigenpairs(beam, None, loads, 6)
    lin = linearize(beam, None, loads)
    d = beam.dof_scale
    # Sylvester's law of inertia: the pencil (Kt, M) with M > 0 has as many negative eigenvalues
    # as Kt itself, whose scaled form is well-conditioned.
    negative = int(np.sum(np.linalg.eigvalsh(d[:, None] * (lin.stiffness + lin.stiffness.T) * d) < 0))
    assert int(np.sum(lam < 0)) == negative == (1 if g > 54.3 else 0)
    assert modal_analysis(beam, None, loads, n_modes=6).kinds[0] == "flap"


def test_first_flap_eigenvalue_passes_smoothly_through_buckling() -> None:
    """omega_1^2 falls linearly with the weight near the critical load and changes sign there."""
    beam = ruler()
    gs = np.array([53.0, 54.0, 55.0, 56.0])
    lam = np.array([check_eigenpairs(beam, None, standing(g), 2)[0] for g in gs])
    assert lam[0] > lam[1] > 0 > lam[2] > lam[3]
    # Equal steps in g give nearly equal steps in lambda: their spread is 3e-4 of a step (measured,
    # the curvature of lambda(g)); 1e-2 fails at any jump or kink across the shifted branch.
    steps = np.diff(lam)
    assert np.ptp(steps) < 0.01 * np.abs(steps).mean(), steps


@pytest.mark.parametrize("n", [10, 64])
def test_modes_at_the_critical_load(n: int) -> None:
    """At buckling (omega_1^2 ~ 0, a singular tangent stiffness) the other modes stay exact."""
    beam = ruler(n)
    g = [54.0, 55.0]
    lam = [check_eigenpairs(beam, None, standing(x), 6)[0] for x in g]
    for _ in range(2):  # secant steps onto the critical load
        g.append(g[-1] - lam[-1] * (g[-1] - g[-2]) / (lam[-1] - lam[-2]))
        lam.append(check_eigenpairs(beam, None, standing(g[-1]), 6)[0])
    lam2 = check_eigenpairs(beam, None, standing(g[-1]), 6)[1]
    assert abs(lam[-1]) < 1e-6 * lam2, (g, lam)  # this close: M-orthogonality alone is then eps / 1e-6


def test_modes_of_a_general_beam_about_a_loaded_equilibrium() -> None:
    """All six strains, offsets, point masses, follower and dead loads: exact eigenpairs."""
    beam = general_beam(6)
    F = np.zeros((7, 3))
    F[-1] = [0.0, 0.5, 1.0]
    loads = BeamLoads(nodal_forces=F, gravity=np.array([0.0, 0.0, -9.81]))
    q0 = solve_static(beam, loads).q
    check_eigenpairs(beam, q0, loads, 12)
    check_eigenpairs(beam, q0, loads, beam.n_dof)  # every mode, the stiff axial ones too


def test_modes_agree_with_the_direct_solver_on_a_coarse_beam() -> None:
    """N = 2, rigid extension: the eigenvalue spread is only 6e4, the factor of M costs nothing."""
    beam = StrainBeam(BeamSections.uniform(0.9, 2, EA=None, GA2=None, GA3=None, GJ=3.2, EI2=2.07,
                                           EI3=1125.0, mass=0.41, inertia=(4e-4, 0, 0)))
    M, K = beam.mass_matrix(np.zeros(beam.n_dof)), beam.stiffness
    w2 = scipy.linalg.eigh(K, M, eigvals_only=True)
    f = modal_analysis(beam, n_modes=beam.n_dof).frequencies_hz
    # Both accurate to eps times the spread (1e-11) at either end of it, halved by the root.
    np.testing.assert_allclose(f, np.sqrt(w2) / (2 * np.pi), rtol=1e-10)


def test_modal_damping_about_a_deformed_state_with_few_modes() -> None:
    """C built at a deformed q0 from its first 4 modes: those get 2 zeta omega, the rest nothing."""
    beam = general_beam(6)
    loads = BeamLoads(gravity=np.array([0.0, 0.0, -9.81]))
    q0 = solve_static(beam, loads).q
    C = modal_damping_matrix(beam, 0.03, q0, n_modes=4)
    res = modal_analysis(beam, q0, None, n_modes=8)  # modes of (K, M(q0)), as for the damping
    w = 2 * np.pi * res.frequencies_hz
    D = res.shapes @ C @ res.shapes.T
    expect = np.diag(2 * np.r_[np.full(4, 0.03), np.zeros(4)] * w)
    # Rounding level relative to the largest modal damping retained.
    np.testing.assert_allclose(D, expect, rtol=0, atol=1e-10 * expect.max())
    np.testing.assert_allclose(C, C.T, rtol=0, atol=1e-14 * np.abs(C).max())
    assert not np.any(modal_damping_matrix(beam, [], q0))
    with pytest.raises(ValueError, match=">= 0"):
        modal_damping_matrix(beam, -0.01)
