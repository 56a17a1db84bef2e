"""The exact point kinematics of the strain-based beam, a reference written apart from the beam's
own recursion: checked against time finite differences of its geometry, then
``StrainBeam.kinematics_at`` checked against it.

The reference: Exact kinematics of any point of the strain-based beam from its strains and their rates.

Inside an element the strains are constant in s, so the fields along the arc obey linear ODEs
with constant coefficients. In the local frame G at arc length s (K = k + kappa the total
curvature, g = e1 + gamma the stretched tangent, dots = time derivatives at fixed s):

    C' = C K~,  R' = C g                                        (geometry, the paper's Eqs. 26-29)
    W'  = -K x W + K.                                           (angular velocity W = C^T omega)
    V'  = -K x V - g x W + g.                                   (velocity V = C^T v)
    A'  = -K x A - K. x W + K..                                 (angular acceleration A = dW/dt = C^T alpha)
    Vd' = -K x Vd - K. x V - g x A - g. x W + g..               (Vd = dV/dt; a = C (W x V + Vd))

(from differentiating ``dR/ds = C g`` and ``dC/ds = C K~`` in time and swapping the order of the
derivatives). The 12 unknowns plus a constant 1 form ``x' = M x`` with M constant over an element,
so ``x(s) = expm(s M) x(0)`` is exact; the geometry uses the closed-form rotation integral. Marching
from the clamped root gives every point's position, rotation, velocity, angular velocity,
acceleration and angular acceleration with no interpolation error: what the ADXL345 needs at its
station.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.linalg import expm

from flexwing_ros.core.beam import BeamSections, StrainBeam, so3

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class PointKinematics:
    """Kinematics of one beam point, frame B (SI)."""

    r_B: FloatArray  # (3,) position
    C_BG: FloatArray  # (3, 3) rotation
    v_B: FloatArray  # (3,) velocity
    omega_B: FloatArray  # (3,) angular velocity
    a_B: FloatArray  # (3,) acceleration
    alpha_B: FloatArray  # (3,) angular acceleration


def point_kinematics(
    s: float,
    s_edges: FloatArray,
    strains: FloatArray,
    strain_rates: FloatArray,
    strain_accelerations: FloatArray,
    initial_curvature: FloatArray | None = None,
) -> PointKinematics:
    """Exact kinematics at arc length s of a beam clamped at the root (fixed in B).

    Args:
        s: arc length of the point, m (0 <= s <= s_edges[-1]).
        s_edges: (N+1,) element edges, m.
        strains, strain_rates, strain_accelerations: (N, 6) per element in the project order
            [gamma1, gamma2, gamma3, kappa1, kappa2, kappa3] and their first and second time derivatives.
        initial_curvature: (N, 3) undeformed curvature k (default straight: zero).

    Returns:
        :class:`PointKinematics` at s.
    """
    s_edges = np.asarray(s_edges, dtype=float)
    e = np.asarray(strains, dtype=float)
    ed = np.asarray(strain_rates, dtype=float)
    edd = np.asarray(strain_accelerations, dtype=float)
    n = s_edges.size - 1
    if e.shape != (n, 6) or ed.shape != (n, 6) or edd.shape != (n, 6):
        raise ValueError("`strains`, `strain_rates`, `strain_accelerations` must be (N, 6) with N = len(s_edges) - 1")
    if not s_edges[0] <= s <= s_edges[-1]:
        raise ValueError("`s` must lie on the beam")
    k0 = np.zeros((n, 3)) if initial_curvature is None else np.asarray(initial_curvature, dtype=float)
    C = np.eye(3)
    r = np.zeros(3)
    x = np.zeros(13)
    x[12] = 1.0  # [W, V, A, Vd, 1]
    e1 = np.array([1.0, 0.0, 0.0])
    for i in range(n):
        if s <= s_edges[i]:
            break
        h = min(s, s_edges[i + 1]) - s_edges[i]
        K, Kd, Kdd = k0[i] + e[i, 3:], ed[i, 3:], edd[i, 3:]
        g, gd, gdd = e1 + e[i, :3], ed[i, :3], edd[i, :3]
        M = np.zeros((13, 13))
        Kx, Kdx, gx, gdx = so3.skew(K), so3.skew(Kd), so3.skew(g), so3.skew(gd)
        M[0:3, 0:3] = -Kx
        M[0:3, 12] = Kd
        M[3:6, 3:6] = -Kx
        M[3:6, 0:3] = -gx
        M[3:6, 12] = gd
        M[6:9, 6:9] = -Kx
        M[6:9, 0:3] = -Kdx
        M[6:9, 12] = Kdd
        M[9:12, 9:12] = -Kx
        M[9:12, 3:6] = -Kdx
        M[9:12, 6:9] = -gx
        M[9:12, 0:3] = -gdx
        M[9:12, 12] = gdd
        x = expm(h * M) @ x
        E, Q = so3.expm(h * K), h * so3.tangent(h * K)  # exp(h K~) and int_0^h exp(t K~) dt
        r = r + C @ (Q @ g)
        C = C @ E
    W, V, A, Vd = x[0:3], x[3:6], x[6:9], x[9:12]
    return PointKinematics(r_B=r, C_BG=C, v_B=C @ V, omega_B=C @ W, a_B=C @ (np.cross(W, V) + Vd), alpha_B=C @ A)


N = 5
EDGES = np.linspace(0.0, 0.9, N + 1)
RNG = np.random.default_rng(7)
# Large, fully 3-D strain histories e(t) = e0 + e1 t + e2 t^2 / 2 (curvature x length up to ~1.5 rad).
E0 = RNG.normal(size=(N, 6)) * np.array([0.01, 0.02, 0.02, 0.5, 1.0, 0.5])
E1 = RNG.normal(size=(N, 6)) * np.array([0.01, 0.02, 0.02, 0.5, 1.0, 0.5])
E2 = RNG.normal(size=(N, 6)) * np.array([0.01, 0.02, 0.02, 0.5, 1.0, 0.5])


def geometry(s: float, t: float) -> tuple[np.ndarray, np.ndarray]:
    k = point_kinematics(s, EDGES, E0 + E1 * t + 0.5 * E2 * t * t, np.zeros((N, 6)), np.zeros((N, 6)))
    return k.r_B, k.C_BG


def axial(m: np.ndarray) -> np.ndarray:
    return 0.5 * np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])


@pytest.mark.parametrize("s", [0.0, 0.13, 0.36, 0.9])
def test_point_kinematics_matches_finite_differences(s: float) -> None:
    t, h = 0.3, 1e-3
    kin = point_kinematics(s, EDGES, E0 + E1 * t + 0.5 * E2 * t * t, E1 + E2 * t, E2)
    rs, Cs = zip(*(geometry(s, t + j * h) for j in (-2, -1, 0, 1, 2)))
    rs, Cs = np.array(rs), np.array(Cs)
    d1 = np.array([1, -8, 0, 8, -1]) / (12 * h)  # 4th-order central differences
    d2 = np.array([-1, 16, -30, 16, -1]) / (12 * h * h)
    v_fd = np.tensordot(d1, rs, axes=1)
    a_fd = np.tensordot(d2, rs, axes=1)
    Cd = np.tensordot(d1, Cs, axes=1)
    Cdd = np.tensordot(d2, Cs, axes=1)
    omega_fd = axial(Cd @ Cs[2].T)
    # C'' C^T = alpha~ + omega~ omega~: the skew part is alpha~.
    alpha_fd = axial(Cdd @ Cs[2].T)
    np.testing.assert_allclose(kin.r_B, rs[2], atol=1e-14)
    # Truncation ~ h^4 |d^5 r / dt^5| ~ 1e-12, round-off ~ eps / h^2 ~ 2e-10: assert 1e-7.
    for got, ref in ((kin.v_B, v_fd), (kin.a_B, a_fd), (kin.omega_B, omega_fd), (kin.alpha_B, alpha_fd)):
        np.testing.assert_allclose(got, ref, atol=1e-7 * max(1.0, np.abs(ref).max()))
    if s == 0.0:
        assert np.all(kin.a_B == 0.0) and np.all(kin.v_B == 0.0)  # the clamped root


def test_rigid_rotation_limit_and_errors() -> None:
    # A single straight element whose curvature kappa2 grows at a constant rate from zero: at
    # t = 0 the tip of a length-L element has speed |dK/dt| L^2 / 2 normal to the spar.
    e = np.zeros((1, 6))
    ed = np.zeros((1, 6))
    ed[0, 4] = -0.4
    kin = point_kinematics(0.9, np.array([0.0, 0.9]), e, ed, np.zeros((1, 6)))
    np.testing.assert_allclose(kin.v_B, [0.0, 0.0, 0.4 * 0.81 / 2], atol=1e-15)
    np.testing.assert_allclose(kin.omega_B, [0.0, -0.4 * 0.9, 0.0], atol=1e-15)
    with pytest.raises(ValueError, match="on the beam"):
        point_kinematics(1.0, np.array([0.0, 0.9]), e, ed, ed)


def test_strain_beam_kinematics_at_matches_the_reference() -> None:
    # The beam's compiled/numpy recursion (StrainBeam.kinematics_at) against the reference above
    # on a beam with all six strains active and an initial curvature, at large random states
    # (element rotations ~1 rad), at points inside elements and on nodes. Both are exact: they
    # differ by round-off (measured <= 6e-16 relative); bound 1e-12 relative.
    n, span = 5, 0.9
    k0 = np.tile([0.2, -0.3, 0.4], (n, 1))
    sec = BeamSections.uniform(span, n, EA=1e4, GA2=3e3, GA3=3e3, GJ=1.0, EI2=2.0, EI3=3.0, mass=0.8,
                               initial_curvature=k0)
    beam = StrainBeam(sec)
    rng = np.random.default_rng(11)
    scale = np.where(beam.dof_strain < 3, 0.02, 1.0)
    q, qd, qdd = (rng.normal(size=beam.n_dof) * scale for _ in range(3))
    edges = beam.sections.node_arc_lengths
    s = np.array([0.0, 0.05, 0.18, 0.36, 0.5, 0.77, edges[-1]])  # the tip: the beam's own arc length
    got = beam.kinematics_at(q, qd, qdd, s)
    e, ed, edd = beam.full_strains(q), beam.full_strains(qd), beam.full_strains(qdd)
    for i, si in enumerate(s):
        ref = point_kinematics(float(si), edges, e, ed, edd, k0)
        for a, b in ((got.positions[i], ref.r_B), (got.rotations[i], ref.C_BG), (got.velocities[i], ref.v_B),
                     (got.angular_velocities[i], ref.omega_B), (got.accelerations[i], ref.a_B),
                     (got.angular_accelerations[i], ref.alpha_B)):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * max(1.0, np.abs(b).max()))
