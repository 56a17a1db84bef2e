"""The lattice's perturbation terms of the steady circulation about a loaded, deformed wing."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from flexwing_ros.analysis import linear_flutter as lf
from flexwing_ros.assembly import beam_from_config
from flexwing_ros.config import load_config
from flexwing_ros.core.aeroelastic.linear import modal_model
from flexwing_ros.core.beam import BeamLoads, solve_static

from uvlm_harmonic import CHORD, N, SPAN, surge_stations, time_domain_harmonic_force

CONFIG = Path(__file__).resolve().parents[2] / "config"


def test_linear_steady_terms_give_the_derivative_of_the_steady_loads():
    # The meng2021 wing at 18 m/s, 3 deg root incidence (gravity off): one static step under the
    # lattice's steady loads of the straight wing bends it by ~21 % of the span, a genuinely loaded,
    # deformed state (an equilibrium is not needed: Q(0) is a derivative at any state). Reference:
    # the generalized steady force on the modes (fixed reference shapes; the moving points of
    # action stay the structure's dead-load part) of a full steady solve of the lattice rebuilt on
    # the wing at q0 +- eps phi_j, by central differences.
    cfg = load_config(CONFIG / "meng2021.yaml")
    cfg = dataclasses.replace(cfg, wing=dataclasses.replace(cfg.wing, gravity=[0.0, 0.0, 0.0]))
    speed, rho = 18.0, cfg.aero.density
    q_inf = 0.5 * rho * speed**2
    beam = beam_from_config(cfg)
    F, Mo = lf.steady_nodal_loads(cfg, beam, np.zeros(beam.n_dof), speed)
    q0 = solve_static(beam, BeamLoads(nodal_forces=F, nodal_moments=Mo), steps=1).q
    tip = beam.kinematics(q0).positions[-1]
    assert tip[2] > 0.15 * cfg.wing.span  # loaded and deformed
    F, Mo = lf.steady_nodal_loads(cfg, beam, q0, speed)
    C = beam.kinematics(q0).rotations
    follower = BeamLoads(follower_forces=np.einsum("kji,kj->ki", C, F), follower_moments=np.einsum("kji,kj->ki", C, Mo))
    s_st = lf.station_arc_lengths(cfg)
    model = modal_model(beam, 5, s_st, q0, follower)
    Phi = model.shapes.T
    on = lf._lattice(cfg, model.stations, steady_terms=True)
    off = lf._lattice(cfg, model.stations)

    def generalized(q: np.ndarray) -> np.ndarray:
        f, _ = lf._steady_lattice(cfg, beam, q, s_st).steady_segment_forces(speed, rho)
        return np.einsum("ipk,pk->i", off._dseg, f.reshape(-1, 3))

    # eps = 1e-4 moves the stations by <= 2.3e-4 m (2e-3 chord); the central difference's truncation
    # error scales as eps^2: measured 2.0e-4, 1.8e-5, 2.0e-6, 1.8e-7 of max|FD| at eps = 1e-3, 3e-4,
    # 1e-4, 3e-5 (so the lattice's own differences of the influence assembly, step 1e-4 chord, are
    # below 2e-7); round-off ~1e-16 / 1e-4 ~ 1e-12. Bound 1e-5: five times the truncation at 1e-4.
    eps = 1e-4
    fd = np.stack([(generalized(q0 + eps * Phi[:, j]) - generalized(q0 - eps * Phi[:, j])) / (2 * eps)
                   for j in range(model.n_modes)], axis=1)
    scale = np.abs(fd).max()
    # With the terms on, the steady loads are dead loads in the tangent: the structure adds nothing
    # from their turning, the aerodynamic Q(0) is the whole change.
    err_on = np.abs(q_inf * on.gaf(0.0).real - fd).max() / scale
    assert err_on < 1e-5
    # Without them (today's default), the turning of the steady loads is the structure's, as
    # follower loads: the follower minus the dead-load Jacobian of the same loads, on the modes.
    dead = lf.dead_loads(beam, q0, follower)
    turning = Phi.T @ (beam.load_jacobian(q0, follower) - beam.load_jacobian(q0, dead)) @ Phi
    err_off = np.abs(q_inf * off.gaf(0.0).real + turning - fd).max() / scale
    assert err_off > 1e-2  # measured 6.5e-2: the follower turning of a free-stream KJ force is spurious
    # The default is unchanged: without the flag no steady term is present.
    assert not off.steady_terms and not hasattr(off, "_rhs_steady")


@pytest.mark.parametrize("k", [0.2, 0.5])
def test_linear_surge_lift_at_incidence_agrees_with_the_time_domain_uvlm(k):
    # Harmonic surge (motion along the stream) of a wing at 5 deg: the lift oscillates mostly by
    # the steady circulation seeing the changed relative speed, rho Gamma0 (-s r' x l), a term that
    # multiplies the steady circulation (the perturbation circulation alone, driven by s r'.n ~
    # s sin(alpha), gives about half). Same lattice, wake rings and pressure points as the core's
    # UVLM, so they differ in the time derivative only, as for harmonic plunge at M = 4 (1.3 % there,
    # bound 2 %). Measured with the terms: 0.04 % (k = 0.2), 0.54 % (0.5); without: 54 %, 57 %.
    from flexwing_ros.core.aeroelastic.linear_aero import FrequencyVortexLattice, LatticeSettings

    M, alpha = 4, np.radians(5.0)
    st = surge_stations(alpha)
    settings = LatticeSettings(chordwise_panels=M, wake_length_chords=20, wake_panels_per_chord=M, wake_growth=1.0)

    def lift(on: bool) -> complex:
        vlm = FrequencyVortexLattice(st, CHORD, 0.25, settings, steady_terms=on)
        assert np.allclose(vlm.lattice.grid, rectangular_grid_like(M, alpha))
        return complex(sum(f[0, :, 2].sum() for f in vlm.panel_forces(1j * k)))

    ref = complex(time_domain_harmonic_force(M, k, "surge", alpha)[2])
    assert abs(lift(True) - ref) / abs(ref) < 0.02
    assert abs(lift(False) - ref) / abs(ref) > 0.3


def rectangular_grid_like(M: int, alpha: float) -> np.ndarray:
    """The core's grid of the same wing (the two lattices must be the same surface)."""
    from flexwing_ros.core.aero import rectangular_grid

    return rectangular_grid(SPAN, CHORD, M, N, elastic_axis=0.25, alpha=alpha)
