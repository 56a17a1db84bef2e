"""Every run says which DDS domain it uses, at its start and in --json, so a user can find its topics."""

from __future__ import annotations

import json
from pathlib import Path

from flexwing_ros.transport.dds import DdsSettings
from flexwing_ros.transport.dds.domain import run_domain

SMALL = Path(__file__).resolve().parent / "small.yaml"


def test_run_domain_of_each_transport(monkeypatch):
    monkeypatch.delenv("FLEXWING_DDS_DOMAIN", raising=False)
    assert run_domain("dds", DdsSettings(domain_id=7)) == 7
    monkeypatch.setenv("FLEXWING_DDS_DOMAIN", "42")
    assert run_domain("dds", DdsSettings()) == 42
    monkeypatch.delenv("FLEXWING_DDS_DOMAIN")
    import os

    assert run_domain("dds", None) == 1 + os.getpid() % 200  # derived from this (the launcher's) process
    monkeypatch.setenv("ROS_DOMAIN_ID", "12")
    assert run_domain("ros", None) == 12
    monkeypatch.delenv("ROS_DOMAIN_ID")
    assert run_domain("ros", None) == 0  # rclpy's default
    assert run_domain("inproc", None) is None


def test_run_prints_the_domain_first_and_hands_the_launcher_that_one(monkeypatch, run_cli, tmp_path):
    """The CLI resolves the domain once, prints it before the graph starts and runs on it."""
    import flexwing_ros.tunnel_graph as tg

    monkeypatch.setenv("FLEXWING_DDS_DOMAIN", "57")
    seen = {}
    real = tg.run_tunnel

    def fake(cfg, out, *, transport, progress, dds_settings, live=None):
        seen["domain"] = dds_settings.domain_id
        return tg.RunSummary(bag=str(out), sim_time=0.0, wall_time=1.0, realtime_factor=0.0, steps=0,
                             transport=transport, messages=0, topics={}, stopped_by="duration", dds_domain_id=57)

    monkeypatch.setattr(tg, "run_tunnel", fake)
    code, out, err = run_cli("run", SMALL, "--transport", "dds", "--out", tmp_path / "b", "--json", tmp_path / "s.json")
    assert code == 0, err
    lines = out.splitlines()
    assert lines[1] == "DDS domain 57: see the topics with `ROS_DOMAIN_ID=57 ros2 topic list`"
    assert seen["domain"] == 57
    assert json.loads((tmp_path / "s.json").read_text())["dds_domain_id"] == 57
    assert real is not fake


def test_an_inproc_run_has_no_domain(small_run):
    _bag, summary = small_run
    assert summary.dds_domain_id is None and summary.as_json()["dds_domain_id"] is None
    assert summary.stopped_by == "duration"  # it reached run.duration: not a stall
