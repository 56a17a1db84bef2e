"""Every way `flexwing run` ends leaves a closed bag (or none) and says so: SIGTERM and SIGINT
(exit 143 and 130, summary line, --json), a failing bag writer, arguments no run can honour, a
failure before anything was recorded, and replay errors in the bag's own time."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from flexwing_ros.bag import bag_info, read_topic

ROOT = Path(__file__).resolve().parent.parent
SMALL = ROOT / "test" / "nodes" / "small.yaml"
FLEXWING = Path(sys.executable).parent / "flexwing"


def _long_config(tmp_path: Path, duration: float = 30.0) -> Path:
    cfg = tmp_path / "long.yaml"
    cfg.write_text(SMALL.read_text().replace("duration: 0.04", f"duration: {duration}"))
    return cfg


def _stop_running(tmp_path: Path, sig: int, transport: str, line_reader) -> tuple[subprocess.Popen, str, str, Path]:
    """Start a long run, wait until it has recorded some steps, send `sig`; (proc, out, err, bag)."""
    out = tmp_path / "bag"
    summary = tmp_path / "summary.json"
    # started as a script's `flexwing run ... &` is: SIGINT ignored (the CLI installs its own handler)
    proc = subprocess.Popen([str(FLEXWING), "run", str(_long_config(tmp_path)), "--transport", transport,
                             "--out", str(out), "--json", str(summary)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        assert line_reader(proc, 60).startswith("running ")
        # when stderr is not a terminal, the progress line comes every 5 s of wall time: once it
        # shows simulated time, steps are in the bag
        deadline = time.monotonic() + 120
        while True:
            ready, _, _ = select.select([proc.stderr], [], [], max(0.0, deadline - time.monotonic()))
            assert ready and proc.poll() is None, "no progress line within 120 s"
            line = proc.stderr.readline()
            if line.startswith("sim ") and float(line.split()[1]) > 0:
                break
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    return proc, stdout, stderr, summary


@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_stop_signal_closes_the_bag_prints_the_summary_and_exits_128_plus_its_number(
        tmp_path, line_reader, sig, code):
    proc, _, err, summary = _stop_running(tmp_path, sig, "inproc", line_reader)
    name = signal.Signals(sig).name
    assert proc.returncode == code, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert lines[-2].startswith("stopped after ") and "the bag " in lines[-2] and "is closed and holds" in lines[-2]
    assert lines[-1].startswith(f"flexwing: interrupted ({name})") and "at sim time" in lines[-1]
    info = bag_info(tmp_path / "bag")  # metadata.yaml written: the bag was closed
    states = read_topic(tmp_path / "bag", "/wing/state")
    assert [s.step for s in states] == list(range(len(states))) and len(states) >= 1
    data = json.loads(summary.read_text())
    assert data["steps"] == len(states) - 1 and data["messages"] == info.message_count
    assert data["error"].startswith(f"interrupted ({name})")


@pytest.mark.slow
def test_sigterm_stops_a_dds_run_and_every_node_process(tmp_path, line_reader):
    proc, _, err, summary = _stop_running(tmp_path, signal.SIGTERM, "dds", line_reader)
    assert proc.returncode == 143, err
    assert "Traceback" not in err and "flexwing: interrupted (SIGTERM) at sim time" in err
    assert bag_info(tmp_path / "bag").message_count == json.loads(summary.read_text())["messages"] > 0


def test_a_second_signal_does_not_cut_the_clean_up_short(monkeypatch):
    """While the first signal's clean-up runs (the bag closing), another one is ignored; inside
    the shield (a message being written) the first one waits until the message is whole."""
    from flexwing_ros import stopping

    previous = stopping.install()
    try:
        with pytest.raises(stopping.StopSignal) as caught:
            with stopping.shield:
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(0.01)  # the handler runs here, inside the shield: no exception yet
                written = True
        assert written and caught.value.signame == "SIGTERM"
        os.kill(os.getpid(), signal.SIGINT)  # a second one: ignored, no KeyboardInterrupt
        time.sleep(0.01)
        assert stopping.received == [signal.SIGTERM, signal.SIGINT] and stopping.exit_status() == 143
    finally:
        stopping.restore(previous)


@pytest.mark.parametrize("value", ["1e300", "-1e300", "nan", "inf", "-1", "0", "1e-300"])
def test_a_duration_no_run_can_honour_is_one_line_and_leaves_no_bag(run_cli, tmp_path, value):
    out = tmp_path / "never"
    code, _, err = run_cli("run", SMALL, f"--duration={value}", "--out", out, "-q")
    assert code == 2, err
    assert err.startswith("flexwing: error: run.") and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("make_out,expect", [
    (lambda tmp: tmp / ("x" * 300), "the name is too long"),
    (lambda tmp: (tmp / "file").write_text("") and tmp / "file" / "sub" or tmp / "file" / "sub",
     "a part of the path is a file, not a directory"),
])
def test_an_out_that_cannot_be_a_directory_is_one_line(run_cli, tmp_path, make_out, expect):
    out = make_out(tmp_path)
    code, _, err = run_cli("run", SMALL, "--out", out, "-q")
    assert code == 2 and err == f"flexwing: error: --out {out}: {expect}\n"


def test_a_run_that_failed_before_recording_says_no_bag_is_left(monkeypatch, run_cli, tmp_path):
    from flexwing_ros.nodes import tunnel

    def broken(self):
        raise RuntimeError("fan controller offline")

    monkeypatch.setattr(tunnel.TunnelNode, "start", broken)
    out = tmp_path / "never"
    code, _, err = run_cli("run", SMALL, "--out", out, "--json", tmp_path / "s.json", "-q")
    assert code == 1 and "fan controller offline" in err and not out.exists()
    assert f"stopped after 0 steps (0.000 s); nothing was recorded, so no bag is left at {out}\n" in err
    assert "is closed and holds" not in err
    assert json.loads((tmp_path / "s.json").read_text())["bag"] is None


def test_a_full_disk_still_closes_what_it_can_summarises_and_exits_2(monkeypatch, run_cli, tmp_path):
    """The bag writer fails after some messages (ENOSPC, simulated at the file write): the run
    stops, the summary says how much is in the bag and how to recover it, --json is written."""
    import errno

    from flexwing_ros import bag as bagmod

    real_write = os.write
    budget = {"chunks": 2}

    def full_after_two_chunks(fd, data):
        if recorders and fd == recorders[-1]._fd:
            if budget["chunks"] <= 0:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            budget["chunks"] -= 1
        return real_write(fd, data)

    recorders: list = []
    real_init = bagmod.BagRecorder.__init__

    def tracking_init(self, *a, **k):
        real_init(self, *a, **k)
        recorders.append(self)

    monkeypatch.setattr(bagmod.BagRecorder, "__init__", tracking_init)
    monkeypatch.setattr(bagmod.os, "write", full_after_two_chunks)
    out = tmp_path / "full"
    long_cfg = _long_config(tmp_path, duration=2.0)
    code, _, err = run_cli("run", long_cfg, "--out", out, "--json", tmp_path / "s.json", "-q")
    assert code == 2, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 2, err
    assert lines[0].startswith("stopped after ") and f"the bag {out} holds " in lines[0]
    assert f"`flexwing bag reindex {out}` on a disk with room recovers them" in lines[0]
    assert lines[1].startswith(f"flexwing: error: cannot write bag {out}: the disk is full")
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["bag"] == str(out) and summary["error"] and summary["steps"] > 0
    # what the summary says is on disk is what reindex recovers
    held = int(lines[0].split(" holds ")[1].split()[0])
    assert 0 < held <= summary["messages"]
    monkeypatch.undo()
    from flexwing_ros.bag import reindex

    assert reindex(out).messages == held


def test_replay_errors_give_the_time_in_the_bag(monkeypatch, run_cli, tmp_path):
    """The replay node runs on wall time; its failure is reported at the recorded time of the
    message it was publishing, from the start of the bag (not at an epoch 1.8e9 s)."""
    bag = tmp_path / "rec"
    code, _, err = run_cli("run", SMALL, "--out", bag, "-q")
    assert code == 0, err
    from flexwing_ros.bag import BagMessage

    real_decode = BagMessage.decode
    calls = {"n": 0}

    def corrupt_after_100(self):
        calls["n"] += 1
        if calls["n"] > 100:
            raise ValueError("corrupt payload")
        return real_decode(self)

    monkeypatch.setattr(BagMessage, "decode", corrupt_after_100)
    code, _, err = run_cli("replay", bag, "--rate", "0")
    assert code == 1, err
    line = err.strip().splitlines()[-1]
    assert "node 'replay' failed at sim time 0.0" in line and "corrupt payload" in line, line
    sim = float(line.split("sim time ")[1].split()[0])
    assert 0.0 <= sim <= 0.04  # inside the 40 ms the bag holds
