"""The wing and the time-domain reference shared by the lattice-against-UVLM tests: a mirrored
rectangular wing of aspect ratio 8 in harmonic motion, run through the core's UVLM."""

from __future__ import annotations

import numpy as np

from flexwing_ros.core.aeroelastic.linear_aero import StationModes

SPAN, CHORD, N = 4.0, 1.0, 8  # a mirrored rectangular wing of aspect ratio 8

#: the axis of each rigid motion: surge along the stream (+Y), plunge (+Z)
AXES = {"surge": 1, "plunge": 2}


def time_domain_harmonic_force(M: int, k: float, motion: str, alpha: float = 0.0) -> np.ndarray:
    """Complex force (3,) per unit amplitude from the core's UVLM: the wing at mean incidence
    ``alpha`` in rigid harmonic ``motion`` (surge or plunge) at reduced frequency ``k``, with
    ``M`` chordwise panels and dt = one panel / V, fitted over the last two of eight periods (the
    start transient has decayed by then) with the mean force as a third unknown."""
    from flexwing_ros.core.aero import UnsteadyVLM, UVLMConfig, rectangular_grid

    axis = AXES[motion]
    V, b = 1.0, 0.5 * CHORD
    w, dt, x0 = k * V / b, CHORD / M / V, 1e-3
    g0 = rectangular_grid(SPAN, CHORD, M, N, elastic_axis=0.25, alpha=alpha)
    solver = UnsteadyVLM(UVLMConfig(density=2.0, mirror_root=True, core_radius=0.0, wake_length_chords=20))
    state = solver.initialize(g0, np.array([0.0, V, 0.0]), dt=dt, steady=True)
    n = int(8 * 2 * np.pi / w / dt)
    t = dt * np.arange(1, n + 1)
    force = np.empty((n, 3))
    for i, tn in enumerate(t):
        g = g0.copy()
        g[..., axis] += x0 * np.sin(w * tn)
        gv = np.zeros_like(g)
        gv[..., axis] = x0 * w * np.cos(w * tn)
        step = solver.step(state, g, grid_velocity=gv, dt=dt)
        state = step.state
        force[i] = step.result.force
    last = t > t[-1] - 4 * np.pi / w
    A = np.stack([np.sin(w * t[last]), np.cos(w * t[last]), np.ones(last.sum())], axis=1)
    a, c, _ = np.linalg.lstsq(A, force[last], rcond=None)[0]
    return (a + 1j * c) / x0


def surge_stations(alpha: float) -> StationModes:
    """The wing's stations at nose-up incidence ``alpha`` with one mode: rigid surge along +Y."""
    K = N + 1
    pos = np.stack([np.linspace(0.0, SPAN, K), np.zeros(K), np.zeros(K)], axis=1)
    c, s = np.cos(alpha), np.sin(alpha)
    rot = np.broadcast_to(np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]]), (K, 3, 3)).copy()
    d = np.zeros((1, K, 3))
    d[0, :, 1] = 1.0
    return StationModes(pos, rot, d, np.zeros((1, K, 3)))
