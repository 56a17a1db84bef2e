"""Message converters: each round-trips what the nodes exchange."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from flexwing_ros import msgs
from flexwing_ros.assembly import structural_model
from flexwing_ros.core.beam import BeamState
from flexwing_ros.convert import ProfileGust, aero_loads_msg, aero_loads_of, beam_state_msg, beam_state_of


def test_beam_state_round_trip(small_cfg):
    beam = structural_model(small_cfg).beam
    rng = np.random.default_rng(1)
    st = BeamState(q=rng.normal(0, 0.3, beam.n_dof), qd=rng.normal(0, 1, beam.n_dof),
                   qdd=rng.normal(0, 5, beam.n_dof), t=0.124)
    msg = beam_state_msg(beam, st, 62, iterations=3, residual=1e-9)
    back = beam_state_of(beam, msgs.deserialize(msgs.serialize(msg, "flexwing_msgs/msg/BeamState"),
                                                "flexwing_msgs/msg/BeamState"))
    np.testing.assert_array_equal(back.q, st.q)
    np.testing.assert_array_equal(back.qd, st.qd)
    np.testing.assert_array_equal(back.qdd, st.qdd)
    assert back.t == st.t and msg.step == 62 and msg.newton_iterations == 3
    kin = beam.kinematics(st.q, st.qd, st.qdd)
    np.testing.assert_array_equal(np.asarray(msg.positions).reshape(-1, 3), kin.positions)
    # the quaternions encode the same rotations (scipy's conversion, exact to round-off)
    from scipy.spatial.transform import Rotation

    rot = Rotation.from_quat(np.asarray(msg.orientations).reshape(-1, 4)).as_matrix()
    np.testing.assert_allclose(rot, kin.rotations, atol=1e-14)


def test_aero_loads_round_trip():
    from flexwing_ros.core.aeroelastic.coupling import AeroLoads

    rng = np.random.default_rng(2)
    f, m = rng.normal(size=(9, 3)), rng.normal(size=(9, 3))
    rot = np.broadcast_to(np.eye(3), (9, 3, 3)).copy()
    loads = AeroLoads(0.5, f, m, rot, 12.5, 0.4, f.sum(0))
    msg = aero_loads_msg(loads, 7, gust_velocity=0.2)
    back = aero_loads_of(msgs.deserialize(msgs.serialize(msg, "flexwing_msgs/msg/AeroLoads"),
                                          "flexwing_msgs/msg/AeroLoads"), rot)
    np.testing.assert_array_equal(back.forces, f)
    np.testing.assert_array_equal(back.moments, m)
    assert back.t == 0.5 and back.lift == 12.5 and msg.step == 7 and msg.gust_velocity == 0.2


def test_profile_gust_interpolates_along_the_stream():
    msg = msgs.make("flexwing_msgs/msg/GustField", profile_y=[-0.1, 0.0, 0.1], profile_w=[0.0, 1.0, 3.0],
                    direction=[0.0, 0.0, 1.0])
    gust = ProfileGust(msg)
    pts = np.array([[0.3, -0.05, 0.0], [0.5, 0.05, 0.01]])
    np.testing.assert_allclose(gust(pts, 0.0), [[0, 0, 0.5], [0, 0, 2.0]])
    assert gust.active


def test_quaternions_are_scipys_branch_and_sign():
    """convert.quaternions against scipy's from_matrix/as_quat: random rotations, and rotations
    by nearly pi about each axis and by nearly 0 (where Shepperd's branch choice flips). Equal to
    round-off of a dozen operations on O(1) values: 1e-15 absolute."""
    from scipy.spatial.transform import Rotation

    from flexwing_ros.convert import quaternions

    rng = np.random.default_rng(4)
    mats = [Rotation.random(200, random_state=5).as_matrix()]
    for axis in np.eye(3):
        for angle in (np.pi, np.pi - 1e-9, -np.pi + 1e-6, 1e-12, 0.0, 2.0):
            mats.append(Rotation.from_rotvec(angle * (axis + rng.normal(0, 1e-3, 3)))
                        .as_matrix()[None])
    C = np.concatenate(mats)
    np.testing.assert_allclose(quaternions(C), Rotation.from_matrix(C).as_quat(), rtol=0, atol=1e-15)
    skewed = C[:3] * 1.001  # not orthogonal: scipy's projection
    np.testing.assert_array_equal(quaternions(skewed), Rotation.from_matrix(skewed).as_quat())


def test_quaternion_kernels_equal_their_numpy_references():
    """The compiled quaternion <-> matrix conversions of /wing/state against the numpy references
    (the same formulas, one matrix at a time: round-off of a dozen operations on O(1) values,
    1e-15 absolute), and the aero node's matrices from the message against the beam's own."""
    from scipy.spatial.transform import Rotation

    from flexwing_ros.convert import quaternions, quaternions_numpy, rotation_matrices, rotation_matrices_numpy

    C = Rotation.random(300, random_state=9).as_matrix()
    C = np.concatenate([C, np.eye(3)[None], Rotation.from_rotvec([[np.pi, 0, 0], [0, np.pi - 1e-9, 0]]).as_matrix()])
    np.testing.assert_allclose(quaternions(C), quaternions_numpy(C), rtol=0, atol=1e-15)
    q = quaternions(C).ravel()
    np.testing.assert_allclose(rotation_matrices(q), rotation_matrices_numpy(q), rtol=0, atol=1e-15)
    np.testing.assert_allclose(rotation_matrices(q), C, rtol=0, atol=1e-14)  # the round trip
    skewed = C[:4] * 1.001  # not a rotation: the kernel refuses, scipy's projection is used
    np.testing.assert_array_equal(quaternions(skewed), quaternions_numpy(skewed))


def test_wing_kinematics_of_a_state_message_are_the_beams():
    """What the aero node reads from /wing/state equals the beam's own nodal kinematics (the
    quaternion round trip: 1e-14 on O(1) matrices; positions and velocities are copied)."""
    from flexwing_ros.assembly import initial_condition, structural_model
    from flexwing_ros.config import load_config
    from flexwing_ros.convert import beam_state_msg, wing_kinematics_of
    from flexwing_ros.core.aeroelastic.coupling import WingKinematics

    cfg = load_config(Path(__file__).parent / "small.yaml")
    model = structural_model(cfg)
    state = initial_condition(cfg, model)
    rng = np.random.default_rng(3)
    state = type(state)(state.q, rng.normal(0, 0.5, state.q.shape), state.qdd, 0.25)
    kin = wing_kinematics_of(msgs.deserialize(msgs.serialize(beam_state_msg(model.beam, state, 3), msgs.T_STATE),
                                              msgs.T_STATE))
    ref = WingKinematics.of_beam(model.beam, state.q, state.qd, state.t)
    assert kin.t == ref.t
    np.testing.assert_array_equal(kin.positions, ref.positions)
    np.testing.assert_array_equal(kin.velocities, ref.velocities)
    np.testing.assert_array_equal(kin.angular_velocities, ref.angular_velocities)
    np.testing.assert_allclose(kin.rotations, ref.rotations, rtol=0, atol=1e-14)


def test_direct_aero_loads_message_is_the_builders():
    """aero_loads_msg builds the dataclass directly for float64 arrays: the builder's message."""
    from flexwing_ros.core.aeroelastic.coupling import AeroLoads

    rng = np.random.default_rng(3)
    f, m = rng.normal(size=(9, 3)), rng.normal(size=(9, 3))
    rot = np.broadcast_to(np.eye(3), (9, 3, 3)).copy()

    class Result:
        spanwise_cl, induced_drag, CDi, CM = rng.normal(size=8), 0.25, 0.01, -0.2

    loads = AeroLoads(0.123456789, f, m, rot, 12.5, 0.4, f.sum(0), Result())  # type: ignore[arg-type]
    msg = aero_loads_msg(loads, np.uint32(7), gust_velocity=np.float64(0.2))
    ref = msgs.make(msgs.T_LOADS, header=msgs.header(loads.t, "wing"), step=7, node_forces=f, node_moments=m,
                    spanwise_cl=Result.spanwise_cl, lift=12.5, induced_drag=0.25, cl=0.4, cdi=0.01, cm=-0.2,
                    gust_velocity=0.2)
    assert msgs.serialize(msg, msgs.T_LOADS) == msgs.serialize(ref, msgs.T_LOADS)
    for name in ref.__dataclass_fields__:
        a, b = getattr(msg, name), getattr(ref, name)
        if isinstance(b, np.ndarray):
            assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
        elif name != "header":
            assert type(a) is type(b) and a == b, name
    assert msg.header == ref.header


def _fields_equal(a, b) -> None:
    for name in a.__dataclass_fields__:
        x, y = getattr(a, name), getattr(b, name)
        if isinstance(x, np.ndarray):
            assert isinstance(y, np.ndarray) and x.dtype == y.dtype and x.shape == y.shape and np.array_equal(x, y), name
        elif hasattr(x, "__dataclass_fields__"):
            _fields_equal(x, y)
        else:
            assert type(x) is type(y) and x == y, name


def test_direct_beam_state_message_is_the_builders(small_cfg):
    """beam_state_msg builds the dataclass directly from float64 arrays: the builder's message,
    field for field and byte for byte, with and without the step's kinematics, strains, energies."""
    from flexwing_ros.convert import beam_state_msg_reference

    beam = structural_model(small_cfg).beam
    rng = np.random.default_rng(5)
    for k in range(4):
        st = BeamState(q=rng.normal(0, 0.3, beam.n_dof), qd=rng.normal(0, 1, beam.n_dof),
                       qdd=rng.normal(0, 5, beam.n_dof), t=0.002 * k + 1e-10 * k)
        extra = {}
        if k % 2:
            extra = dict(kinematics=beam.kinematics(st.q, st.qd, st.qdd),
                         strains=np.stack([beam.full_strains(x) for x in (st.q, st.qd, st.qdd)]),
                         energies=(np.float64(rng.normal()), float(rng.normal())))
        msg = beam_state_msg(beam, st, np.uint32(k), iterations=k, residual=1e-9 * k, **extra)
        ref = beam_state_msg_reference(beam, st, k, iterations=k, residual=1e-9 * k, **extra)
        assert msgs.serialize(msg, msgs.T_STATE) == msgs.serialize(ref, msgs.T_STATE)
        _fields_equal(msg, ref)
