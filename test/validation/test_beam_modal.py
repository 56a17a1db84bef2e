"""Natural frequencies of the strain-based beam against exact continuous-beam solutions (issue 3).

Flap bending is compared with the Euler-Bernoulli cantilever with a tip mass Mt and tip rotary
inertia Jt, whose frequency equation we solve here from the 4x4 boundary-condition determinant
(W(0) = W'(0) = 0, EI W''(L) = Jt w^2 W'(L), EI W'''(L) = -Mt w^2 W(L)); torsion with the
uniform shaft with a tip disc, ``cot(kL) = (Jt / (I_p L)) kL``. The beam is made Euler-Bernoulli by
rigid shear and extension and zero rotary inertia of the section in bending.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from flexwing_ros.core.beam import BeamSections, PointMass, StrainBeam, modal_analysis, modal_damping_matrix

L, EI, M_LEN = 0.9, 2.07, 0.41  # steel-ruler-like: m, N m^2, kg/m
GJ, IP = 3.2, 4.0e-4  # N m^2, kg m (torsional inertia per length)


def eb_frequencies(n: int, Mt: float = 0.0, Jt: float = 0.0) -> np.ndarray:
    """First n flap frequencies (Hz) of the Euler-Bernoulli cantilever with tip mass and inertia."""

    def det(bL: float) -> float:
        b = bL / L
        c, s, ch, sh = np.cos(bL), np.sin(bL), np.cosh(bL), np.sinh(bL)
        lam = b**4 / M_LEN  # w^2 / EI
        u1, u2 = c - ch, s - sh
        d1u1, d1u2 = b * (-s - sh), b * (c - ch)
        d2u1, d2u2 = b**2 * (-c - ch), b**2 * (-s - sh)
        d3u1, d3u2 = b**3 * (s - sh), b**3 * (-c - ch)
        m = np.array([[d2u1 - Jt * lam * d1u1, d2u2 - Jt * lam * d1u2],
                      [d3u1 + Mt * lam * u1, d3u2 + Mt * lam * u2]])
        return float(np.linalg.det(m)) / ch**2  # scaled: cosh^2 growth removed

    grid = np.linspace(0.05, 4 * n + 4, 40000)
    vals = np.array([det(x) for x in grid])
    roots = [brentq(det, grid[i], grid[i + 1], xtol=1e-14) for i in np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0]]
    bL = np.array(roots[:n])
    return (bL / L) ** 2 * np.sqrt(EI / M_LEN) / (2 * np.pi)


def torsion_frequencies(n: int, Jt: float = 0.0) -> np.ndarray:
    """First n torsion frequencies (Hz) of the uniform shaft with a tip disc of inertia Jt."""
    r = Jt / (IP * L)
    roots = [brentq(lambda x: np.cos(x) - r * x * np.sin(x), (j - 1) * np.pi + 1e-12, (j - 0.5) * np.pi + 1e-9)
             for j in range(1, n + 1)]
    return np.array(roots) / L * np.sqrt(GJ / IP) / (2 * np.pi)


def beam(n: int, Mt: float = 0.0, Jt: float = 0.0, Jx: float = 0.0) -> StrainBeam:
    pms = (PointMass(L, Mt, inertia=np.diag([Jx, Jt, 0.0])),) if (Mt or Jt or Jx) else ()
    return StrainBeam(BeamSections.uniform(
        L, n, EA=None, GA2=None, GA3=None, GJ=GJ, EI2=EI, EI3=400 * EI, mass=M_LEN,
        inertia=(IP, 0.0, 0.0), point_masses=pms,
    ))


def model_frequencies(b: StrainBeam, kind: str, count: int) -> np.ndarray:
    res = modal_analysis(b, n_modes=min(b.n_dof, 4 * count + 4))
    f = res.frequencies_hz[[k == kind for k in res.kinds]]
    assert f.size >= count, res.kinds
    return f[:count]


@pytest.mark.parametrize(("Mt", "Jt"), [(0.0, 0.0), (0.062, 0.0), (0.062, 2.1e-4), (0.0, 2.1e-4)])
def test_flap_frequencies_converge_to_euler_bernoulli(Mt: float, Jt: float) -> None:
    """First three flap frequencies, with the tip bar's mass (62 g) and a rotary inertia."""
    exact = eb_frequencies(3, Mt, Jt)
    err = {n: model_frequencies(beam(n, Mt, Jt), "flap", 3) / exact - 1 for n in (16, 32)}
    # Constant-strain elements with consistent mass converge at second order: the relative
    # errors fall by 4 when N doubles ([3.3, 4.7] allows the higher-order remainder of mode 3).
    ratio = err[16] / err[32]
    assert np.all((ratio > 3.3) & (ratio < 4.7)), (ratio, err)
    # Level at N = 32: 1.9e-4, 1.3e-3, 3.2e-3 measured without tip mass, i.e. about
    # 0.055 (beta_k L / N)^2 with the clamped-free wavenumbers beta_k L = 1.875, 4.694, 7.855; the
    # bound 0.08 (beta_k L / N)^2 guards that constant against regressions.
    bL = np.array([1.8751, 4.6941, 7.8548])
    assert np.all(np.abs(err[32]) < 0.08 * (bL / 32) ** 2), err


@pytest.mark.parametrize("Jx", [0.0, 1.0e-4])
def test_torsion_frequencies_with_tip_inertia(Jx: float) -> None:
    exact = torsion_frequencies(2, Jx)
    err = {n: model_frequencies(beam(n, Jx=Jx), "torsion", 2) / exact - 1 for n in (16, 32)}
    ratio = err[16] / err[32]
    # Twist is piecewise linear with consistent inertia: second order, error ratio 4.
    assert np.all((ratio > 3.5) & (ratio < 4.5)), (ratio, err)
    assert np.all(np.abs(err[32]) < 2e-3), err


def test_convergence_rate_of_first_flap_frequency() -> None:
    """Observed order p = log2(e(N) / e(2N)) of the first flap frequency over N = 8, 16, 32, 64."""
    exact = eb_frequencies(1)[0]
    e = np.array([model_frequencies(beam(n), "flap", 1)[0] / exact - 1 for n in (8, 16, 32, 64)])
    p = np.log2(e[:-1] / e[1:])
    # Second order, within 0.05 of 2 once N >= 16 (the O(h^4) remainder at N = 8 is visible).
    assert np.all(np.abs(p[1:] - 2.0) < 0.05), p
    assert np.all(e > 0)  # consistent mass: the discrete model is stiffer, frequencies above exact


def test_mode_labels_and_chordwise_modes() -> None:
    """Chordwise bending is EB too (EI3 = 400 EI2): its first frequency is 20 times the flap one."""
    b = beam(24)
    res = modal_analysis(b, n_modes=12)
    assert set(res.kinds) <= {"flap", "chord", "torsion", "axial"}
    f_flap = res.frequencies_hz[res.kinds.index("flap")]
    f_chord = res.frequencies_hz[res.kinds.index("chord")]
    # Same mass, EI ratio 400: frequencies in the ratio sqrt(400) = 20 (same discretization error);
    # the low modes are exact to a few eps (measured 4e-16 relative), 1e-12 allows the 400 between
    # the two eigenvalues.
    assert f_chord / f_flap == pytest.approx(20.0, rel=1e-12)
    assert np.all(np.diff(res.frequencies_hz) >= 0)
    # Mode shapes are mass-normalized.
    M = b.mass_matrix(np.zeros(b.n_dof))
    np.testing.assert_allclose(res.shapes @ M @ res.shapes.T, np.eye(12), atol=1e-9)


def test_first_flap_frequency_keeps_second_order_on_fine_beams() -> None:
    """With the 62 g tip mass, N = 64, 128, 256: the error still falls by 4 per doubling.

    At N = 256 the discretization error is 2.4e-6. A solver whose low eigenvalues carry a
    relative error of eps times the pencil's eigenvalue spread (3e13 here) hides it: the ratio
    then wanders or changes sign, and it does so differently on each BLAS kernel.
    """
    exact = eb_frequencies(1, 0.062)[0]
    e = {n: model_frequencies(beam(n, 0.062), "flap", 1)[0] / exact - 1 for n in (64, 128, 256)}
    ratio = np.array([e[64] / e[128], e[128] / e[256]])
    # Second order: 4 per doubling; +-0.5 leaves room for the O(h^4) remainder (measured 4.00)
    # but not for solver noise of even a tenth of the N = 256 error.
    assert np.all(np.abs(ratio - 4.0) < 0.5), (ratio, e)
    assert all(v > 0 for v in e.values()), e  # consistent mass: the discrete model is stiffer


def test_modal_damping_ratios_on_a_fine_beam() -> None:
    """N = 256: Phi^T C Phi = diag(2 zeta omega) for the low modes, uniform and per-mode ratios."""
    b = beam(256, 0.062)
    res = modal_analysis(b, n_modes=10)
    w = 2 * np.pi * res.frequencies_hz
    for ratio, zeta in ((0.02, np.full(10, 0.02)), ([0.01, 0.02, 0.03], np.r_[0.01, 0.02, 0.03, np.zeros(7)])):
        C = modal_damping_matrix(b, ratio)
        D = res.shapes @ C @ res.shapes.T
        scale = 2 * 0.02 * np.sqrt(np.outer(w, w))  # the damping of a 2 % mode pair
        # Rounding only (3e-15 measured): the bound is eps times the squared frequency spread of
        # the ten modes (1.1e4) and the length of the sums; a solver that factorizes the mass
        # matrix is off by 1e-4 here.
        np.testing.assert_allclose(np.diag(D) / (2 * w), zeta, rtol=0, atol=1e-10 * 0.02)
        np.testing.assert_array_less(np.abs(D - np.diag(np.diag(D))) / scale, 1e-10)
