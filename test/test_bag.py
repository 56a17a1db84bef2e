"""Bags: rosbag2/MCAP written by us, read back by us and by the independent mcap + mcap-ros2 decoder."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from flexwing_ros import msgs
from flexwing_ros.bag import BagRecorder, bag_info, read_messages, read_topic, reindex
from flexwing_ros.errors import BagError

CLOCK = "rosgraph_msgs/msg/Clock"
IMU = "sensor_msgs/msg/Imu"
STATE = "flexwing_msgs/msg/BeamState"
FBG = "flexwing_msgs/msg/FbgScan"


def _write_sample(path: Path, n: int = 50) -> None:
    with BagRecorder(path, custom_data={"config": "unit-test", "seed": "7"}) as bag:
        for i in range(n):
            t = i * 0.002
            ns = round(t * 1e9)
            bag.write_msg("/clock", CLOCK, ns, msgs.make(CLOCK, clock=msgs.time_msg(t)))
            imu = msgs.make(IMU, header=msgs.header(t, "adxl345"))
            imu.linear_acceleration.z = 9.81 + i
            bag.write_msg("/sensors/adxl345/imu", IMU, ns, imu)
            state = msgs.make(STATE, header=msgs.header(t), step=i, num_elements=2,
                              strains=np.arange(12.0) * i, positions=np.linspace(0, 1, 9))
            bag.write_msg("/wing/state", STATE, ns, state)
            if i % 5 == 0:
                scan = msgs.make(FBG, header=msgs.header(t), grating_ids=["flap_0.10", "flap_0.30"],
                                 stations=[0.1, 0.3], faces=["flap+", "flap+"], wavelengths=[1530.0 + i, 1533.0],
                                 valid=[True, i % 10 == 0])
                bag.write_msg("/sensors/fbg", FBG, ns, scan)


def test_round_trip_with_our_reader(tmp_path):
    bag = tmp_path / "run"
    _write_sample(bag)
    assert (bag / "metadata.yaml").exists() and (bag / "run.mcap").exists()
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["custom_data"]["config"] == "unit-test"
    qos = meta["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"]
    assert qos[0]["reliability"] == "reliable"
    states = read_topic(bag, "/wing/state")
    assert [s.step for s in states] == list(range(50))
    np.testing.assert_array_equal(states[3].strains, np.arange(12.0) * 3)
    times = [m.timestamp_ns for m in read_messages(bag)]
    assert times == sorted(times)


def test_independent_mcap_reader_decodes_custom_types_from_embedded_schemas(tmp_path):
    """What Foxglove and ros2 bag rely on: the schemas alone suffice to decode our custom types."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    bag = tmp_path / "run"
    _write_sample(bag)
    with (bag / "run.mcap").open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        schema_names = {s.name for s in summary.schemas.values()}
        assert {CLOCK, IMU, STATE, FBG} <= schema_names
        seen = {}
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            seen.setdefault(channel.topic, []).append(decoded)
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            assert "offered_qos_profiles" in channel.metadata
    assert len(seen["/wing/state"]) == 50
    assert list(seen["/wing/state"][4].strains) == list(np.arange(12.0) * 4)
    assert seen["/sensors/fbg"][1].grating_ids == ["flap_0.10", "flap_0.30"]
    assert list(seen["/sensors/fbg"][1].valid) == [True, False]
    assert seen["/sensors/adxl345/imu"][2].linear_acceleration.z == pytest.approx(11.81)
    assert seen["/clock"][10].clock.nanosec == 20_000_000


def test_bag_info_reports_counts_and_rates(tmp_path, run_cli):
    bag = tmp_path / "run"
    _write_sample(bag)
    info = bag_info(bag)
    counts = {t.name: t.count for t in info.topics}
    assert counts == {"/clock": 50, "/sensors/adxl345/imu": 50, "/wing/state": 50, "/sensors/fbg": 10}
    rates = {t.name: t.rate_hz for t in info.topics}
    assert rates["/clock"] == pytest.approx(500.0)  # 50 messages 2 ms apart
    assert info.duration_ns == 49 * 2_000_000
    code, out, err = run_cli("bag", "info", bag)
    assert code == 0 and "/sensors/fbg" in out and "flexwing_msgs/msg/FbgScan" in out and "500.00 Hz" in out


def test_recorder_refuses_to_overwrite(tmp_path):
    bag = tmp_path / "run"
    _write_sample(bag, 2)
    with pytest.raises(BagError, match="exists already"):
        BagRecorder(bag)


def test_missing_and_broken_bags_are_user_errors(tmp_path, run_cli):
    code, _, err = run_cli("bag", "info", tmp_path / "nope")
    assert code == 2 and "bag not found" in err and "Traceback" not in err
    (tmp_path / "empty").mkdir()
    code, _, err = run_cli("bag", "info", tmp_path / "empty")
    # a folder with nothing to recover is not a bag: reindex would not help, so it is not advised
    assert code == 2 and "is not a bag: it holds no metadata.yaml and no .mcap file" in err and "reindex" not in err
    code, _, err = run_cli("bag", "reindex", tmp_path / "empty")
    assert code == 2 and "no .mcap file" in err


_WRITER = textwrap.dedent(
    """
    import sys, time
    from flexwing_ros import msgs
    from flexwing_ros.bag import BagRecorder
    bag = BagRecorder(sys.argv[1], custom_data={"config": "killed-run", "seed": "5"})
    i = 0
    while True:
        t = i * 0.002
        bag.write_msg("/clock", "rosgraph_msgs/msg/Clock", round(t * 1e9), msgs.make("rosgraph_msgs/msg/Clock", clock=msgs.time_msg(t)))
        st = msgs.make("flexwing_msgs/msg/BeamState", header=msgs.header(t), step=i, strains=[float(i)] * 96)
        bag.write_msg("/wing/state", "flexwing_msgs/msg/BeamState", round(t * 1e9), st)
        i += 1
        if i == 2000:
            print("ready", flush=True)
        time.sleep(0.0001)
    """
)


def test_reindex_recovers_a_killed_recording(tmp_path, run_cli, line_reader):
    """Kill a writer mid-run (SIGKILL: no cleanup at all); reindex must make a valid bag of what was written."""
    bag = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(bag)], stdout=subprocess.PIPE, text=True)
    try:
        assert line_reader(proc, 120).strip() == "ready"
        time.sleep(0.3)  # hundreds of steps, so many chunk periods, after step 2000
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    assert not (bag / "metadata.yaml").exists()
    code, out, err = run_cli("bag", "reindex", bag)
    assert code == 0, err
    assert "truncated recording" in out
    states = read_topic(bag, "/wing/state")
    assert len(states) >= 2000  # everything up to "ready" was flushed before the 0.3 s wait ended
    assert [s.step for s in states] == list(range(len(states)))  # no gap, no duplicate
    assert states[-1].strains[0] == states[-1].step
    clocks = read_topic(bag, "/clock")
    assert abs(len(clocks) - len(states)) <= 1
    # and the repaired MCAP has a proper summary for independent readers
    from mcap.reader import make_reader

    with next(bag.glob("*.mcap")).open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics.message_count == len(states) + len(clocks)
    # the custom data given at open survives the crash (replay and compare need the config)
    info = bag_info(bag)
    assert info.custom_data["config"] == "killed-run" and info.custom_data["seed"] == "5"
    # a second reindex of the repaired bag finds it complete
    report = reindex(bag)
    assert not report.truncated and not report.rewrote_mcap


def test_recording_memory_stays_flat(tmp_path):
    """Streaming: recording 10 MB of messages must not hold them in memory."""
    import tracemalloc

    payload = np.linspace(0.0, 1.0, 120)
    with BagRecorder(tmp_path / "long", chunk_period=100.0) as bag:
        tracemalloc.start()
        for i in range(10_000):
            st = msgs.make(STATE, header=msgs.header(i * 0.002), step=i, strains=payload)
            bag.write_msg("/wing/state", STATE, i * 2_000_000, st)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    size = (tmp_path / "long" / "long.mcap").stat().st_size
    assert size > 10e6
    # one pending 1 MiB chunk (CHUNK_BYTES; the 100 s chunk period never ends one here) plus its index and per-message garbage
    assert peak < 6e6, f"peak traced memory {peak / 1e6:.1f} MB while writing {size / 1e6:.0f} MB"


def test_offered_qos_is_written_as_rosbags_writes_it():
    # the recorder dumps the offered QoS itself (rosbags' dump_qos_v9 lives in the module that
    # imports its whole reader); the dicts and the channel's YAML are rosbags' own
    from rosbags.rosbag2.metadata import dump_qos_v9

    from flexwing_ros.bag import _dump_qos, _qos_dicts, qos_profile

    for reliable in (True, False):
        for transient_local in (True, False):
            for keep_all in (True, False):
                q = qos_profile(reliable=reliable, transient_local=transient_local, depth=7, keep_all=keep_all)
                assert _qos_dicts([q]) == dump_qos_v9([q])
                assert _dump_qos([q]) == yaml.safe_dump(dump_qos_v9([q]), default_flow_style=False).strip()
