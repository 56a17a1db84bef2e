"""The dds transport's generated CDR decoder against rosbags' deserialize_cdr.

Equal over random payloads (the generator of test/test_msgs_cdr.py): every type the graph
publishes, many samples each, and every other typestore type a few times; read from the padded
DDS payload as the node processes take it. Equal means the same types (nested dataclasses, lists,
Python scalars), the same values, the same array dtypes and read-only arrays, as rosbags gives.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexwing_ros import msgs
from flexwing_ros.transport.dds import decode
from flexwing_ros.transport.dds.settings import pad_payload


def _cdr_tests():
    """test/test_msgs_cdr.py's random payload generator (the test directory is not a package)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "test_msgs_cdr.py"
    spec = importlib.util.spec_from_file_location("_msgs_cdr_payloads", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_CDR = _cdr_tests()
GRAPH_TYPES, random_msg = _CDR.GRAPH_TYPES, _CDR.random_msg


def _same(a, b) -> bool:
    if hasattr(a, "__dataclass_fields__"):
        return type(a) is type(b) and all(_same(getattr(a, f), getattr(b, f)) for f in a.__dataclass_fields__
                                          if f != "__msgtype__")
    if isinstance(a, np.ndarray):
        return (type(b) is np.ndarray and a.dtype == b.dtype and a.shape == b.shape
                and a.flags.writeable == b.flags.writeable and np.array_equal(a, b, equal_nan=True))
    if isinstance(a, list):
        return type(b) is list and len(a) == len(b) and all(map(_same, a, b))
    return type(a) is type(b) and (a == b or a != a and b != b)


@pytest.mark.parametrize("typename", GRAPH_TYPES)
def test_generated_decoder_equals_rosbags(typename: str) -> None:
    assert decode._decoder(typename) is not None, "a graph type fell back to rosbags"
    dec = decode.decoder(typename)
    rng = np.random.default_rng(sum(map(ord, typename)) + 1)
    for _ in range(150):
        data = msgs.serialize(random_msg(typename, rng), typename)
        assert _same(dec(pad_payload(data)), msgs.deserialize(data, typename))


def test_every_typestore_type_decodes_or_falls_back() -> None:
    rng = np.random.default_rng(13)
    generated = 0
    for typename in sorted(msgs.TYPESTORE.types):
        dec = decode.decoder(typename)
        for _ in range(3):
            data = msgs.serialize(random_msg(typename, rng), typename)
            assert _same(dec(pad_payload(data)), msgs.deserialize(data, typename)), typename
        generated += decode._decoder(typename) is not None
    assert generated > 0.9 * len(msgs.TYPESTORE.types)


def test_a_sample_it_cannot_read_goes_to_rosbags() -> None:
    """Truncated or overlong payloads raise rosbags' error, as before the generated decoder."""
    from rosbags.serde import SerdeError

    data = msgs.serialize(random_msg(msgs.T_STATE, np.random.default_rng(2)), msgs.T_STATE)
    dec = decode.decoder(msgs.T_STATE)
    with pytest.raises(SerdeError):
        dec(data[:-9])
    with pytest.raises(SerdeError):
        dec(data + bytes(8))


def test_a_big_endian_sample_is_decoded_by_rosbags() -> None:
    msg = random_msg(msgs.T_LOADS, np.random.default_rng(4))
    big = bytes(msgs.TYPESTORE.serialize_cdr(msg, msgs.T_LOADS, little_endian=False))
    assert big[1] == 0
    assert _same(decode.decoder(msgs.T_LOADS)(pad_payload(big)), msgs.deserialize(big, msgs.T_LOADS))
