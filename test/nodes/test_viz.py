"""The wing in 3-D: the scene geometry, and a recorded bag read back by the independent mcap reader
(mcap + mcap-ros2-support, decoding from the bag's embedded schemas, as Foxglove does)."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest

from flexwing_ros.config import config_from_dict, to_dict
from flexwing_ros.core import scene

# Vertices are compared to the grid rebuilt here from the recorded state: both sides evaluate
# positions + xi C_BG[:, 1] from the same float64 positions and quaternions, so they differ by the
# round-off of a quaternion-to-matrix conversion (~1e-16) times the chord (0.1 m).
GRID_ATOL = 1e-13


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    return scene.rotation(q / np.linalg.norm(q))


def test_quaternion_round_trip():
    rng = np.random.default_rng(1)
    for _ in range(200):
        C = _random_rotation(rng)
        q = scene.quaternion(C)
        assert q[3] >= 0.0 and abs(np.linalg.norm(q) - 1.0) < 1e-15
        np.testing.assert_allclose(scene.rotation(q), C, atol=1e-14)  # round-off of the products
    np.testing.assert_allclose(scene.quaternion(np.diag([1.0, -1.0, -1.0])), [1.0, 0.0, 0.0, 0.0], atol=1e-15)


def test_view_rotation_puts_gravity_down_and_the_stream_along_x():
    C = scene.view_rotation(np.array([9.81, 0.0, 0.0]))  # the Meng rig: hung with the tip down
    np.testing.assert_allclose(C @ [1.0, 0.0, 0.0], [0.0, 0.0, -1.0], atol=1e-15)
    np.testing.assert_allclose(C @ [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(C @ C.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(C) == pytest.approx(1.0)
    np.testing.assert_array_equal(scene.view_rotation(np.zeros(3)), np.eye(3))


def test_station_frame_is_the_node_frame_at_nodes_and_between_them():
    rng = np.random.default_rng(2)
    pos = rng.normal(size=(4, 3))
    rot = np.array([_random_rotation(rng) for _ in range(4)])
    fr = np.linspace(0.0, 1.0, 4)
    for k in range(4):
        p, C = scene.station_frame(pos, rot, fr, fr[k])
        np.testing.assert_allclose(p, pos[k], atol=1e-15)
        np.testing.assert_allclose(C, rot[k], atol=1e-12)
    p, C = scene.station_frame(pos, rot, fr, 0.5 * (fr[1] + fr[2]))
    np.testing.assert_allclose(p, 0.5 * (pos[1] + pos[2]), atol=1e-15)
    np.testing.assert_allclose(C @ C.T, np.eye(3), atol=1e-12)


def test_surface_triangles_cover_every_panel_with_two_triangles():
    grid = np.arange(3 * 4 * 3, dtype=float).reshape(3, 4, 3)  # 2 chordwise x 3 spanwise panels
    tri = scene.surface_triangles(grid).reshape(2, 3, 6, 3)
    for i in range(2):
        for j in range(3):
            a, b, c, d = grid[i, j], grid[i + 1, j], grid[i + 1, j + 1], grid[i, j + 1]
            np.testing.assert_array_equal(tri[i, j], [a, b, c, a, c, d])
    rgba = scene.surface_colors(np.array([[-5.0, 0.0, 5.0], [1.0, -1.0, 100.0]]), limit=5.0)
    assert rgba.shape == (36, 4)
    np.testing.assert_array_equal(rgba[0], [0.0, 0.0, 1.0, 1.0])  # -limit: blue
    np.testing.assert_array_equal(rgba[6], [1.0, 1.0, 1.0, 1.0])  # 0: white
    np.testing.assert_array_equal(rgba[12], [1.0, 0.0, 0.0, 1.0])  # +limit: red
    np.testing.assert_array_equal(rgba[30], [1.0, 0.0, 0.0, 1.0])  # beyond: saturated


@pytest.fixture(scope="module")
def viz_bag(small_cfg, tmp_path_factory):
    """The small config drawn at 250 Hz (every 2nd step), read by mcap + mcap-ros2-support."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from flexwing_ros.tunnel_graph import run_tunnel

    data = to_dict(small_cfg)
    data["viz"] = {"enabled": True, "rate_hz": 250.0}
    cfg = config_from_dict(data)
    out = tmp_path_factory.mktemp("viz") / "bag"
    run_tunnel(cfg, out, transport="inproc")
    topics: dict[str, list[tuple[int, object]]] = defaultdict(list)
    with next(out.glob("*.mcap")).open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages():
            topics[channel.topic].append((message.log_time, decoded))
    return cfg, topics


def _tree(topics) -> dict[str, str]:
    parent: dict[str, str] = {}
    for topic in ("/tf_static", "/tf"):
        for _, msg in topics[topic]:
            for tf in msg.transforms:
                assert parent.setdefault(tf.child_frame_id, tf.header.frame_id) == tf.header.frame_id, \
                    f"{tf.child_frame_id} has two parents"
    return parent


def test_the_tf_tree_is_connected_and_every_marker_frame_resolves(viz_bag):
    cfg, topics = viz_bag
    parent = _tree(topics)
    frames = set(parent) | set(parent.values())
    expected = {"tunnel", "wing", "wing_root", "wing_tip", "adxl345"} | {f"fbg_{i}" for i in range(5)}
    assert expected <= frames
    for frame in frames:  # every frame reaches the root `tunnel`, without a cycle
        seen = [frame]
        while seen[-1] != "tunnel":
            assert seen[-1] in parent, f"{frame}: {seen} does not reach tunnel"
            seen.append(parent[seen[-1]])
            assert len(seen) <= len(frames)
    assert parent["wing_tip"] == "wing_root" and parent["wing_root"] == "wing" and parent["wing"] == "tunnel"
    namespaces = set()
    for log_time, msg in topics["/wing/markers"]:
        for m in msg.markers:
            assert m.header.frame_id in frames
            namespaces.add(m.ns)
        stamps = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in msg.markers}
        assert stamps == {log_time}  # each array draws one state, and is recorded at its stamp
    assert namespaces == {"surface", "spar", "sdt", "gust", "text"}


def test_the_lifting_surface_is_the_truth_deformed_grid(viz_bag):
    from flexwing_ros import assembly
    from flexwing_ros.core.aeroelastic.mapping import surface_grid

    cfg, topics = viz_bag
    xi = assembly.build_model(cfg).layout
    states = {t: msg for t, msg in topics["/wing/state"]}
    every = 2
    drawn = []
    for t, msg in topics["/wing/markers"]:
        surface = [m for m in msg.markers if m.ns == "surface"]
        if not surface:
            continue
        (m,) = surface
        assert m.type == 11 and len(m.colors) == len(m.points)  # TRIANGLE_LIST, a colour per vertex
        state = states[t]
        assert state.step % every == 0
        pos = np.asarray(state.positions).reshape(-1, 3)
        rot = np.array([scene.rotation(q) for q in np.asarray(state.orientations).reshape(-1, 4)])
        grid, _ = surface_grid(pos, rot, xi)
        vertices = np.array([(p.x, p.y, p.z) for p in m.points])
        np.testing.assert_allclose(vertices, scene.surface_triangles(grid), rtol=0, atol=GRID_ATOL)
        spar = next(mm for tt, a in topics["/wing/markers"] if tt == t for mm in a.markers if mm.ns == "spar")
        np.testing.assert_array_equal(np.array([(p.x, p.y, p.z) for p in spar.points]), pos)
        drawn.append(state.step)
    # the states' stamps, on the sim-time grid (the last state, t = duration, is never solved by aero)
    assert drawn == list(range(0, 20, every))
    # the wing bends: the last surface is not the first
    assert not np.allclose(vertices, scene.surface_triangles(surface_grid(
        np.asarray(topics["/wing/state"][0][1].positions).reshape(-1, 3),
        np.array([scene.rotation(q) for q in np.asarray(topics["/wing/state"][0][1].orientations).reshape(-1, 4)]),
        xi)[0]), atol=1e-6)


def test_the_adxl345_frame_carries_its_mounting_rotation(small_cfg, tmp_path):
    from flexwing_ros.bag import read_topic
    from flexwing_ros.tunnel_graph import run_tunnel

    data = to_dict(small_cfg)
    data["sensors"]["adxl345"]["mount_rpy_deg"] = [0.0, 0.0, 90.0]
    data["run"]["duration"] = 0.004
    cfg = config_from_dict(data)
    run_tunnel(cfg, tmp_path / "bag", transport="inproc")
    state = read_topic(tmp_path / "bag", "/wing/state")[0]
    tf = next(t for m in read_topic(tmp_path / "bag", "/tf") for t in m.transforms if t.child_frame_id == "adxl345")
    r = tf.transform.rotation
    C_BS = scene.rotation([r.x, r.y, r.z, r.w])
    pos = np.asarray(state.positions).reshape(-1, 3)
    rot = np.array([scene.rotation(q) for q in np.asarray(state.orientations).reshape(-1, 4)])
    _, C_BG = scene.station_frame(pos, rot, np.linspace(0, 1, pos.shape[0]), cfg.sensors.adxl345.station)
    yaw90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(C_BS, C_BG @ yaw90, atol=1e-12)


def test_viz_disabled_publishes_no_frames_or_markers(small_cfg, tmp_path):
    from flexwing_ros.tunnel_graph import run_tunnel

    data = to_dict(small_cfg)
    data["viz"] = {"enabled": False}
    data["run"]["duration"] = 0.004
    summary = run_tunnel(config_from_dict(data), tmp_path / "bag", transport="inproc")
    assert not {"/tf", "/tf_static", "/wing/markers", "/aero/lattice"} & set(summary.topics)


LAYOUT = __import__("pathlib").Path(__file__).resolve().parents[2] / "config" / "foxglove" / "tunnel.json"


def test_the_foxglove_layout_names_real_topics_and_fields():
    """Every message path of config/foxglove/tunnel.json resolves in the message definitions, and
    its array indices fit the default config (config/meng2021.yaml)."""
    import json
    import re

    from flexwing_ros import msgs
    from flexwing_ros.config import load_config
    from flexwing_ros.nodes import common as c

    types = {c.WING_STATE: c.T_STATE, c.SDT_TIP: c.T_POINT, c.ADXL_IMU: c.T_IMU, c.GUST_SERVO: c.T_SERVO,
             c.FBG: c.T_FBG, c.MARKERS: c.T_MARKERS, c.TF: c.T_TF, c.TF_STATIC: c.T_TF}
    cfg = load_config(LAYOUT.parents[1] / "meng2021.yaml")
    sizes = {"positions": 3 * (cfg.wing.elements + 1), "wavelengths": len(cfg.sensors.fbg.stations)}
    layout = json.loads(LAYOUT.read_text())
    panels = layout["configById"]
    three_d = [p for k, p in panels.items() if k.startswith("3D!")]
    assert three_d and {"/wing/markers", "/tf"} <= set(three_d[0]["topics"])
    for topic in three_d[0]["topics"]:
        assert topic in types
    paths = [s["value"] for k, p in panels.items() if k.startswith("Plot!") for s in p["paths"]]
    assert len(paths) >= 10
    for path in paths:
        topic = next(t for t in sorted(types, key=len, reverse=True) if path.startswith(t + "."))
        typename = types[topic]
        for part in path[len(topic) + 1:].split("."):
            name, index = re.fullmatch(r"(\w+)(?:\[(\d+)\])?", part).groups()
            fields = dict(msgs.TYPESTORE.get_msgdef(typename).fields)
            assert name in fields, f"{path}: {typename} has no field {name}"
            ftype = fields[name]
            if index is not None:
                assert ftype[0] in (3, 4) and int(index) < sizes[name], path
                ftype = ftype[1][0]
            if ftype[0] == 2:
                typename = ftype[1]


def test_the_palette_colours_are_the_scale_to_its_resolution():
    from flexwing_ros.nodes.viz import COLOR_LEVELS, palette_colors

    values = np.random.default_rng(3).uniform(-3.0, 3.0, 500)
    got = np.array([(c.r, c.g, c.b, c.a) for c in palette_colors(values, 2.0, repeat=2)])
    want = np.repeat(scene.diverging_colors(values, 2.0), 2, axis=0)
    # rounded to the nearest of COLOR_LEVELS levels: half a level of the scale's slope (2 per unit)
    np.testing.assert_allclose(got, want, rtol=0, atol=1.0 / (COLOR_LEVELS - 1) + 1e-12)


def test_the_batched_station_frames_are_station_frame_at_every_station():
    """scene.station_quaternions (the viz node's /tf, every instrument in one go) against the
    one-station reference, at nodes, between them and at both ends, over random node frames;
    and the quaternion product matrices against the rotation matrices' product. 1e-12: round-off of a few products of
    unit quaternions and of the quaternion-matrix conversions (~1e-15 each)."""
    from flexwing_ros.convert import rotation_matrices

    rng = np.random.default_rng(7)
    K = 6
    fr = np.linspace(0.0, 1.0, K)
    stations = np.concatenate((fr, rng.uniform(0.0, 1.0, 40), [0.0, 1.0]))
    k, tau = scene.station_weights(fr, stations)
    for _ in range(20):
        pos = rng.normal(size=(K, 3))
        quat = rng.normal(size=(K, 4))
        quat /= np.linalg.norm(quat, axis=1)[:, None]
        quat[::2] *= -1.0  # either sign of a node's quaternion is the same rotation
        rot = rotation_matrices(quat)
        p, q = scene.station_quaternions(pos, quat, k, tau)
        assert np.all(q[:, 3] >= 0.0)
        np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-15)
        C = rotation_matrices(q)
        for i, s in enumerate(stations):
            p_ref, C_ref = scene.station_frame(pos, rot, fr, float(s))
            np.testing.assert_allclose(p[i], p_ref, atol=1e-14)
            np.testing.assert_allclose(C[i], C_ref, atol=1e-12)
        a, b = quat[0], quat[1]
        for ab in (scene.quaternion_left(a) @ b, scene.quaternion_right(b) @ a):
            np.testing.assert_allclose(rotation_matrices(ab)[0], rot[0] @ rot[1], atol=1e-12)
