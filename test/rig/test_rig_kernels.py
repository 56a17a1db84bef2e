"""The rig's compiled kernels and precomputed maps against their numpy references.

Tolerances: the kernels reorder sums of O(10-100) products of O(1) values, so they agree to a
few ulps; 1e-12 of the largest magnitude bounds that with room and is far below any physics.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexwing_ros.core.beam import BeamSections, BeamState, StrainBeam
from flexwing_ros.core.rig import adxl345 as adxl_mod
from flexwing_ros.core.rig import fbg as fbg_mod
from flexwing_ros.core.rig.adxl345 import Adxl345, Adxl345Settings, StationForce, specific_force
from flexwing_ros.core.rig.fbg import FbgInterrogator, FbgSettings

RTOL = 1e-12


def _close(a: np.ndarray, b: np.ndarray) -> None:
    np.testing.assert_allclose(a, b, rtol=0, atol=RTOL * max(1.0, float(np.abs(b).max())))


@pytest.mark.parametrize("field", ["linear", "element"])
@pytest.mark.parametrize("length", [0.0, 0.01])
def test_fbg_surface_strain_map_is_the_reference(field: str, length: float) -> None:
    rng = np.random.default_rng(1)
    edges = np.concatenate([[0.0], np.cumsum(rng.uniform(0.03, 0.09, 12))])
    st = FbgSettings(strain_field=field, grating_length=length, faces=("flap+", "edge-"), channels=2)
    fast, ref = FbgInterrogator(st, edges[-1]), FbgInterrogator(st, edges[-1], reference=True)
    for _ in range(5):
        eps = rng.normal(size=(12, 6)) * np.array([1e-4, 1e-4, 1e-4, 0.1, 0.5, 0.05])
        _close(fast.surface_strains(eps, edges), ref.surface_strains(eps, edges))


def test_fbg_scans_equal_the_reference_with_dropouts_and_offsets() -> None:
    rng = np.random.default_rng(2)
    st = FbgSettings(dropout_probability=0.3, temperature_offset=2.0, noise_pm=3.0, resolution_pm=1.0, seed=11)
    fast, ref = FbgInterrogator(st, 0.9), FbgInterrogator(st, 0.9, reference=True)
    for scan in range(40):
        true = rng.normal(size=5) * 1e-3
        a, b = fast.measure(scan, 0.002 * scan, true), ref.measure(scan, 0.002 * scan, true)
        np.testing.assert_array_equal(a.valid, b.valid)
        np.testing.assert_array_equal(a.wavelengths, b.wavelengths)  # quantized: exact
        np.testing.assert_array_equal(a.strains, b.strains)


def test_fbg_convert_kernel_equals_its_numpy_reference() -> None:
    rng = np.random.default_rng(3)
    g = 9
    args = (np.linspace(1530, 1560, g), rng.normal(size=g) * 1e-3, rng.normal(size=g), rng.random(g), 0.22, 6.7e-6, 1.5,
            2e-3, 1e-3, 0.2)
    outs = [(np.empty(g), np.empty(g), np.empty(g, bool)) for _ in range(2)]
    fbg_mod._convert(*args, *outs[0])
    fbg_mod.convert_numpy(*args, *outs[1])
    for x, y in zip(*outs):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("field", ["linear", "element"])
def test_fbg_one_call_scan_is_the_measurement_of_the_interpolated_strains(field: str) -> None:
    """scan_between (interpolation, map, draws, conversion in one kernel) gives measure()'s scan
    of its surface strains exactly, and those strains are surface_strains(e0 + w (e1 - e0)) to
    the round-off of the map's reordered sum (RTOL above)."""
    rng = np.random.default_rng(4)
    edges = np.concatenate([[0.0], np.cumsum(rng.uniform(0.03, 0.09, 12))])
    st = FbgSettings(strain_field=field, grating_length=0.01, faces=("flap+", "edge-"), channels=2,
                     dropout_probability=0.2, temperature_offset=1.0, noise_pm=3.0, resolution_pm=1.0, seed=7)
    fast = FbgInterrogator(st, edges[-1])
    if fast._tables is None:
        pytest.skip("no numba: the node takes the step path")
    ref = FbgInterrogator(st, edges[-1], reference=True)
    W = fast.strain_map(edges)
    scale = np.array([1e-4, 1e-4, 1e-4, 0.1, 0.5, 0.05])
    for scan in [*range(30), 2**32 - 1]:
        e0, e1 = (rng.normal(size=(12, 6)) * scale).ravel(), (rng.normal(size=(12, 6)) * scale).ravel()
        w = float(rng.choice([0.0, 0.25, 1.0]))
        lam, eps, valid = fast.scan_between(scan, e0, e1, w, W)
        true = fast._scratch[2].copy()  # the kernel's surface strains
        _close(true, ref.surface_strains((e0 + w * (e1 - e0)).reshape(12, 6), edges))
        b = ref.measure(scan, 0.0, true)
        np.testing.assert_array_equal(valid, b.valid)
        np.testing.assert_array_equal(lam, b.wavelengths)
        np.testing.assert_array_equal(eps, b.strains)
    assert fast.scan_between(2**32, e0, e1, 0.0, W) is None  # past the kernel's index range


def _beam() -> StrainBeam:
    sec = BeamSections.uniform(0.9, 8, EA=1e6, GA2=None, GA3=None, GJ=3.0, EI2=2.0, EI3=1e3, mass=0.5,
                               initial_curvature=np.tile([0.0, 0.05, 0.0], (8, 1)))
    return StrainBeam(sec)


@pytest.mark.parametrize("station", [0.0, 0.3, 0.667, 1.0])
def test_station_force_from_nodal_state_equals_the_beam_recursion(station: float) -> None:
    """The sensor's specific force from a BeamState message's nodes (the helix within the element)
    equals the one from the full recursion the node used before, and the kernel its reference."""
    from flexwing_ros.convert import beam_state_msg

    beam = _beam()
    rng = np.random.default_rng(4)
    q, qd, qdd = (rng.normal(size=beam.n_dof) * sc for sc in (0.2, 3.0, 50.0))
    msg = beam_state_msg(beam, BeamState(q=q, qd=qd, qdd=qdd, t=0.1), 1)
    s = np.array([station * 0.9])
    e, sigma = beam.locate(s)
    sensor = Adxl345(Adxl345Settings(mount_rpy_deg=(10.0, -20.0, 30.0), offset_G=(0.001, 0.002, -0.003), chord_offset=0.01))
    g = np.array([9.81, 0.0, 0.0])
    k = beam.kinematics_at(q, qd, qdd, s)
    _, before = specific_force(k.positions[0], k.rotations[0], k.accelerations[0], k.angular_velocities[0],
                               k.angular_accelerations[0], sensor.offset_G, g, sensor.C_GS)
    args = (msg.strains, msg.strain_rates, msg.strain_accelerations, msg.positions, msg.orientations,
            msg.angular_velocities, msg.accelerations, msg.angular_accelerations)
    k0 = beam.sections.initial_curvature[int(e[0])]
    fast = StationForce(int(e[0]), float(sigma[0]), k0, sensor.offset_G, g, sensor.C_GS)(*args)
    ref = StationForce(int(e[0]), float(sigma[0]), k0, sensor.offset_G, g, sensor.C_GS, reference=True)(*args)
    _close(fast, ref)
    # the quaternions of the message carry C_BG to ~1e-16: the same bound holds against the recursion
    _close(fast, before)


def test_adxl345_samples_equal_the_reference() -> None:
    rng = np.random.default_rng(5)
    st = Adxl345Settings(range_g=2, seed=7)
    fast, ref = Adxl345(st), Adxl345(st, reference=True)
    for index in range(60):
        f = rng.normal(size=3) * 15.0  # beyond +-2 g sometimes: saturation
        a, b = fast.convert(index, 0.0025 * index, f, f), ref.convert(index, 0.0025 * index, f, f)
        np.testing.assert_array_equal(a.counts, b.counts)
        np.testing.assert_array_equal(a.saturated, b.saturated)
        np.testing.assert_array_equal(a.accel, b.accel)
    assert adxl_mod._quantize_nb is not None or fast.reference


@pytest.mark.parametrize("method", ["curvature", "curvature_linear"])
@pytest.mark.parametrize("faces", [("flap+",), ("flap+", "edge+")])
def test_sdt_kernel_equals_the_vectorized_reference(method: str, faces: tuple[str, ...]) -> None:
    """The one-kernel reconstruction against the maps + integrate_rod path, planar (flap only) and
    3-D, small and large deflections (segment angles below and above the series threshold)."""
    from flexwing_ros.core.rig.sdt import SdtSettings, ShapeSensing
    from flexwing_ros.core.rig.settings import FbgSettings as _F

    lay = FbgInterrogator(_F(faces=faces, channels=len(faces)), 0.9).layout
    rot = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(0.05), -np.sin(0.05)], [0.0, np.sin(0.05), np.cos(0.05)]])
    for segments, scale in ((200, 1e-3), (200, 2e-2), (3, 2e-1)):
        st = SdtSettings(method=method, output_stations=20, segments=segments)
        fast = ShapeSensing(st, 0.9, lay.stations, lay.y_face, lay.z_face, root_rotation=rot)
        ref = ShapeSensing(st, 0.9, lay.stations, lay.y_face, lay.z_face, root_rotation=rot, reference=True)
        eps = np.random.default_rng(6).normal(size=lay.stations.size) * scale
        a, b = fast.reconstruct(eps), ref.reconstruct(eps)
        for f in ("positions", "displacements", "slopes", "curvatures"):
            assert getattr(a, f).shape == getattr(b, f).shape
            _close(getattr(a, f), getattr(b, f))
        flat = fast.reconstruct_flat(eps)  # the node's one call: the same kernel, exactly
        if flat is not None:
            for x, y in zip(flat, (a.displacements.ravel(), a.slopes.ravel(), a.curvatures.ravel(), a.positions[-1])):
                np.testing.assert_array_equal(x, y)
            eps[1] = np.nan
            assert fast.reconstruct_flat(eps) is None  # a dropout: reconstruct() refits
        assert ref.reconstruct_flat(eps) is None


@pytest.mark.parametrize("servo", [
    {},  # the default servo: linear
    {"rate_limit_deg_s": 60.0, "travel_deg": 4.0, "backlash_deg": 0.3},  # every limit active
])
def test_gust_servo_kernel_equals_the_numpy_loop(servo: dict) -> None:
    from flexwing_ros.core.rig.gust_generator import GustGenerator, GustSettings
    from flexwing_ros.core.rig.settings import ServoSettings

    st = GustSettings(kind="sinusoidal", frequency_hz=3.0, blade_amplitude_deg=6.0, coefficient=0.8, start_time=0.01,
                      ramp_cycles=0.5, servo=ServoSettings(**servo))
    fast, ref = GustGenerator(st, 14.0), GustGenerator(st, 14.0, reference=True)
    sa, sb = fast.initial_state(), ref.initial_state()
    limited = set()
    for k in range(1, 400):
        t = 0.002 * k
        sa, a = fast.step(sa, t, speed=14.0 + 0.001 * (k // 100))  # a new speed now and then
        sb, b = ref.step(sb, t, speed=14.0 + 0.001 * (k // 100))
        assert (a.position_limited, a.rate_limited) == (b.position_limited, b.rate_limited)
        limited |= {(a.position_limited, a.rate_limited)}
        for f in ("blade_angle", "blade_rate", "w_ref", "phase", "amplitude"):
            assert abs(getattr(a, f) - getattr(b, f)) <= 1e-12 * max(1.0, abs(getattr(b, f))), f
        np.testing.assert_array_equal(sa.history_t, sb.history_t)
        _close(fast.field_at(sa, np.linspace(-0.05, 0.1, 7), 14.0), ref.field_at(sb, np.linspace(-0.05, 0.1, 7), 14.0))
    if servo:
        assert (True, False) in limited or (True, True) in limited
        assert any(r for _, r in limited)


def test_station_force_takes_array_array_fields() -> None:
    """rclpy carries float64[] fields as array.array: the kernel path converts them."""
    import array

    from flexwing_ros.convert import beam_state_msg

    beam = _beam()
    rng = np.random.default_rng(8)
    q, qd, qdd = (rng.normal(size=beam.n_dof) * 0.1 for _ in range(3))
    msg = beam_state_msg(beam, BeamState(q=q, qd=qd, qdd=qdd, t=0.0), 1)
    names = ("strains", "strain_rates", "strain_accelerations", "positions", "orientations", "angular_velocities",
             "accelerations", "angular_accelerations")
    e, sigma = beam.locate(np.array([0.5]))
    sf = StationForce(int(e[0]), float(sigma[0]), np.zeros(3), np.zeros(3), np.array([9.81, 0.0, 0.0]), np.eye(3))
    a = sf(*(getattr(msg, n) for n in names))
    b = sf(*(array.array("d", getattr(msg, n)) for n in names))
    np.testing.assert_array_equal(a, b)


def test_gust_stream_equals_step_and_field_at_through_buffer_compactions() -> None:
    """GustStream (one kernel: servo, history, w_ref, profile) against GustGenerator.step then
    field_at, exactly, with a small buffer so the history is compacted many times."""
    from flexwing_ros.core.rig.gust_generator import GustGenerator, GustSettings, GustStream

    st = GustSettings(kind="sinusoidal", frequency_hz=4.0, blade_amplitude_deg=6.0, coefficient=0.4, start_time=0.01,
                      ramp_cycles=0.5)
    gen = GustGenerator(st, 12.0)
    y = np.linspace(-0.08, 0.2, 9)
    state = gen.initial_state(0.0)
    stream = GustStream(gen, state, y, capacity=16)
    if not stream.available:
        pytest.skip("no numba: the node takes the step path")
    rng = np.random.default_rng(6)
    t = 0.0
    for _ in range(400):
        t += float(rng.choice([0.0005, 0.002, 0.003]))
        u = float(rng.choice([12.0, 12.5]))
        state, sample = gen.step(state, t, speed=u)
        blade, pos_lim, rate_lim, rate, w_ref, delay, profile = stream.advance(t, u)
        assert (blade, pos_lim, rate_lim, rate, w_ref, delay) == (sample.blade_angle, sample.position_limited,
                                                                  sample.rate_limited, sample.blade_rate, sample.w_ref,
                                                                  sample.delay)
        np.testing.assert_array_equal(profile, gen.field_at(state, y, u))
    held = stream.state()
    np.testing.assert_array_equal(held.history_t, state.history_t)
    np.testing.assert_array_equal(held.history_a, state.history_a)
    assert stream.advance(t, 12.0) is None  # a clock not after the last: the step path's
