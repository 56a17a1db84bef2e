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

    from flexwing_ros.core.aero import rectangular_grid

    axis = AXES[motion]
    V, b = 1.0, 0.5 * CHORD
    w, dt, x0 = k * V / b, CHORD / M / V, 1e-3
    g0 = rectangular_grid(SPAN, CHORD, M, N, elastic_axis=0.25, alpha=alpha)

    def motion_at(tn: float):  # type: ignore[no-untyped-def]
        g = g0.copy()
        g[..., axis] += x0 * np.sin(w * tn)
        gv = np.zeros_like(g)
        gv[..., axis] = x0 * w * np.cos(w * tn)
        return g, gv

    return _driven(g0, dt, w, x0, motion_at, lambda r: r.force)


def _driven(g0: np.ndarray, dt: float, w: float, x0: float, motion_at, read) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The core's UVLM started steady on ``g0`` (V = 1 along +Y) and driven for eight periods by
    ``motion_at(t) -> (grid, grid velocity)``; ``read(result)`` of every step, fitted over the last
    two periods by sin, cos and a mean, per unit amplitude ``x0``: complex (sin + i cos)."""
    from flexwing_ros.core.aero import UnsteadyVLM, UVLMConfig

    solver = UnsteadyVLM(UVLMConfig(density=2.0, mirror_root=True, core_radius=0.0, wake_length_chords=20))
    state = solver.initialize(g0, np.array([0.0, 1.0, 0.0]), dt=dt, steady=True)
    n = int(8 * 2 * np.pi / w / dt)
    t = dt * np.arange(1, n + 1)
    out = []
    for tn in t:
        g, gv = motion_at(tn)
        step = solver.step(state, g, grid_velocity=gv, dt=dt)
        state = step.state
        out.append(read(step.result))
    out_a = np.asarray(out)
    last = t > t[-1] - 4 * np.pi / w
    A = np.stack([np.sin(w * t[last]), np.cos(w * t[last]), np.ones(last.sum())], axis=1)
    a, c, _ = np.linalg.lstsq(A, out_a[last], rcond=None)[0]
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


#: the nose-up pitch axis (frame B's -X, the elastic axis at the quarter chord through the origin)
PITCH_AXIS = np.array([-1.0, 0.0, 0.0])


def time_domain_harmonic_pitch(M: int, k: float, alpha: float, substeps: int = 1, x0: float = 1e-3) -> np.ndarray:
    """Complex (lift, nose-up moment about the elastic axis) per unit pitch amplitude from the
    core's UVLM: the wing at mean incidence ``alpha`` pitching rigidly about its elastic axis,
    exactly (the grid of incidence alpha + x0 sin(omega t), its analytic velocity), with
    dt = one panel / V / ``substeps``, fitted as :func:`time_domain_harmonic_force`. The moment
    is taken about the axis at the moving geometry, so its derivative holds the turning of the
    arms of the steady forces, ``e . sum (e x r_i) x f0_i``: the structure's dead-load part, which
    the lattice's fixed-shape generalized force leaves out. It is removed here, with the steady
    loads of the time-domain force law (the lattice's eq55 steady forces, the core's to 1e-15)."""
    from flexwing_ros.core.aero import rectangular_grid
    from flexwing_ros.core.aeroelastic.linear_aero import FrequencyVortexLattice, LatticeSettings

    V, b = 1.0, 0.5 * CHORD
    w, dt = k * V / b, CHORD / M / V / substeps
    g0 = rectangular_grid(SPAN, CHORD, M, N, elastic_axis=0.25, alpha=alpha)

    def motion_at(tn: float):  # type: ignore[no-untyped-def]
        a, ad = x0 * np.sin(w * tn), x0 * w * np.cos(w * tn)
        g = rectangular_grid(SPAN, CHORD, M, N, elastic_axis=0.25, alpha=alpha + a)
        gv = np.zeros_like(g)
        gv[..., 1], gv[..., 2] = ad * g[..., 2], -ad * g[..., 1]  # e x r, nose-up rate ad
        return g, gv

    res = _driven(g0, dt, w, x0, motion_at, lambda r: (r.force[2], r.moment @ PITCH_AXIS))
    settings = LatticeSettings(chordwise_panels=M, wake_length_chords=20, wake_panels_per_chord=M, wake_growth=1.0)
    vlm = FrequencyVortexLattice(pitch_plunge_stations(alpha), CHORD, 0.25, settings, steady_terms=True, force_law="eq55")
    f_lead, p_lead, f_chord, p_chord = vlm.eq55_steady_forces(V, 2.0)
    turning = PITCH_AXIS @ (np.cross(np.cross(PITCH_AXIS, p_lead), f_lead).sum(axis=(0, 1))
                            + np.cross(np.cross(PITCH_AXIS, p_chord), f_chord).sum(axis=(0, 1)))
    res[1] -= turning
    return res


def pitch_plunge_stations(alpha: float) -> StationModes:
    """The wing's stations at nose-up incidence ``alpha`` with two modes: rigid plunge (+Z) and
    rigid nose-up pitch about the elastic axis (rotation vector -X)."""
    K = N + 1
    st = surge_stations(alpha)
    d = np.zeros((2, K, 3))
    rv = np.zeros((2, K, 3))
    d[0, :, 2] = 1.0
    rv[1, :, 0] = -1.0
    return StationModes(st.positions, st.rotations, d, rv)
