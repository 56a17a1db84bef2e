"""p-k method: exact limits, interpolation, and the flutter root solving the flutter equation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flexwing_ros.analysis.linear_flutter import setup_linear_flutter
from flexwing_ros.config import load_config
from flexwing_ros.core.aeroelastic.linear import TabulatedGaf, linear_flutter, pk_root

CONFIG = Path(__file__).resolve().parents[2] / "config"


@pytest.fixture(scope="module")
def hale_strip():
    return setup_linear_flutter(load_config(CONFIG / "hale_patil.yaml"), n_modes=5, aero_model="strip")


def test_vanishing_air_gives_the_structural_roots(hale_strip):
    # With density -> 0 the p-k roots are the natural modes with the modal damping: for
    # C = 2 zeta omega, s = omega (-zeta + i sqrt(1 - zeta^2)), so g = -2 zeta / sqrt(1 - zeta^2)
    # (negative: damped).
    import dataclasses

    m = hale_strip.model
    zeta = 0.02
    w = 2 * np.pi * m.frequencies_hz
    model = dataclasses.replace(m, mass=np.eye(5), stiffness=np.diag(w**2), damping=np.diag(2 * zeta * w))
    tab = TabulatedGaf(hale_strip.aero, np.geomspace(1e-3, 5.0, 30))
    for j in range(5):
        r = pk_root(model, tab, 20.0, 1e-14, 1j * w[j], np.eye(5)[j])
        assert r.frequency_hz * 2 * np.pi == pytest.approx(w[j] * np.sqrt(1 - zeta**2), rel=1e-9)
        assert r.g == pytest.approx(-2 * zeta / np.sqrt(1 - zeta**2), rel=1e-6)


def test_tabulated_gaf_interpolates_the_direct_values(hale_strip):
    # Cubic splines on 40 log-spaced k: between nodes the error is ~(dk)^4 Q''''; 1e-4 relative
    # to the largest entry bounds it for the smooth Theodorsen function on this grid.
    k = np.geomspace(0.01, 3.0, 40)
    tab = TabulatedGaf(hale_strip.aero, k)
    for kk in np.sqrt(k[:-1] * k[1:])[::5]:
        direct = hale_strip.aero.gaf(1j * kk)
        assert np.abs(tab.gaf(1j * kk) - direct).max() < 1e-4 * np.abs(direct).max()


def test_flutter_root_solves_the_flutter_equation(hale_strip):
    # At the flutter point the motion is harmonic, so det[-w^2 M + i w C + K - q Q(i k)] = 0 with
    # Q computed DIRECTLY (no table): the smallest singular value relative to the largest is the
    # residual of the p-k iteration and the table (both ~1e-6 or better here).
    res = linear_flutter(hale_strip.model, hale_strip.aero, np.linspace(20, 45, 26), 0.0889)
    fl = res.flutter
    assert fl is not None
    w = 2 * np.pi * fl.frequency_hz
    q = 0.5 * 0.0889 * fl.speed**2
    m = hale_strip.model
    D = -w**2 * m.mass + 1j * w * m.damping + m.stiffness - q * hale_strip.aero.gaf(1j * w * 0.5 / fl.speed)
    sv = np.linalg.svd(D, compute_uv=False)
    assert sv[-1] / sv[0] < 1e-4
    # And the damping changes sign there: the branch's g at the sweep speeds brackets it.
    br = res.branches[fl.branch]
    i = np.searchsorted(br.speed, fl.speed)
    assert br.damping[i - 1] < 0 < br.damping[i]


def test_branches_keep_their_identity_where_frequencies_cross(hale_strip):
    # HALE: torsion (31.06 rad/s) and in-plane bending (31.70 rad/s) start 2 % apart; strip theory
    # puts no load on in-plane motion, so the chord branch must stay exactly at its natural
    # frequency with g = 0 while the torsion branch falls towards flutter. Nearest-eigenvalue
    # tracking swapped them (both branches ended on the chord root); the MAC tracking must not.
    res = linear_flutter(hale_strip.model, hale_strip.aero, np.linspace(20, 45, 26), 0.0889)
    kinds = hale_strip.model.kinds
    chord = res.branches[kinds.index("chord")]
    torsion = res.branches[kinds.index("torsion")]
    w_chord = 2 * np.pi * hale_strip.model.frequencies_hz[kinds.index("chord")]
    np.testing.assert_allclose(2 * np.pi * chord.frequency_hz, w_chord, rtol=1e-9)
    assert np.abs(chord.damping).max() < 1e-9
    assert np.all(np.diff(torsion.frequency_hz) < 0)  # coalescing with bending: monotone down here
    assert res.flutter.branch == kinds.index("torsion")


def _meng_variant(GJ: float, tip_inertia: float):
    from dataclasses import replace

    from flexwing_ros.config import config_from_dict, to_dict

    data = to_dict(load_config(CONFIG / "meng2021.yaml"))
    data["wing"]["section"][0]["GJ"] = GJ
    data["wing"]["point_masses"][0]["inertia"][0] = tip_inertia
    return setup_linear_flutter(config_from_dict(data), n_modes=5)


@pytest.fixture(scope="module")
def meng_captured():
    """The Meng wing with GJ 4.0 N m^2 and a 1.5e-4 kg m^2 tip bar: the torsion branch falls
    through the third flap branch at 21 Hz near 21 m/s, where MAC tracking alone let both
    branches converge onto the flap root (the torsion root, and the flutter at about 36 m/s,
    were lost: "no flutter between 10 and 60 m/s")."""
    setup = _meng_variant(4.0, 1.5e-4)
    return setup, linear_flutter(setup.model, setup.aero, np.linspace(10.0, 60.0, 41), 1.225)


def test_no_two_branches_hold_one_root(meng_captured):
    _, res = meng_captured
    S = np.array([br.s for br in res.branches])  # (branches, speeds)
    for i in range(S.shape[1]):
        s = S[:, i]
        gaps = np.abs(s[:, None] - s[None, :]) / np.maximum(np.abs(s[:, None]), 1.0)
        np.fill_diagonal(gaps, np.inf)
        # distinct roots of a 10x10 eigenproblem stay far apart; one root held twice differs
        # only by the p-k iteration's tolerance (1e-7 on k)
        assert gaps.min() > 1e-4, f"two branches on one root at {res.branches[0].speed[i]:.1f} m/s"


def test_the_torsion_branch_passes_the_flap_branch_and_flutters_between_its_neighbours(meng_captured):
    """Flutter on the torsion branch, with a speed and frequency between those of the tip bars
    either side (1e-4 and 2.07e-4 kg m^2 at the same GJ): more inertia, lower torsion mode, so
    both fall monotonically with it."""
    setup, res = meng_captured
    assert res.flutter is not None and setup.model.kinds[res.flutter.branch] == "torsion"
    speeds = np.linspace(10.0, 60.0, 41)
    around = []
    for inertia in (1.0e-4, 2.07e-4):
        other = _meng_variant(4.0, inertia)
        around.append(linear_flutter(other.model, other.aero, speeds, 1.225).flutter)
    assert around[1].speed < res.flutter.speed < around[0].speed
    assert around[1].frequency_hz < res.flutter.frequency_hz < around[0].frequency_hz


def test_a_root_to_avoid_is_left_to_its_branch(hale_strip):
    """pk_root with ``avoid``: from the same start it converges onto another root than the one
    it is told another branch holds."""
    m = hale_strip.model
    w = 2 * np.pi * m.frequencies_hz
    j = m.kinds.index("torsion")
    shape = np.eye(m.n_modes, dtype=complex)[j]
    tab = TabulatedGaf(hale_strip.aero, np.geomspace(1e-3, 2.0, 40))
    free = pk_root(m, tab, 30.0, 0.0889, 1j * w[j], shape)
    other = pk_root(m, tab, 30.0, 0.0889, 1j * w[j], shape, avoid=(free.s,))
    assert abs(other.s - free.s) > 1e-3 * abs(free.s)
