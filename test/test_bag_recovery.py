"""Recordings that end badly: SIGKILL loses at most the chunk in progress; a full disk is a BagError
saying what is on disk; reindex never leaves a half-written file nor replaces the original early."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from flexwing_ros.bag import read_messages, read_topic

SMALL = Path(__file__).resolve().parent / "nodes" / "small.yaml"
ROOT = Path(__file__).resolve().parent.parent

_KILLED_RUN = textwrap.dedent(
    """
    import sys
    from flexwing_ros import bag, tunnel_graph as graph
    from flexwing_ros.config import load_config

    class Reporting(bag.BagRecorder):
        def write(self, topic, typename, stamp, data):
            super().write(topic, typename, stamp, data)
            if topic == "/clock":  # reported once the recorder has taken it
                print(stamp, flush=True)

    graph.BagRecorder = Reporting
    graph.run_tunnel(graph.with_duration(load_config(sys.argv[1]), 30.0), sys.argv[2], transport="inproc")
    """
)


def test_sigkill_loses_at_most_the_chunk_in_progress(tmp_path, run_cli, line_reader):
    """SIGKILL a running graph; after `bag reindex` every /clock and /wing/state recorded before the
    last chunk boundary (a multiple of CHUNK_PERIOD of sim time) below the last reported /clock is there."""
    from flexwing_ros import bag as bag_module

    period_ns = round(getattr(bag_module, "CHUNK_PERIOD", 0.01) * 1e9)
    dt_ns = 2_000_000  # run.dt of the small config
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_RUN, str(SMALL), str(out)], stdout=subprocess.PIPE,
                            text=True, cwd=ROOT)
    reported: list[int] = []
    try:
        while not reported or reported[-1] < 100_000_000:  # run until 0.1 s simulated, then kill
            line = line_reader(proc, 120)
            assert line, "the run ended early"
            reported.append(int(line))
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        rest, _ = proc.communicate(timeout=30)
    # clocks taken before the kill, still in the pipe (whole lines only)
    reported += [int(x) for x in rest.splitlines(keepends=True) if x.endswith("\n")]
    last = reported[-1]
    code, text, err = run_cli("bag", "reindex", out)
    assert code == 0, err
    clocks = [m.timestamp_ns for m in read_messages(out, ["/clock"])]
    boundary = last // period_ns * period_ns
    assert clocks == list(range(0, clocks[-1] + 1, dt_ns))  # no gap
    assert clocks[-1] >= boundary - dt_ns, (f"recovered /clock up to {clocks[-1] * 1e-9:.3f} s, last reported "
                                            f"{last * 1e-9:.3f} s: more than one chunk period lost")
    assert clocks[-1] <= last
    states = read_topic(out, "/wing/state")
    assert [s.step for s in states] == list(range(len(states)))
    assert (len(states) - 1) * dt_ns >= boundary - dt_ns


_FULL_WRITER = textwrap.dedent(
    """
    import json, resource, signal, sys
    from flexwing_ros import msgs
    from flexwing_ros.bag import BagRecorder
    from flexwing_ros.errors import BagError

    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # writes past the limit fail with EFBIG, as on a full disk
    resource.setrlimit(resource.RLIMIT_FSIZE, (int(sys.argv[2]), resource.RLIM_INFINITY))
    rec = BagRecorder(sys.argv[1], custom_data={"config": "full-disk"})
    typ = "flexwing_msgs/msg/BeamState"
    try:
        for i in range(100000):
            t = i * 0.002
            rec.write_msg("/wing/state", typ, round(t * 1e9), msgs.make(typ, header=msgs.header(t), step=i,
                                                                         strains=[float(i)] * 96))
        print(json.dumps({"error": None}))
    except BagError as exc:
        rec.close()  # after the failure: nothing more to write, no second error
        print(json.dumps({"error": str(exc), "messages_written": exc.messages_written,
                          "bytes_written": exc.bytes_written, "last_time_ns": exc.last_time_ns,
                          "accepted": rec.message_count}))
    """
)


def test_full_disk_is_a_bag_error_saying_what_is_on_disk(tmp_path, run_cli):
    bag = tmp_path / "full"
    limit = 300_000
    done = subprocess.run([sys.executable, "-c", _FULL_WRITER, str(bag), str(limit)], capture_output=True,
                          text=True, timeout=120, cwd=ROOT)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    result = json.loads(done.stdout)
    msg = result["error"]
    assert msg and "\n" not in msg
    assert "file size limit" in msg and f"flexwing bag reindex {bag}" in msg
    assert f"{result['messages_written']} of {result['accepted']} messages" in msg
    assert f"up to sim time {result['last_time_ns'] * 1e-9:.3f} s" in msg
    mcap = bag / "full.mcap"
    assert mcap.stat().st_size == result["bytes_written"] <= limit  # the torn tail was cut off
    assert not (bag / "metadata.yaml").exists()
    code, text, err = run_cli("bag", "reindex", bag)  # no limit here: "a disk with room"
    assert code == 0, err
    states = read_topic(bag, "/wing/state")
    assert len(states) == result["messages_written"]
    assert [s.step for s in states] == list(range(len(states)))
    assert round(states[-1].step * 0.002 * 1e9) == result["last_time_ns"]


_TORN = textwrap.dedent(
    """
    import os, signal, sys
    from flexwing_ros import msgs
    from flexwing_ros.bag import BagRecorder

    rec = BagRecorder(sys.argv[1])
    typ = "flexwing_msgs/msg/BeamState"
    for i in range(1500):
        t = i * 0.002
        rec.write_msg("/wing/state", typ, round(t * 1e9), msgs.make(typ, header=msgs.header(t), step=i,
                                                                     strains=[float(i)] * 96))
    os.kill(os.getpid(), signal.SIGKILL)  # a recording that dies: no summary, no metadata.yaml
    """
)

_LIMITED_CLI = textwrap.dedent(
    """
    import resource, signal, sys
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (int(sys.argv[1]), resource.RLIM_INFINITY))
    from flexwing_ros.cli import main
    sys.exit(main(sys.argv[2:]))
    """
)


def test_reindex_on_a_full_disk_leaves_the_bag_unchanged(tmp_path, run_cli):
    bag = tmp_path / "torn"
    subprocess.run([sys.executable, "-c", _TORN, str(bag)], timeout=120, cwd=ROOT)
    mcap = bag / "torn.mcap"
    before = mcap.read_bytes()
    assert len(before) > 500_000 and not (bag / "metadata.yaml").exists()
    done = subprocess.run([sys.executable, "-c", _LIMITED_CLI, "200000", "bag", "reindex", str(bag)],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert "cannot reindex" in done.stderr and "the bag is unchanged" in done.stderr
    assert sorted(p.name for p in bag.iterdir()) == ["flexwing_custom_data.yaml", "torn.mcap"]
    assert mcap.read_bytes() == before
    code, text, err = run_cli("bag", "reindex", bag)  # with room, the same bag is recovered
    assert code == 0, err
    # all but the chunk in progress: with 10 ms chunks, steps 1495-1499 (from 2.990 s on)
    from flexwing_ros import bag as bag_module

    per_chunk = round(getattr(bag_module, "CHUNK_PERIOD", 0.01) / 0.002)
    assert len(read_topic(bag, "/wing/state")) == 1500 - per_chunk


def test_a_bag_that_cannot_be_created_leaves_nothing(tmp_path, monkeypatch):
    """No room even for the MCAP header: a one-line BagError, and no half-made bag directory."""
    import errno

    from flexwing_ros import bag as bag_module
    from flexwing_ros.errors import BagError

    def no_space(fd, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(bag_module.os, "write", no_space)
    with pytest.raises(BagError, match="cannot create bag .*: No space left on device"):
        bag_module.BagRecorder(tmp_path / "none")
    assert not (tmp_path / "none").exists()


def _zero_chunk_records(mcap: Path, which: int) -> None:
    """Overwrite the records of chunk ``which`` with zeros (what a power loss can leave)."""
    from flexwing_ros.bag import scan_mcap

    chunk = scan_mcap(mcap).chunks[which]
    raw = bytearray(mcap.read_bytes())
    start = chunk.offset + 9 + 8 + 8 + 8 + 4 + 4 + 8  # past the record header and the chunk fields
    raw[start:start + 200] = bytes(200)
    mcap.write_bytes(bytes(raw))


def test_reindex_drops_a_damaged_last_chunk_of_a_dead_recording(tmp_path, run_cli):
    bag = tmp_path / "torn"
    subprocess.run([sys.executable, "-c", _TORN, str(bag)], timeout=120, cwd=ROOT)
    _zero_chunk_records(bag / "torn.mcap", -1)
    code, text, err = run_cli("bag", "reindex", bag)
    assert code == 0, err
    assert "left out the torn end of the recording: the chunk of sim time 2.980-2.988 s" in text
    states = read_topic(bag, "/wing/state")
    assert [s.step for s in states] == list(range(1490))  # steps 1490-1494 were in the zeroed chunk


def test_reindex_refuses_a_damaged_chunk_inside_a_bag(tmp_path, run_cli):
    """Altered data inside a bag is not a torn end: reindex refuses and changes nothing."""
    bag = tmp_path / "torn"
    subprocess.run([sys.executable, "-c", _TORN, str(bag)], timeout=120, cwd=ROOT)
    mcap = bag / "torn.mcap"
    _zero_chunk_records(mcap, 10)
    before = mcap.read_bytes()
    code, text, err = run_cli("bag", "reindex", bag)
    assert code == 2 and "corrupt" in err and "sim time 0.100-0.108 s" in err and "/wing/state" in err
    assert mcap.read_bytes() == before and not (bag / "metadata.yaml").exists()
