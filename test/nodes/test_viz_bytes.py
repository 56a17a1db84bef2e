"""The viz node's markers as msgs.RecordArray: the same CDR bytes as the lists of messages they
stand for.

The node hands its points and colours to the markers as RecordArrays (one array each, written
by the serializer in one go). These tests hold the bytes to rosbags' serialization of the same
markers built as before, with a list of geometry_msgs/Point and std_msgs/ColorRGBA per field, for
random records at every alignment phase and for the node's own frames of a short run.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexwing_ros import msgs
from flexwing_ros.core import scene

POINT, COLOR = "geometry_msgs/msg/Point", "std_msgs/msg/ColorRGBA"
_P, _C = msgs.msg_class(POINT), msgs.msg_class(COLOR)


def _as_lists(msg):
    """The MarkerArray with every RecordArray replaced by the list of its messages."""
    markers = []
    for m in msg.markers:
        fields = {name: getattr(m, name) for name in m.__dataclass_fields__}
        for name in ("points", "colors"):
            if isinstance(fields[name], msgs.RecordArray):
                fields[name] = list(fields[name])
        markers.append(type(m)(**fields))
    return type(msg)(markers=markers)


def _legacy_points(xyz):
    """Points as the node built them before RecordArray (float64 values from the array)."""
    return [_P(x, y, z) for x, y, z in np.asarray(xyz, dtype=float).reshape(-1, 3).tolist()]


def _legacy_palette(values, limit, repeat, levels):
    """Colours as the node built them before (ColorRGBA of the float64 palette, packed to float32
    by the serializer)."""
    palette = [_C(*rgba) for rgba in scene.diverging_colors(np.linspace(-1.0, 1.0, levels), 1.0).tolist()]
    x = np.asarray(values, dtype=float).ravel() / limit if limit > 0.0 else np.zeros(np.size(values))
    index = np.rint((np.clip(x, -1.0, 1.0) + 1.0) * (0.5 * (levels - 1))).astype(np.intp)
    return [palette[i] for i in np.repeat(index, repeat).tolist()]


def test_a_record_array_is_the_sequence_of_its_messages():
    xyz = np.arange(12.0).reshape(4, 3)
    ra = msgs.RecordArray(POINT, xyz)
    assert len(ra) == 4 and ra[1] == _P(3.0, 4.0, 5.0) and list(ra) == _legacy_points(xyz)
    assert ra == _legacy_points(xyz) and _legacy_points(xyz) == ra  # both ways round
    assert ra[1:3] == _legacy_points(xyz)[1:3] and isinstance(ra[1:3], msgs.RecordArray)
    assert not ra[1:3].array.flags.writeable  # a slice is a view, read-only like the whole
    assert ra != _legacy_points(xyz + 1.0)
    with pytest.raises(ValueError):
        ra.array[0, 0] = 1.0  # read-only, as messages are once built
    xyz[0, 0] = -1.0  # the caller's array stays the caller's: writable, and a RecordArray copies
    assert msgs.RecordArray(POINT, xyz)[0].x == -1.0  # nothing it did not ask for
    c = msgs.RecordArray(COLOR, [[0.1, 0.2, 0.3, 1.0]])
    assert c.array.dtype == np.float32 and c[0] == _C(*np.float32([0.1, 0.2, 0.3, 1.0]).tolist())
    with pytest.raises(TypeError):
        msgs.RecordArray("std_msgs/msg/Header", [[0.0]])
    marker = msgs.make("visualization_msgs/msg/Marker", points=ra)
    assert marker.points is ra  # the builder keeps it; a plain sequence still becomes a list
    assert type(msgs.make("visualization_msgs/msg/Marker", points=tuple(ra)).points) is list


def test_record_arrays_serialize_to_the_bytes_of_their_lists_at_every_phase():
    rng = np.random.default_rng(7)
    for trial in range(64):
        markers = []
        for _ in range(int(rng.integers(1, 4))):
            n = int(rng.integers(0, 9))
            xyz = rng.standard_normal((n, 3)) * 10.0 ** rng.integers(-3, 4)
            rgba = rng.random((int(rng.integers(0, 9)), 4))
            ns = "x" * int(rng.integers(0, 8))  # moves what follows through every phase mod 8
            head = msgs.header(float(rng.integers(0, 10**6)) * 1e-3, "f" * int(rng.integers(0, 8)))
            markers.append(msgs.make("visualization_msgs/msg/Marker", header=head, ns=ns, id=trial,
                                     points=msgs.RecordArray(POINT, xyz), colors=msgs.RecordArray(COLOR, rgba),
                                     text="t" * int(rng.integers(0, 5))))
        msg = msgs.make(msgs.T_MARKERS, markers=markers)
        data = msgs.serialize(msg, msgs.T_MARKERS)
        assert data == msgs.serialize_reference(_as_lists(msg), msgs.T_MARKERS)
        assert msgs.deserialize(data, msgs.T_MARKERS).markers[0].points == markers[0].points


@pytest.fixture(scope="module")
def frames(small_cfg, tmp_path_factory):
    """Every /wing/markers message the viz node publishes in a short run of the small config."""
    from flexwing_ros.config import config_from_dict, to_dict
    from flexwing_ros.nodes import viz
    from flexwing_ros.tunnel_graph import run_tunnel

    data = to_dict(small_cfg)
    data["viz"] = {"enabled": True, "rate_hz": 250.0}
    data["run"]["duration"] = 0.02
    published: list = []
    inputs: list = []
    original = viz.VizNode.on_lattice

    def on_lattice(self, msg):
        inputs.append(msg)
        send = self.markers_pub.publish
        self.markers_pub.publish = lambda m: (published.append(m), send(m))
        try:
            original(self, msg)
        finally:
            self.markers_pub.publish = send

    viz.VizNode.on_lattice = on_lattice
    try:
        run_tunnel(config_from_dict(data), tmp_path_factory.mktemp("viz-bytes") / "bag", transport="inproc")
    finally:
        viz.VizNode.on_lattice = original
    assert published and len(published) == len(inputs)
    return inputs, published


def test_the_lattice_frames_are_the_bytes_of_the_markers_built_from_lists(frames):
    from flexwing_ros.nodes import viz

    inputs, published = frames
    for lattice, msg in zip(inputs, published):
        surface, *arrows = msg.markers
        assert isinstance(surface.points, msgs.RecordArray) and isinstance(surface.colors, msgs.RecordArray)
        m, s = int(lattice.chordwise_panels), int(lattice.spanwise_panels)
        grid = np.asarray(lattice.grid, dtype=float).reshape(m + 1, s + 1, 3)
        limit = viz.DELTA_P_SATURATION * float(lattice.dynamic_pressure)
        legacy = _as_lists(msg)
        legacy.markers[0].points[:] = _legacy_points(scene.surface_triangles(grid))
        legacy.markers[0].colors[:] = _legacy_palette(lattice.delta_p, limit, 6, viz.COLOR_LEVELS)
        lead = grid[0]
        tips = lead + viz.GUST_ARROW_SCALE * np.outer(np.asarray(lattice.gust_w, dtype=float),
                                                     np.asarray(lattice.gust_direction, dtype=float))
        for j, arrow in enumerate(legacy.markers[1:]):
            arrow.points[:] = _legacy_points(np.stack((lead[j], tips[j])))
        assert len(arrows) == lead.shape[0]
        assert msgs.serialize(msg, msgs.T_MARKERS) == msgs.serialize_reference(legacy, msgs.T_MARKERS)
