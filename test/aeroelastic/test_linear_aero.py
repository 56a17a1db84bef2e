"""Frequency-domain vortex lattice and strip theory: kernels, linearized geometry, Theodorsen limit."""

from __future__ import annotations

import numpy as np
import pytest

from flexwing_ros.core.aeroelastic.linear_aero import (
    FrequencyVortexLattice,
    LatticeSettings,
    StationModes,
    StripTheory,
    theodorsen,
)
from flexwing_ros.core.aero.biot_savart import segment_influence
from flexwing_ros.core.beam.so3 import expm


def rigid_stations(span: float, K: int) -> StationModes:
    """A straight wing along X with two rigid modes: plunge (+Z) and nose-up pitch (about -X)."""
    x = np.linspace(0.0, span, K)
    pos = np.stack([x, np.zeros(K), np.zeros(K)], axis=1)
    rot = np.broadcast_to(np.eye(3), (K, 3, 3)).copy()
    disp = np.zeros((2, K, 3))
    rv = np.zeros((2, K, 3))
    disp[0, :, 2] = 1.0
    rv[1, :, 0] = -1.0
    return StationModes(pos, rot, disp, rv)


def test_segment_kernel_matches_infinite_line():
    # A segment 2e4 long seen from 1 m off its middle is an infinite line to 1e-8: v = 1/(2 pi d).
    a = np.array([[-1e4, 0.0, 0.0]])
    b = np.array([[1e4, 0.0, 0.0]])
    p = np.array([[0.0, 0.0, 1.0]])
    v = segment_influence(p, a, b, 1e-9)[0, 0]
    assert v == pytest.approx([0.0, -1.0 / (2 * np.pi), 0.0], abs=1e-9)


def test_theodorsen_known_values():
    # Tabulated C(k) (Bisplinghoff, Ashley & Halfman, Table 5-1), 4 digits.
    C = theodorsen(np.array([0.1, 1.0]))
    assert C[0] == pytest.approx(0.8319 - 0.1723j, abs=1e-4)
    assert C[1] == pytest.approx(0.5394 - 0.1003j, abs=1e-4)


def _root_strip_lift(M: int, k: float) -> complex:
    """Sectional lift of plunge at the root of a mirrored AR-200 wing over Theodorsen's."""
    st = rigid_stations(100.0, 11)
    vlm = FrequencyVortexLattice(st, 1.0, 0.25, LatticeSettings(chordwise_panels=M, wake_length_chords=40))
    f_seg, f_aft, f_front = vlm.panel_forces(1j * k)
    f = f_seg + f_aft + f_front
    lift = f[0].reshape(M, -1, 3)[:, 0, 2].sum() / 10.0
    b, rho = 0.5, 2.0
    s = 1j * k / b
    theo = -np.pi * rho * b**2 * s * s - 2 * np.pi * rho * b * theodorsen(np.array(k)) * s  # h = +1 up
    return complex(lift / theo)


@pytest.mark.parametrize("k", [0.2, 1.0])
def test_vlm_converges_to_theodorsen_first_order(k):
    # The root strip of a mirrored wing of aspect ratio 200 is two-dimensional to ~1 % (lifting-line
    # correction ~2/AR at low k; the observed ratio does not move with the span, checked 20-400).
    # The ring lattice is first-order in the chordwise panel size: from M = 8 to 16 (the asymptotic
    # range) the error must halve (ratio 1.6 to 2.6); from 4 to 8 it must at least halve (the
    # higher-order terms at M = 4 add to the first-order one: measured 2.62 at k = 0.2, 1.86 at k = 1).
    err = [abs(_root_strip_lift(M, k) - 1.0) for M in (4, 8, 16)]
    assert err[0] / err[1] > 1.6 and 1.6 < err[1] / err[2] < 2.6
    # At M = 16 the error is 0.46 % at k = 0.2 and 1.6 % at k = 1, with the unsteady pressure
    # acting where the time-domain UVLM puts it (1/8 and 5/8 of each panel); bounds 1 and 2 %.
    assert err[2] < (0.01 if k < 0.5 else 0.02)


def test_steady_lift_matches_strip_theory_at_large_aspect_ratio():
    # k = 0: lift per unit pitch of the whole AR-200 wing over the 2-D value 2 pi: the lifting-line
    # reduction for this planform is 1/(1 + 2/AR)-like, 0.98 here; 0.975..0.99 brackets it.
    st = rigid_stations(100.0, 21)
    vlm = FrequencyVortexLattice(st, 1.0, 0.25, LatticeSettings(chordwise_panels=4, wake_length_chords=40))
    ratio = vlm.gaf(0.0)[0, 1].real / StripTheory(st, 1.0, 0.25).gaf(0.0)[0, 1].real
    assert 0.975 < ratio < 0.99


def _bent_twisted_stations(eps: float) -> tuple[StationModes, StationModes]:
    """A wing with a prescribed bending-torsion mode, and the same wing displaced by eps * mode."""
    K = 7
    x = np.linspace(0.0, 3.0, K)
    pos = np.stack([x, 0.02 * x, 0.1 * x**2], axis=1)
    phi0 = np.stack([0.05 * x, 0.02 * x, -0.03 * x], axis=1)
    rot = expm(phi0)
    disp = np.stack([0.01 * x, 0.03 * x, 0.2 * x**2], axis=1)[None]
    rv = np.stack([-0.3 * x, 0.1 * x, 0.05 * x], axis=1)[None]
    base = StationModes(pos, rot, disp, rv)
    moved = StationModes(pos + eps * disp[0], np.einsum("kij,kjl->kil", expm(eps * rv[0]), rot), disp, rv)
    return base, moved


def test_linearized_normals_and_points_match_finite_differences():
    # d(normal)/d(mode) and d(collocation)/d(mode) against central differences of the geometry.
    # h = 1e-5: truncation ~h^2 = 1e-10, round-off ~1e-16/h = 1e-11, so 1e-8 is a safe bound.
    h = 1e-5
    base, plus = _bent_twisted_stations(h)
    _, minus = _bent_twisted_stations(-h)
    s = LatticeSettings(chordwise_panels=3, wake_length_chords=1.0, mirror_root=False)
    lat = [FrequencyVortexLattice(st, 0.4, 0.3, s) for st in (base, plus, minus)]
    dn_fd = (lat[1].normals - lat[2].normals) / (2 * h)
    dc_fd = (lat[1].collocation - lat[2].collocation) / (2 * h)
    np.testing.assert_allclose(lat[0]._dn[0], dn_fd, atol=1e-8)
    np.testing.assert_allclose(lat[0]._dcol[0], dc_fd, atol=1e-8)


def test_strip_theory_single_strip_is_theodorsen():
    # One strip of unit width, pure plunge: Q00 = (lift) * h with Theodorsen's lift at q_inf = 1.
    st = rigid_stations(1.0, 2)
    k, b = 0.3, 0.5
    Q = StripTheory(st, 1.0, 0.5).gaf(1j * k)
    s = 1j * k / b
    lift = -np.pi * 2 * b**2 * s * s - 2 * np.pi * 2 * b * theodorsen(np.array(k)) * s
    assert Q[0, 0] == pytest.approx(lift, rel=1e-12)
