"""The frequency-domain lattice against the project's UVLM (core/aero), an independent implementation."""

from __future__ import annotations

import numpy as np
import pytest

from flexwing_ros.core.aero import SteadyVLM, UnsteadyVLM, UVLMConfig, rectangular_grid
from flexwing_ros.core.aeroelastic.linear_aero import FrequencyVortexLattice, LatticeSettings, StationModes

from uvlm_harmonic import CHORD, N, SPAN, time_domain_harmonic_force


def _stations(mode: str) -> StationModes:
    K = N + 1
    x = np.linspace(0.0, SPAN, K)
    pos = np.stack([x, np.zeros(K), np.zeros(K)], axis=1)
    rot = np.broadcast_to(np.eye(3), (K, 3, 3)).copy()
    d = np.zeros((1, K, 3))
    r = np.zeros((1, K, 3))
    if mode == "plunge":
        d[0, :, 2] = 1.0
    else:
        r[0, :, 0] = -1.0  # nose-up pitch about the quarter chord
    return StationModes(pos, rot, d, r)


def _lift(vlm: FrequencyVortexLattice, p: complex) -> complex:
    f_seg, f_aft, f_front = vlm.panel_forces(p)
    return complex(f_seg[0, :, 2].sum() + f_aft[0, :, 2].sum() + f_front[0, :, 2].sum())


def test_steady_lift_slope_equals_the_core_steady_vlm():
    # Same rings and collocation points; the core's steady wake is infinite, ours 200 chords long
    # (its truncation costs ~2e-5 of the lift: 20 chords cost 1.8e-3). Agreement 1e-4.
    M, alpha = 4, 1e-4
    grid = rectangular_grid(SPAN, CHORD, M, N, elastic_axis=0.25, alpha=alpha)
    core = SteadyVLM(UVLMConfig(density=2.0, mirror_root=True, core_radius=0.0)).solve(grid, np.array([0.0, 1.0, 0.0]))
    ours = FrequencyVortexLattice(_stations("pitch"), CHORD, 0.25, LatticeSettings(chordwise_panels=M, wake_length_chords=200))
    assert _lift(ours, 0.0).real == pytest.approx(core.lift / alpha, rel=1e-4)


def _time_domain_plunge_lift(M: int, k: float) -> complex:
    """Complex lift per unit plunge amplitude from the core's UVLM (the last two of eight periods)."""
    return complex(time_domain_harmonic_force(M, k, "plunge")[2])


def test_harmonic_plunge_lift_converges_to_the_time_domain_uvlm():
    # k = 0.5. Our wake rings one bound panel long (= the core's V dt rows) and the unsteady
    # pressure acts where the core puts it (1/8 and 5/8 of each panel), so the two lattices differ
    # only in the time derivative (the core: 2nd-order differences of Gamma at dt = panel / V; ours:
    # exact i omega). Measured 1.31 % and 0.29 % of |L| at M = 4 and 8: the difference shrinks
    # faster than first order (ratio > 3) and is below 0.5 % at M = 8.
    k = 0.5
    diffs = []
    for M in (4, 8):
        ours = FrequencyVortexLattice(
            _stations("plunge"), CHORD, 0.25,
            LatticeSettings(chordwise_panels=M, wake_length_chords=20, wake_panels_per_chord=M, wake_growth=1.0),
        )
        L_f = _lift(ours, 1j * k)
        L_t = _time_domain_plunge_lift(M, k)
        diffs.append(abs(L_f - L_t) / abs(L_t))
    assert diffs[0] / diffs[1] > 3.0
    assert diffs[0] < 0.02 and diffs[1] < 0.005


def _time_domain_pitch(M: int, k: float, elastic_axis: float) -> tuple[complex, complex]:
    """Complex lift and pitching moment (about the pitch axis) per unit pitch amplitude from the
    core's UVLM: rigid harmonic pitch about the elastic axis, the last two of eight periods."""
    V, b = 1.0, 0.5 * CHORD
    w, dt, th0 = k * V / b, CHORD / M / V, 1e-3
    g0 = rectangular_grid(SPAN, CHORD, M, N, elastic_axis=elastic_axis)
    solver = UnsteadyVLM(UVLMConfig(density=2.0, mirror_root=True, core_radius=0.0, wake_length_chords=20))
    state = solver.initialize(g0, np.array([0.0, V, 0.0]), dt=dt, steady=True)
    n = int(8 * 2 * np.pi / w / dt)
    t = dt * np.arange(1, n + 1)
    lift, moment = np.empty(n), np.empty(n)
    y0 = g0[..., 1].copy()
    for i, tn in enumerate(t):
        th, thd = th0 * np.sin(w * tn), th0 * w * np.cos(w * tn)  # nose up: the leading edge (y < 0) rises
        g = g0.copy()
        g[..., 1], g[..., 2] = y0 * np.cos(th), -y0 * np.sin(th)
        gv = np.zeros_like(g)
        gv[..., 1], gv[..., 2] = -y0 * np.sin(th) * thd, -y0 * np.cos(th) * thd
        step = solver.step(state, g, grid_velocity=gv, dt=dt)
        state, res = step.state, step.result
        m = np.cross(res.panel_points, res.panel_forces).sum((0, 1)) + res.panel_moments.sum((0, 1))
        lift[i], moment[i] = res.force[2], -m[0]  # nose-up moment is about -X
    last = t > t[-1] - 4 * np.pi / w
    A = np.stack([np.sin(w * t[last]), np.cos(w * t[last])], axis=1)
    out = []
    for y in (lift, moment):
        a, c = np.linalg.lstsq(A, y[last], rcond=None)[0]
        out.append(complex(a + 1j * c) / th0)
    return out[0], out[1]


@pytest.mark.slow
@pytest.mark.parametrize("k", [0.1, 0.5])
def test_harmonic_pitch_moment_agrees_with_the_time_domain_uvlm(k):
    """The pitch damping decides flutter: the generalized force of pitch about mid-chord (as the
    meng2021 spar) must be the time-domain UVLM's. With the unsteady pressure at the collocation
    point instead of at 1/8 and 5/8 of each panel the moment was 2.7 % (k = 0.1) and 9.7 %
    (k = 0.5) off at M = 4; acting where the core puts it, the measured gap is below 0.5 %, the
    time discretization of dGamma/dt. Bound 1.5 %."""
    M, ea = 4, 0.5
    ours = FrequencyVortexLattice(
        _stations("pitch"), CHORD, ea,
        LatticeSettings(chordwise_panels=M, wake_length_chords=20, wake_panels_per_chord=M, wake_growth=1.0),
    )
    Q = complex(ours.gaf(1j * k)[0, 0])
    L_t, M_t = _time_domain_pitch(M, k, ea)
    assert abs(Q - M_t) / abs(M_t) < 0.015
    assert abs(_lift(ours, 1j * k) - L_t) / abs(L_t) < 0.015
