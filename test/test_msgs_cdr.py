"""The generated CDR serializer (flexwing_ros.msgs.serialize) against rosbags' serialize_cdr.

Byte-identical over random payloads: every type the graph publishes, many samples each, and
every other type of the typestore a few times. Strings are random unicode of 0..9 characters
and sequences random lengths 0..7 (empty and odd included), so the runs that follow them start
at every phase mod 8 (checked), which is where alignment mistakes would show.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexwing_ros import msgs

GRAPH_TYPES = (*msgs.CUSTOM_TYPES, msgs.T_CLOCK, msgs.T_IMU, msgs.T_POINT, msgs.T_MARKERS, "tf2_msgs/msg/TFMessage")

_INT_RANGE = {"byte": (-128, 127), "char": (0, 255), "int8": (-128, 127), "uint8": (0, 255),
              "int16": (-2**15, 2**15 - 1), "uint16": (0, 2**16 - 1), "int32": (-2**31, 2**31 - 1),
              "uint32": (0, 2**32 - 1), "int64": (-2**63, 2**63 - 1), "uint64": (0, 2**64 - 1)}
_ALPHABET = list("abcXYZ09_ -") + ["\u00e9", "\u03b1", "\u6f22", "\U0001f600", "\u00df"]


def _string(rng: np.random.Generator) -> str:
    return "".join(rng.choice(_ALPHABET) for _ in range(int(rng.integers(0, 10))))


def _scalar(name: str, rng: np.random.Generator):
    if name == "string":
        return _string(rng)
    if name == "bool":
        return bool(rng.integers(0, 2))
    if name in ("float32", "float64"):
        value = float(rng.standard_normal() * 10.0 ** rng.integers(-5, 6))
        return float(np.float32(value)) if name == "float32" else value
    lo, hi = _INT_RANGE[name]
    return int(rng.integers(lo, hi, endpoint=True, dtype=np.int64 if hi < 2**63 else np.uint64))


def _array(name: str, size: int, rng: np.random.Generator):
    if name == "string":
        return [_string(rng) for _ in range(size)]
    dtype = np.dtype(msgs._NP_DTYPES[name])
    if dtype.kind in "iu":  # the array's own range (byte arrays are uint8, byte scalars int8)
        info = np.iinfo(dtype)
        return rng.integers(info.min, info.max, size=size, endpoint=True, dtype=dtype)
    return np.array([_scalar(name, rng) for _ in range(size)], dtype=dtype)


def random_msg(typename: str, rng: np.random.Generator, depth: int = 0):
    """A message of ``typename`` with every field random (nested types too)."""
    values = {}
    for fname, ftype in msgs.TYPESTORE.get_msgdef(typename).fields:
        values[fname] = _value(ftype, rng, depth)
    return msgs.msg_class(typename)(**values)


def _value(ftype, rng: np.random.Generator, depth: int):
    kind = ftype[0]
    if kind == 1:
        return _scalar(ftype[1][0], rng)
    if kind == 2:
        return random_msg(ftype[1], rng, depth + 1)
    sub, count = ftype[1]
    size = count if kind == 3 else int(rng.integers(0, 8 if depth < 2 else 3))
    if sub[0] == 1:
        return _array(sub[1][0], size, rng)
    return [_value(sub, rng, depth + 1) for _ in range(size)]


@pytest.mark.parametrize("typename", GRAPH_TYPES)
def test_generated_cdr_is_rosbags_byte_for_byte(typename: str) -> None:
    assert msgs._cdr_serializer(typename) is not None, "a graph type fell back to rosbags"
    rng = np.random.default_rng(sum(map(ord, typename)))
    for _ in range(150):
        msg = random_msg(typename, rng)
        assert msgs.serialize(msg, typename) == msgs.serialize_reference(msg, typename)


def test_defaults_and_empty_sequences_match() -> None:
    for typename in GRAPH_TYPES:
        msg = msgs.make(typename)
        assert msgs.serialize(msg, typename) == msgs.serialize_reference(msg, typename)


def test_runs_start_at_every_phase() -> None:
    """The random strings put the scalar runs that follow them at all 8 phases."""
    seen: set[int] = set()
    rng = np.random.default_rng(3)
    for _ in range(200):
        msg = random_msg("flexwing_msgs/msg/FbgScan", rng)
        head = msgs.serialize(msg, "flexwing_msgs/msg/FbgScan")
        # the frame_id ends at 4 (header) + 8 (stamp) + 4 (length) + its bytes with the NUL
        seen.add((8 + 4 + len(msg.header.frame_id.encode()) + 1) % 8)
        assert head == msgs.serialize_reference(msg, "flexwing_msgs/msg/FbgScan")
    assert seen == set(range(8))


def test_every_typestore_type_matches_or_falls_back() -> None:
    rng = np.random.default_rng(12)
    generated = 0
    for typename in sorted(msgs.TYPESTORE.types):
        for _ in range(3):
            msg = random_msg(typename, rng)
            assert msgs.serialize(msg, typename) == msgs.serialize_reference(msg, typename), typename
        generated += msgs._cdr_serializer(typename) is not None
    assert generated > 0.9 * len(msgs.TYPESTORE.types)


def test_fallback_to_rosbags_for_unsupported_types(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(msgs, "_cdr_serializer", lambda typename: None)
    msg = random_msg(msgs.T_STATE, np.random.default_rng(1))
    assert msgs.serialize(msg, msgs.T_STATE) == msgs.serialize_reference(msg, msgs.T_STATE)


def test_wrong_fixed_array_length_is_refused() -> None:
    msg = msgs.make(msgs.T_FIELD)
    msg.direction = np.zeros(2)
    with pytest.raises(ValueError):
        msgs.serialize(msg, msgs.T_FIELD)


# --- msgs.make's generated builders against the field-by-field path -----------------------

def _same(a, b) -> bool:
    if hasattr(a, "__dataclass_fields__"):
        return type(a) is type(b) and all(_same(getattr(a, f), getattr(b, f)) for f in a.__dataclass_fields__
                                          if f != "__msgtype__")
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(_same, a, b))
    return type(a) is type(b) and (a == b or a != a and b != b)


@pytest.mark.parametrize("typename", GRAPH_TYPES)
def test_builder_equals_the_field_by_field_make(typename: str) -> None:
    rng = np.random.default_rng(5)
    assert _same(msgs.make(typename), msgs._make_slow(typename))
    for _ in range(20):
        msg = random_msg(typename, rng)
        fields = {f: getattr(msg, f) for f in msg.__dataclass_fields__ if f != "__msgtype__"}
        # numbers given as numpy scalars and arrays as lists and 2-D shapes are coerced alike
        fields = {k: (v.tolist() if isinstance(v, np.ndarray) and v.size % 2 else v) for k, v in fields.items()}
        assert _same(msgs.make(typename, **fields), msgs._make_slow(typename, **dict(fields)))


def test_builder_refuses_unknown_fields_and_wrong_fixed_sizes() -> None:
    with pytest.raises(TypeError, match=r"flexwing_msgs/msg/BeamState has no field\(s\) \['bogus'\]"):
        msgs.make(msgs.T_STATE, bogus=1)
    with pytest.raises(ValueError, match="fixed array needs 3 values, got 2"):
        msgs.make(msgs.T_FIELD, direction=[0.0, 1.0])
    with pytest.raises(TypeError):
        msgs.builder(msgs.T_STATE)(1)  # keywords only, as make


def test_builder_defaults_are_fresh_per_message() -> None:
    a, b = msgs.make(msgs.T_IMU), msgs.make(msgs.T_IMU)
    assert a.header is not b.header and a.orientation_covariance is not b.orientation_covariance
    assert msgs.make(msgs.T_STATE, positions=np.ones((2, 3))).positions.shape == (6,)


# --- the inproc publisher's stamp rule, decided once per type, is api.record_stamp_ns's ----

class _ClockNode:
    class _Clock:
        def now(self):
            from flexwing_ros.transport.api import Time

            return Time(777)

    def get_clock(self):
        return self._Clock()


def test_stamp_rule_is_record_stamp_ns() -> None:
    from flexwing_ros.transport import _runtime as rt
    from flexwing_ros.transport.api import record_stamp_ns

    rng = np.random.default_rng(7)
    node = _ClockNode()
    for typename in sorted(msgs.TYPESTORE.types):
        msg = random_msg(typename, rng)
        rule = rt.stamp_rule(typename)
        got = rule(msg) if rule is not None else node.get_clock().now().nanoseconds
        assert got == record_stamp_ns(node, typename, msg), typename
