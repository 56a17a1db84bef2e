"""Message definitions: every custom type registers, round-trips through CDR, and embeds its definition."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from flexwing_ros import msgs
from flexwing_ros.msgs import TYPESTORE

EXPECTED_CUSTOM = {
    "BeamState", "AeroLoads", "TunnelCondition", "GustServo", "GustField", "FbgScan", "Adxl345Raw", "WingShape",
}
STANDARD = [
    "rosgraph_msgs/msg/Clock", "sensor_msgs/msg/Imu", "geometry_msgs/msg/PointStamped",
    "visualization_msgs/msg/MarkerArray", "std_msgs/msg/Header",
]

_INT_RANGES = {
    "int8": (-128, 127), "uint8": (0, 255), "byte": (0, 255), "char": (0, 255), "int16": (-32768, 32767),
    "uint16": (0, 65535), "int32": (-2**31, 2**31 - 1), "uint32": (0, 2**32 - 1),
    "int64": (-2**63, 2**63 - 1), "uint64": (0, 2**64 - 1),
}


def _random_value(ftype, rng):
    """A non-trivial value of a field type (recursing into nested messages)."""
    kind, detail = ftype
    if kind == 1:
        name = detail[0]
        if name == "string":
            return "flexwing-" + "".join(rng.choice(list("abcxyz_019"), size=int(rng.integers(1, 12))))
        if name == "bool":
            return bool(rng.integers(0, 2))
        if name in ("float32", "float64"):
            return float(np.float32(rng.normal(0, 100))) if name == "float32" else float(rng.normal(0, 100))
        lo, hi = _INT_RANGES[name]
        return int(rng.integers(lo, hi, endpoint=True, dtype=np.int64 if hi < 2**63 else np.uint64))
    if kind == 2:
        return _random_message(detail, rng)
    sub, count = detail
    n = count if kind == 3 else int(rng.integers(1, 7))
    if sub[0] == 1 and sub[1][0] != "string":
        vals = [_random_value(sub, rng) for _ in range(n)]
        return np.array(vals, dtype=msgs._NP_DTYPES[sub[1][0]])
    return [_random_value(sub, rng) for _ in range(n)]


def _random_message(typename, rng):
    msgdef = TYPESTORE.get_msgdef(typename)
    values = {name: _random_value(ftype, rng) for name, ftype in msgdef.fields}
    return msgdef.cls(**values)


def _assert_equal(a, b, path=""):
    if hasattr(a, "__dataclass_fields__"):
        for name in a.__dataclass_fields__:
            if name == "__msgtype__":
                continue
            _assert_equal(getattr(a, name), getattr(b, name), f"{path}.{name}")
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=path)
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _assert_equal(x, y, f"{path}[{i}]")
    else:
        assert a == b, path


def test_every_custom_message_is_registered():
    names = {t.rsplit("/", 1)[1] for t in msgs.CUSTOM_TYPES}
    assert EXPECTED_CUSTOM <= names
    for t in msgs.CUSTOM_TYPES:
        assert t in TYPESTORE.types
        fields = dict(TYPESTORE.get_msgdef(t).fields)
        assert "header" in fields, f"{t} lacks a std_msgs/Header"


@pytest.mark.parametrize("typename", sorted(msgs.CUSTOM_TYPES) + STANDARD)
def test_cdr_round_trip(typename):
    rng = np.random.default_rng(zlib.crc32(typename.encode()))
    msg = _random_message(typename, rng)
    data = msgs.serialize(msg, typename)
    assert data[:4] == b"\x00\x01\x00\x00"  # CDR little-endian encapsulation header
    back = msgs.deserialize(data, typename)
    _assert_equal(msg, back)
    assert msgs.serialize(back, typename) == data


def test_every_custom_field_has_a_documented_unit_or_meaning():
    for path in msgs.MSG_DIR.glob("*.msg"):
        for line in path.read_text().splitlines():
            stripped = line.strip()
            if stripped and not stripped.startswith("#"):
                assert "#" in stripped, f"{path.name}: field without a comment: {stripped}"


def test_make_fills_defaults_and_rejects_unknown_fields():
    m = msgs.make("flexwing_msgs/msg/GustField", header=msgs.header(1.25), w_ref=0.3, direction=[0, 0, 1])
    assert m.header.stamp.sec == 1 and m.header.stamp.nanosec == 250_000_000
    assert m.profile_y.dtype == np.float64 and m.profile_y.size == 0
    assert m.direction.tolist() == [0.0, 0.0, 1.0]
    with pytest.raises(TypeError, match="no field"):
        msgs.make("flexwing_msgs/msg/GustField", not_a_field=1)
    with pytest.raises(ValueError, match="fixed array needs 3"):
        msgs.make("flexwing_msgs/msg/GustField", direction=[0, 1])


def test_time_conversions_are_exact_in_nanoseconds():
    for t in (0.0, 0.002, 1.0, 12.345678901):
        assert msgs.time_to_ns(msgs.time_msg(t)) == round(t * 1e9)


def test_embedded_definition_names_dependencies():
    text = msgs.msgdef_text("flexwing_msgs/msg/BeamState")
    assert "MSG: std_msgs/Header" in text and "MSG: builtin_interfaces/Time" in text


def _jazzy_with_ours():
    """rosbags' whole ROS 2 Jazzy store plus our types: what TYPESTORE must answer as."""
    from rosbags.typesys import Stores, get_typestore, get_types_from_msg

    store = get_typestore(Stores.ROS2_JAZZY)
    for name in msgs.CUSTOM_TYPES:
        store.register(get_types_from_msg((msgs.MSG_DIR / f"{name.rsplit('/', 1)[1]}.msg").read_text(), name))
    return store


def test_the_standard_types_table_is_rosbags_jazzy_store():
    # regenerate with `python -m flexwing_ros.msgs --write-std-types` when a rosbags upgrade fails this
    from rosbags.typesys import Stores, get_typestore

    from flexwing_ros import _std_types

    assert set(STANDARD) <= set(_std_types.ROOTS)
    assert _std_types.FIELDDEFS == msgs.std_fielddefs(get_typestore(Stores.ROS2_JAZZY), _std_types.ROOTS)


@pytest.mark.parametrize("typename", STANDARD + [f"flexwing_msgs/msg/{n}" for n in sorted(EXPECTED_CUSTOM)])
def test_typestore_answers_as_the_full_jazzy_store(typename):
    ref = _jazzy_with_ours()
    assert TYPESTORE.generate_msgdef(typename, ros_version=2) == ref.generate_msgdef(typename, ros_version=2)
    assert TYPESTORE.hash_rihs01(typename) == ref.hash_rihs01(typename)
    assert TYPESTORE.get_msgdef(typename).fields == ref.get_msgdef(typename).fields


def test_the_graph_starts_without_the_full_jazzy_store_and_loads_it_for_other_types():
    import subprocess
    import sys

    code = ("import sys; from flexwing_ros import msgs; from flexwing_ros.tunnel_graph import node_classes; "
            "s = msgs.TYPESTORE; "
            "print('rosbags.typesys.stores.ros2_jazzy' in sys.modules, 'nav_msgs/msg/Odometry' in s.types, "
            "s.types['nav_msgs/msg/Path'].__msgtype__, s.get_msgdef('geometry_msgs/msg/Twist').fields[0][0])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "True", "nav_msgs/msg/Path", "linear"]
