"""msgs.CdrLayout (prepared CDR of fixed-size messages) against the generated serializer.

A layout is made from one random prototype; a second random message with the same strings and
sequence lengths but other numbers is written into a fresh buffer slot by slot, and the buffer's
bytes must be the generated serializer's for that message, byte for byte. Random strings and
lengths put every field at every phase mod 8 (as in test_msgs_cdr.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from flexwing_ros import msgs
from test_msgs_cdr import GRAPH_TYPES, random_msg


def _same_shape(proto, rng, typename):
    """A random message of ``typename`` with ``proto``'s strings and sequence lengths."""
    while True:
        other = random_msg(typename, rng)
        if _graft(proto, other, typename):
            return other


def _graft(proto, other, typename) -> bool:
    """Copy proto's strings and non-numeric sequences into other; False if the lengths differ."""
    for fname, ftype in msgs.TYPESTORE.get_msgdef(typename).fields:
        kind = ftype[0]
        a, b = getattr(proto, fname), getattr(other, fname)
        if kind == 1:
            if ftype[1][0] == "string":
                setattr(other, fname, a)
        elif kind == 2:
            if not _graft(a, b, ftype[1]):
                return False
        else:
            sub = ftype[1][0]
            if sub[0] == 1 and sub[1][0] in msgs.CdrCodeWriter.SCALAR_FMT:
                if len(a) != len(b):
                    if kind == 3:
                        return False
                    setattr(other, fname, np.resize(b, len(a)) if len(b) else _numbers(a))
            else:
                setattr(other, fname, a)
    return True


def _numbers(a):
    return a[::-1].copy()


def _fill(layout: msgs.CdrLayout, buf: np.ndarray, msg) -> None:
    for path, slot in layout.slots.items():
        value = msg
        for part in path.split("."):
            name, _, index = part.partition("[")
            value = getattr(value, name)
            while index:  # items of sequences of messages or strings: "markers[0]"
                i, _, index = index.partition("]")
                value = value[int(i)]
                index = index.removeprefix("[")
        if slot.count is None:
            off, st = layout.scalars(path)
            st.pack_into(buf, off, value)
        else:
            layout.items(buf, path)[:] = np.asarray(value, dtype=slot.fmt)


@pytest.mark.parametrize("typename", GRAPH_TYPES)
def test_layout_bytes_are_the_generated_serializers(typename: str) -> None:
    rng = np.random.default_rng(sum(map(ord, typename)) + 7)
    for _ in range(30):
        proto = random_msg(typename, rng)
        layout = msgs.CdrLayout(typename, proto)
        assert layout.payload(layout.buffer()).tobytes() == msgs.serialize_generated(proto, typename)
        for _ in range(3):
            other = _same_shape(proto, rng, typename)
            buf = layout.buffer()
            _fill(layout, buf, other)
            assert layout.payload(buf).tobytes() == msgs.serialize_generated(other, typename)


def test_float64_arrays_are_aligned_views() -> None:
    proto = msgs.make(msgs.T_STATE, header=msgs.header(0.0, "wing"), strains=np.zeros(12), positions=np.zeros(9))
    layout = msgs.CdrLayout(msgs.T_STATE, proto)
    buf = layout.buffer()
    view = buf[layout.words("positions")]
    assert view.size == 9 and view.flags.aligned and np.shares_memory(view, buf)
    view[:] = np.arange(9.0)
    msg = layout.message(buf, msgs.make(msgs.T_STATE, header=msgs.header(0.0, "wing"), strains=buf[layout.words("strains")],
                                        positions=view))
    assert msgs.serialize(msg, msgs.T_STATE) == msgs.serialize_generated(msg, msgs.T_STATE)
    assert msgs.serialize(msg, msgs.T_STATE) != msgs.serialize_generated(proto, msgs.T_STATE)


def test_scalar_runs_pack_in_one_call_and_refuse_disorder() -> None:
    proto = msgs.make(msgs.T_FBG, header=msgs.header(1.5, "wing"), scan=3)
    layout = msgs.CdrLayout(msgs.T_FBG, proto)
    off, st = layout.scalars("header.stamp.sec", "header.stamp.nanosec")
    buf = layout.buffer()
    st.pack_into(buf, off, 7, 250)
    want = msgs.make(msgs.T_FBG, header=msgs.header(7.00000025, "wing"), scan=3)
    assert layout.payload(buf).tobytes() == msgs.serialize_generated(want, msgs.T_FBG)
    with pytest.raises(ValueError):
        layout.scalars("scan", "header.stamp.sec")


def test_scalar_runs_refuse_anything_but_padding_between():
    """A run packs its gaps as zeros: a string or a sequence count between two fields refuses it."""
    layout = msgs.CdrLayout(msgs.T_FBG, msgs.make(msgs.T_FBG, header=msgs.header(1.5, "wing"), scan=3))
    with pytest.raises(ValueError):
        layout.scalars("header.stamp.nanosec", "scan")  # the frame_id lies between
    with pytest.raises(ValueError):
        layout.scalars("wavelengths")  # a sequence: its count lies before its items


def test_splice_joins_the_messages_bytes():
    rng = np.random.default_rng(11)
    proto = msgs.make(msgs.T_ADXL, header=msgs.header(0.0, "adxl345"), range_g=4, odr=800.0, scale=0.0383)
    layout = msgs.CdrLayout(msgs.T_ADXL, proto)
    pieces, packs = layout.splice(("header.stamp.sec", "header.stamp.nanosec"), ("x", "y", "z"), ("saturated",))
    for _ in range(20):
        sec, nsec = int(rng.integers(0, 2**31)), int(rng.integers(0, 10**9))
        x, y, z = (int(v) for v in rng.integers(-2**15, 2**15, 3))
        sat = [bool(v) for v in rng.integers(0, 2, 3)]
        data = b"".join((pieces[0], packs[0](sec, nsec), pieces[1], packs[1](x, y, z), pieces[2], packs[2](*sat),
                         pieces[3]))
        want = msgs.make(msgs.T_ADXL, header=msgs.header(sec + nsec * 1e-9, "adxl345"), x=x, y=y, z=z, range_g=4,
                         odr=800.0, scale=0.0383, saturated=np.array(sat))
        want.header.stamp = msgs.msg_class("builtin_interfaces/msg/Time")(sec, nsec)
        assert data == msgs.serialize_generated(want, msgs.T_ADXL)
