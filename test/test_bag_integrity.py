"""Bag integrity: every chunk carries a CRC, and a damaged chunk or message is an error, never numbers."""

from __future__ import annotations

import re
import shutil
import struct
import zlib
from pathlib import Path

import pytest

from flexwing_ros.bag import BagRecorder, bag_info, read_messages
from flexwing_ros.errors import BagError

SMALL = Path(__file__).resolve().parent / "nodes" / "small.yaml"
RANGE = re.compile(r"sim time (\d+\.\d+)-(\d+\.\d+) s")


@pytest.fixture(scope="module")
def small_bag(tmp_path_factory):
    """One inproc run of the small test config (0.04 s simulated, a few seconds)."""
    from flexwing_ros.config import load_config
    from flexwing_ros.tunnel_graph import run_tunnel

    out = tmp_path_factory.mktemp("integrity") / "small"
    run_tunnel(load_config(SMALL), out, transport="inproc")
    return out


def _copy(bag: Path, dest: Path) -> Path:
    shutil.copytree(bag, dest)
    (dest / f"{bag.name}.mcap").rename(dest / f"{dest.name}.mcap")
    meta = dest / "metadata.yaml"
    meta.write_text(meta.read_text().replace(f"{bag.name}.mcap", f"{dest.name}.mcap"))
    return dest


def _chunks(mcap: Path) -> list:
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    with mcap.open("rb") as f:
        return [r for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)]


def test_every_chunk_carries_its_crc(small_bag):
    chunks = _chunks(small_bag / "small.mcap")
    assert chunks
    for c in chunks:
        assert c.uncompressed_crc != 0 and c.uncompressed_crc == zlib.crc32(c.data)
    from flexwing_ros.bag import verify_bag

    report = verify_bag(small_bag)
    assert report.chunks == len(chunks) and report.unchecked_chunks == 0
    assert report.messages == bag_info(small_bag).message_count


def _overwrite_tip_heights(bag: Path, count: int) -> list[int]:
    """Overwrite the z of the first ``count`` /sdt/tip points in the MCAP with 1000 m; their stamps."""
    tips = [m for m in read_messages(bag, ["/sdt/tip"])][:count]
    assert len(tips) == count
    mcap = next(bag.glob("*.mcap"))
    raw = bytearray(mcap.read_bytes())
    for m in tips:
        at = raw.find(m.data)
        assert at > 0 and raw.find(m.data, at + 1) < 0  # each payload is unique (its stamp)
        end = at + len(m.data)
        raw[end - 8:end] = struct.pack("<d", 1000.0)  # PointStamped ends with point.z (float64, CDR LE)
    mcap.write_bytes(bytes(raw))
    return [m.timestamp_ns for m in tips]


def test_corrupted_chunk_is_an_error_of_verify_and_compare(small_bag, tmp_path, run_cli):
    bag = _copy(small_bag, tmp_path / "damaged")
    stamps = _overwrite_tip_heights(bag, 15)  # every /sdt/tip of the run's first 30 ms
    code, out, err = run_cli("bag", "info", "--verify", bag)
    assert code == 2 and out == "" and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
    assert "corrupt" in err and "CRC" in err and "/sdt/tip" in err
    lo, hi = (float(x) for x in RANGE.search(err).groups())
    assert lo <= stamps[0] * 1e-9 <= hi + 5e-4  # the range printed to 3 decimals holds the first damaged stamp
    code, out, err2 = run_cli("compare", bag)
    assert code == 2 and "Traceback" not in err2 and len(err2.strip().splitlines()) == 1, err2
    assert "corrupt" in err2 and "/sdt/tip" in err2 and RANGE.search(err2)
    assert "tip Uz" not in out  # no numbers from damaged data
    # the reader refuses the damaged chunk too, naming it, rather than returning the altered values
    with pytest.raises(BagError, match="corrupt.*/sdt/tip"):
        list(read_messages(bag, ["/sdt/tip"]))


def test_intact_bag_verifies(small_bag, run_cli):
    code, out, err = run_cli("bag", "info", "--verify", small_bag)
    assert code == 0, err
    assert re.search(r"Integrity: +\d+ chunks, \d+ messages: every CRC matches", out)


def test_bag_without_crcs_is_reported_unverifiable(tmp_path, run_cli):
    """Chunks written with CRC 0 (as rosbags' writer does) cannot be checked: said, not passed silently."""
    from rosbags.rosbag2 import Writer
    from rosbags.rosbag2.enums import StoragePlugin

    from flexwing_ros import msgs

    bag = tmp_path / "nocrc"
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection("/clock", "rosgraph_msgs/msg/Clock", typestore=msgs.TYPESTORE)
        for i in range(5):
            w.write(conn, i, msgs.serialize(msgs.make("rosgraph_msgs/msg/Clock", clock=msgs.time_msg(i * 1e-9)),
                                            "rosgraph_msgs/msg/Clock"))
    code, out, err = run_cli("bag", "info", "--verify", bag)
    assert code == 0, err
    assert "1 of 1 chunks carry no CRC" in out and "cannot be verified" in out


def test_undecodable_message_is_a_one_line_error_of_compare(small_bag, tmp_path, run_cli):
    """A message whose bytes are not its type (CRC intact: damaged before it was written) -> exit 2."""
    info = bag_info(small_bag)
    bag = tmp_path / "garbled"
    shapes = [m.timestamp_ns for m in read_messages(small_bag, ["/sdt/shape"])]
    bad_stamp = shapes[3]
    with BagRecorder(bag, custom_data=info.custom_data) as rec:
        for m in read_messages(small_bag):
            data = m.data
            if m.topic == "/sdt/shape" and m.timestamp_ns == bad_stamp:
                data = data[: len(data) // 3]  # cut short: its arrays run past the end
            rec.write(m.topic, m.typename, m.timestamp_ns, data)
    code, out, err = run_cli("compare", bag)
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "/sdt/shape" in err and f"sim time {bad_stamp * 1e-9:.6f} s" in err and "damaged" in err


def test_writer_equals_the_mcap_library_writer(tmp_path):
    """Our fast chunked writer against the mcap library's Writer (the reference): the same calls
    give the same schemas, channels, messages and statistics, read by mcap's reader with every
    CRC validated, through the summary index and as a plain stream."""
    import os

    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer

    from flexwing_ros.bag import _McapWriter

    rng = __import__("numpy").random.default_rng(5)
    calls = [(int(rng.integers(0, 3)), 1_000_000 * k + int(rng.integers(0, 999)), rng.bytes(int(rng.integers(1, 300))))
             for k in range(400)]
    topics = [("/a", {"offered_qos_profiles": "- x"}), ("/b", {}), ("/c", {"k": "v", "a": "b"})]

    ref = tmp_path / "ref.mcap"
    with ref.open("wb") as f:
        w = Writer(f, chunk_size=1 << 20, compression=CompressionType.NONE, enable_crcs=True)
        w.start("ros2", "test")
        sid = w.register_schema("pkg/msg/T", "ros2msg", b"float64 x")
        cids = [w.register_channel(t, "cdr", sid, meta) for t, meta in topics]
        for i, (c, stamp, data) in enumerate(calls):
            w.add_message(cids[c], stamp, data, stamp)
            if i % 37 == 36:
                w.flush()  # end the chunk, as ours does on a sim-time boundary
        w.finish()
    ours = tmp_path / "ours.mcap"
    fd = os.open(ours, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
    m = _McapWriter(fd, "test")
    sid = m.add_schema("pkg/msg/T", "ros2msg", b"float64 x")
    cids = [m.add_channel(t, sid, "cdr", meta) for t, meta in topics]
    for i, (c, stamp, data) in enumerate(calls):
        m.add_message(cids[c], stamp, data)
        if i % 37 == 36:
            m.end_chunk()
            m.push()
    m.finish()
    os.close(fd)

    def read(path: Path, seekable: bool):
        with path.open("rb") as f:
            reader = make_reader(f, validate_crcs=True) if seekable else make_reader(__import__("io").BytesIO(f.read()), validate_crcs=True)
            summary = reader.get_summary()
            messages = [(ch.topic, msg.log_time, msg.publish_time, msg.data) for _, ch, msg in reader.iter_messages()]
        schemas = sorted((s.name, s.encoding, s.data) for s in summary.schemas.values())
        channels = sorted((c.topic, c.message_encoding, sorted(c.metadata.items())) for c in summary.channels.values())
        st = summary.statistics
        stats = (st.message_count, st.channel_count, st.schema_count, st.chunk_count, st.message_start_time,
                 st.message_end_time, {summary.channels[k].topic: n for k, n in st.channel_message_counts.items()})
        return schemas, channels, sorted(messages, key=lambda r: (r[1], r[0])), stats

    for seekable in (True, False):
        assert read(ours, seekable) == read(ref, seekable)
    assert len(read(ours, True)[2]) == len(calls)
