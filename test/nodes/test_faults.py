"""Faults in the tunnel graph: the bag is closed and valid, the message names the node and the time."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from flexwing_ros.bag import bag_info, read_topic
from flexwing_ros.core.aeroelastic.coupling import StructurePart

SMALL = Path(__file__).resolve().parent / "small.yaml"


def test_solver_divergence_records_up_to_the_failure_and_exits_1(monkeypatch, run_cli, tmp_path):
    real_step = StructurePart.step

    def diverging(self, state, loads, dt):
        result = real_step(self, state, loads, dt)
        if state.t > 0.0099:  # from the 6th step on, Newton "fails"
            return type(result)(result.state, False, 25, 3.0e2)
        return result

    monkeypatch.setattr(StructurePart, "step", diverging)
    out = tmp_path / "diverged"
    code, text, err = run_cli("run", SMALL, "--out", out, "--json", tmp_path / "s.json", "-q")
    assert code == 1
    assert "structure" in err and "did not converge" in err and "step 5" in err and "Traceback" not in err
    assert "sim time 0.01" in err  # the failing callback ran at /aero/loads of t = 0.010 s
    states = read_topic(out, "/wing/state")  # the bag is closed and readable
    assert [s.step for s in states] == list(range(6))
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["steps"] == 5 and summary["error"]


def test_exception_in_a_node_names_it(monkeypatch, run_cli, tmp_path):
    from flexwing_ros.nodes import sdt as sdt_node

    def broken(self, msg):
        raise ValueError("grating table corrupt")

    monkeypatch.setattr(sdt_node.SdtNode, "on_scan", broken)
    out = tmp_path / "broken"
    code, _, err = run_cli("run", SMALL, "--out", out, "-q")
    assert code == 1 and "sdt" in err and "grating table corrupt" in err
    assert bag_info(out).message_count > 0


def test_bad_config_is_a_user_error(run_cli, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(SMALL.read_text().replace("elements: 8", "elements: 0"))
    code, _, err = run_cli("run", bad, "--out", tmp_path / "x")
    assert code == 2 and "wing.elements" in err and not (tmp_path / "x").exists()


def test_existing_output_is_refused(run_cli, tmp_path):
    (tmp_path / "taken").mkdir()
    code, _, err = run_cli("run", SMALL, "--out", tmp_path / "taken")
    assert code == 2 and "exists already" in err


@pytest.mark.slow
def test_sigint_closes_the_bag(tmp_path):
    """`kill -INT` stops a run cleanly, even one started the way a script's `flexwing run ... &`
    is: with SIGINT ignored (the CLI installs its own handler, as ROS 2 tools do)."""
    long_cfg = tmp_path / "long.yaml"
    long_cfg.write_text(SMALL.read_text().replace("duration: 0.04", "duration: 30.0"))
    out = tmp_path / "interrupted"
    exe = Path(sys.executable).parent / "flexwing"
    proc = subprocess.Popen([str(exe), "run", str(long_cfg), "--out", str(out), "-q"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        # Interrupt only once steps are on disk: the recorder writes a chunk (with the schemas, a
        # few kB) every 10 ms of sim time, so a file past 2 kB holds messages. The bound is on the
        # set-up, generous for a loaded machine (a fixed sleep after the file appeared was seen to
        # interrupt a loaded run before its first message, leaving no bag by design).
        mcap = out / f"{out.name}.mcap"
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and not (mcap.exists() and mcap.stat().st_size > 2048):
            time.sleep(0.1)
        os.kill(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode != 0 and "interrupted" in err and "Traceback" not in err
    info = bag_info(out)  # metadata.yaml written: the bag was closed
    assert info.message_count > 0
    states = read_topic(out, "/wing/state")
    assert [s.step for s in states] == list(range(len(states)))
