"""The lattice's time-domain force law (force_law="eq55"): steady loads, their derivative, surge."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from flexwing_ros.analysis import linear_flutter as lf
from flexwing_ros.assembly import beam_from_config
from flexwing_ros.config import load_config
from flexwing_ros.core.aeroelastic.linear import modal_model
from flexwing_ros.core.aeroelastic.linear_aero import FrequencyVortexLattice, LatticeSettings
from flexwing_ros.core.beam import BeamLoads, solve_static

from uvlm_harmonic import CHORD, surge_stations, time_domain_harmonic_force

CONFIG = Path(__file__).resolve().parents[2] / "config"


@pytest.fixture(scope="module")
def bent():
    """The meng2021 wing at 18 m/s, 3 deg, gravity off, after one static step under the lattice's
    steady loads of the straight wing: bent by ~21 % of the span (as test_linear_steady_terms)."""
    cfg = load_config(CONFIG / "meng2021.yaml")
    cfg = dataclasses.replace(cfg, wing=dataclasses.replace(cfg.wing, gravity=[0.0, 0.0, 0.0]))
    speed = 18.0
    beam = beam_from_config(cfg)
    F, Mo = lf.steady_nodal_loads(cfg, beam, np.zeros(beam.n_dof), speed)
    q0 = solve_static(beam, BeamLoads(nodal_forces=F, nodal_moments=Mo), steps=1).q
    assert beam.kinematics(q0).positions[-1][2] > 0.15 * cfg.wing.span  # loaded and deformed
    F, Mo = lf.steady_nodal_loads(cfg, beam, q0, speed)
    C = beam.kinematics(q0).rotations
    follower = BeamLoads(follower_forces=np.einsum("kji,kj->ki", C, F), follower_moments=np.einsum("kji,kj->ki", C, Mo))
    s_st = lf.station_arc_lengths(cfg)
    model = modal_model(beam, 5, s_st, q0, follower)
    return cfg, beam, q0, s_st, model, speed


def test_eq55_needs_the_steady_terms_and_is_off_by_default(bent):
    cfg, _, _, _, model, _ = bent
    with pytest.raises(ValueError, match="steady_terms"):
        lf._lattice(cfg, model.stations, steady_terms=False, force_law="eq55")
    with pytest.raises(ValueError, match="force_law"):
        lf._lattice(cfg, model.stations, steady_terms=True, force_law="bernoulli")
    on = lf._lattice(cfg, model.stations, steady_terms=True)
    assert on.force_law == "free_stream" and not hasattr(on, "_vtrail")
    assert np.all(on.chordwise_forces(0.3j) == 0.0)


def test_eq55_steady_loads_are_the_time_domain_solvers(bent):
    # The core's SteadyVLM on the lattice's own grid, with the same vortex cut-off and a steady wake
    # closed at the lattice's frozen-wake length (whose rings, all at the trailing-edge strength in
    # the steady limit, are one ring of that length): the same rings, the same trailing vortex
    # system, the same Eq. 55 loads by an independent implementation. The two differ by round-off
    # only: the same 64 x 64 system (condition number ~1e2) solved by two LU factorizations and
    # velocities summed in another order, ~1e-14; bound 1e-11. Panel forces and couples are built
    # from the lattice's segment forces with the solver's split of each chordwise segment's force
    # between its two strips (half each, the whole at the root and tip).
    from flexwing_ros.core.aero import SteadyVLM, UVLMConfig
    from flexwing_ros.core.aeroelastic.mapping import StripTransfer, transfer_loads

    cfg, beam, q0, s_st, model, speed = bent
    rho = cfg.aero.density
    vlm = lf._lattice(cfg, model.stations, steady_terms=True, force_law="eq55")
    M, S = vlm.n_chord, vlm.n_span
    f_lead, p_lead, f_chord, p_chord = vlm.eq55_steady_forces(speed, rho)
    share = np.full((M, S + 1), 0.5)
    share[:, 0] = share[:, -1] = 1.0
    left, right = share[:, :-1, None] * f_chord[:, :-1], share[:, 1:, None] * f_chord[:, 1:]
    forces = f_lead + left + right
    couples = np.cross(p_chord[:, :-1] - p_lead, left) + np.cross(p_chord[:, 1:] - p_lead, right)
    config = UVLMConfig(density=rho, core_radius=vlm.settings.cutoff, reference_chord=vlm.chord, steady_wake="finite",
                        wake_length_chords=vlm._quarter[-1] / vlm.chord, mirror_root=cfg.aero.mirror_root)
    ref = SteadyVLM(config).solve(vlm.lattice.grid, speed * vlm.e_v)
    assert np.allclose(ref.panel_points, p_lead, rtol=0.0, atol=1e-14)
    scale = np.abs(ref.panel_forces).max()
    assert np.abs(forces - ref.panel_forces).max() / scale < 1e-11  # measured 1.2e-15
    assert np.abs(couples - ref.panel_moments).max() / np.abs(ref.panel_moments).max() < 1e-11  # measured 1.9e-15

    # The generalized forces on the modes of the nodal loads the structure would see (Eqs. 57-58).
    nodes = beam.kinematics(q0).positions
    transfer = StripTransfer.build(s_st, beam.sections.node_arc_lengths)
    st = model.stations

    def generalized(*loads: np.ndarray) -> np.ndarray:
        Fn, Mn = transfer_loads(*loads[:2], nodes, transfer, *loads[2:])
        return np.einsum("iks,ks->i", st.displacements, Fn) + np.einsum("iks,ks->i", st.rotation_vectors, Mn)

    g_ref = generalized(ref.panel_forces, ref.panel_points, ref.panel_moments)
    g_eq55 = generalized(forces, p_lead, couples)
    assert np.abs(g_eq55 - g_ref).max() / np.abs(g_ref).max() < 1e-11  # measured 3.5e-16
    # The default law (free stream, spanwise segments only) is 1.2 % off in the generalized forces
    # (1.9 % of the largest panel force): the induced velocities' share of the steady loads.
    f_free, p_free = vlm.steady_segment_forces(speed, rho)
    g_free = generalized(f_free, p_free)
    assert np.abs(g_free - g_ref).max() / np.abs(g_ref).max() > 5e-3


def test_eq55_quasi_steady_gaf_is_the_derivative_of_its_steady_loads(bent):
    # q Q(0) with the time-domain law against central differences, along each mode, of the
    # generalized steady forces (fixed reference shapes: the leading segments' and the chordwise
    # segments' midpoints' modal displacements) of the lattice rebuilt on the wing at q0 +- eps phi_j
    # with the same law, as test_linear_steady_terms does for the free-stream law.
    cfg, beam, q0, s_st, model, speed = bent
    rho = cfg.aero.density
    q_inf = 0.5 * rho * speed**2
    Phi = model.shapes.T
    vlm = lf._lattice(cfg, model.stations, steady_terms=True, force_law="eq55")

    def generalized(q: np.ndarray) -> np.ndarray:
        f, _, fc, _ = lf._steady_lattice(cfg, beam, q, s_st).eq55_steady_forces(speed, rho)
        return (np.einsum("ipk,pk->i", vlm._dseg, f.reshape(-1, 3))
                + np.einsum("ipk,pk->i", vlm._dchord, fc.reshape(-1, 3)))

    # The central difference's truncation error scales as eps^2: measured 5.3e-4, 4.8e-5, 5.3e-6,
    # 4.8e-7, 5.3e-8 of max|FD| at eps = 1e-3, 3e-4, 1e-4, 3e-5, 1e-5 (so the lattice's own
    # differences of the assembly, step 1e-4 chord, are below 5e-8); round-off ~1e-16 / 3e-5 ~ 3e-12.
    # At eps = 3e-5, bound 2.5e-6: five times the truncation there.
    eps = 3e-5
    fd = np.stack([(generalized(q0 + eps * Phi[:, j]) - generalized(q0 - eps * Phi[:, j])) / (2 * eps)
                   for j in range(model.n_modes)], axis=1)
    scale = np.abs(fd).max()
    assert np.abs(q_inf * vlm.gaf(0.0).real - fd).max() / scale < 2.5e-6
    # The free-stream law's Q(0) is the derivative of other steady loads: 3.2e-2 off this one.
    free = lf._lattice(cfg, model.stations, steady_terms=True)
    assert np.abs(q_inf * free.gaf(0.0).real - fd).max() / scale > 1e-2


@pytest.mark.parametrize("k", [0.2, 0.5])
def test_eq55_surge_forces_at_incidence_agree_with_the_time_domain_uvlm(k):
    # Harmonic surge of the wing at 5 deg. The streamwise force oscillates mostly by the steady
    # circulation's forces in the changing induced velocity and relative speed, which the
    # free-stream law cannot give (its Kutta-Joukowski force is normal to the stream): there it is
    # 78 % (k = 0.2) and 58 % (0.5) off the UVLM; with the time-domain law 0.28 % and 1.5 %. The two
    # models then differ in the time derivative: the UVLM's second-order backward difference of
    # e^(i omega t) is off by ~(omega dt)^2 / 3 (omega dt = 2 k / M: 0.33 % at k = 0.2, 2.1 % at 0.5),
    # so the bound is twice that. The lift stays within the free-stream law's 2 % (measured 0.06 %,
    # 0.64 %; 0.04 %, 0.54 % with the free-stream law).
    M, alpha = 4, np.radians(5.0)
    st = surge_stations(alpha)
    settings = LatticeSettings(chordwise_panels=M, wake_length_chords=20, wake_panels_per_chord=M, wake_growth=1.0)

    def force(law: str) -> np.ndarray:
        vlm = FrequencyVortexLattice(st, CHORD, 0.25, settings, steady_terms=True, force_law=law)
        return sum(f[0].sum(axis=0) for f in vlm.panel_forces(1j * k)) + vlm.chordwise_forces(1j * k)[0].sum(axis=0)

    ref = time_domain_harmonic_force(M, k, "surge", alpha)
    on, free = force("eq55"), force("free_stream")
    bdf2 = (2 * k / M) ** 2 / 3
    assert abs(on[1] - ref[1]) / abs(ref[1]) < 2 * bdf2
    assert abs(free[1] - ref[1]) / abs(ref[1]) > 0.3
    assert abs(on[2] - ref[2]) / abs(ref[2]) < 0.02
