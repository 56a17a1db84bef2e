"""The dds transport: determinism against inproc, faults, dead nodes, SIGINT (loopback only)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from flexwing_ros import msgs
from flexwing_ros.errors import TransportError
from flexwing_ros.transport.runner import run_graph
from flexwing_ros.transport.toy import STD_GRAPH, TOY_GRAPH, toy_parameters

HERE = Path(__file__).resolve().parent


def per_topic(rows: list) -> dict:
    out: dict = {}
    for topic, typename, stamp, data in rows:
        out.setdefault(topic, []).append((typename, stamp, data))
    return out


@pytest.mark.slow
def test_toy_graph_is_byte_identical_on_inproc_and_dds() -> None:
    """Same graph, same seed: every topic carries the same payloads, stamps and order."""
    params = toy_parameters(steps=200, seed=7)
    a: list = []
    b: list = []
    ra = run_graph(TOY_GRAPH, "inproc", recorder=lambda *r: a.append(r), parameters=params)
    rb = run_graph(TOY_GRAPH, "dds", recorder=lambda *r: b.append(r), parameters=params)
    assert ra.reason == rb.reason == "quiescent"
    assert ra.published == rb.published == {
        "/clock": 201, "/toy/condition": 1, "/toy/state": 201, "/toy/imu": 201, "/toy/tip": 201}
    pa, pb = per_topic(a), per_topic(b)
    assert pa.keys() == pb.keys()
    for topic in pa:
        assert pa[topic] == pb[topic], topic
    # The noise is really seeded (not constant): a different seed changes the Imu payloads only.
    c: list = []
    run_graph(TOY_GRAPH, "inproc", recorder=lambda *r: c.append(r), parameters=toy_parameters(steps=200, seed=8))
    pc = per_topic(c)
    assert pc["/toy/state"] == pa["/toy/state"] and pc["/toy/imu"] != pa["/toy/imu"]


@pytest.mark.slow
def test_standard_graph_with_timers_and_duration_on_dds() -> None:
    a: list = []
    b: list = []
    params = {"std_clock": {"steps": 1000}}
    ra = run_graph(STD_GRAPH, "inproc", recorder=lambda *r: a.append(r), parameters=params, until=0.2)
    rb = run_graph(STD_GRAPH, "dds", recorder=lambda *r: b.append(r), parameters=params, until=0.2)
    assert ra.reason == rb.reason == "duration"
    assert rb.sim_time == pytest.approx(0.2, abs=1e-12)
    assert per_topic(a) == per_topic(b)
    assert len(per_topic(b)["/std/slow"]) == 5  # sim timer at 40 ms over 0..200 ms


@pytest.mark.slow
def test_node_exception_stops_the_dds_graph_naming_node_and_time() -> None:
    with pytest.raises(TransportError,
                       match=r"node 'solver' failed at sim time 0\.050000 s: RuntimeError: toy solver diverged"):
        run_graph(TOY_GRAPH, "dds", parameters=toy_parameters(steps=100, fail_at_step=5))


@pytest.mark.slow
def test_dead_node_is_detected_within_two_seconds(tmp_path) -> None:
    note = tmp_path / "died"
    with pytest.raises(TransportError, match=r"node 'solver' died \(exit code 3\) at sim time 0\.0[45]0000 s"):
        run_graph(TOY_GRAPH, "dds", parameters=toy_parameters(steps=100, exit_at_step=5, exit_note=str(note)))
    # CLOCK_MONOTONIC is system-wide: the solver wrote it just before os._exit. The launcher's
    # watch period is 50 ms; 2 s is the bound.
    assert time.monotonic() - float(note.read_text()) < 2.0


@pytest.mark.slow
def test_sigint_stops_every_node_process(line_reader) -> None:
    env = dict(os.environ, PYTHONPATH=str(HERE.parents[1]))
    proc = subprocess.Popen([sys.executable, str(HERE / "sigint_graph.py")], stdout=subprocess.PIPE,
                            text=True, env=env)
    try:
        line = line_reader(proc, 60).split()
        assert line and line[0] == "RUNNING", line
        pids = [int(p) for p in line[1:]]
        assert len(pids) == 4
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1
    assert "ERROR interrupted (SIGINT) at sim time" in out
    for pid in pids:
        assert not Path(f"/proc/{pid}").exists() or "zombie" in Path(f"/proc/{pid}/status").read_text(), pid


def test_custom_type_refused_on_ros_without_typesupport() -> None:
    from flexwing_ros.transport.ros import rclpy_available

    if rclpy_available():
        pytest.skip("rclpy is importable here; the interop test covers the ros transport")
    with pytest.raises(TransportError, match="needs rclpy"):
        run_graph(TOY_GRAPH, "ros")
    assert msgs.CUSTOM_TYPES


@pytest.mark.slow
def test_stop_predicate_on_dds() -> None:
    def until(topic, typename, stamp, data):
        return topic == "/toy/tip" and stamp >= 30_000_000

    result = run_graph(TOY_GRAPH, "dds", until=until, parameters=toy_parameters(steps=10**6))
    assert result.reason == "until"
    assert result.sim_time >= 0.03


@pytest.mark.slow
def test_a_second_graph_on_the_same_domain_is_refused(line_reader) -> None:
    """Two graphs on one domain would take each other's /clock and states, and the launcher's
    counts would never settle: a run that finds another process publishing its topics on the
    domain is refused (exit status 2) before it publishes. The other graph is played by a bare
    /clock writer that never stops (test_dds_robustness covers a real second graph)."""
    env = dict(os.environ, PYTHONPATH=str(HERE.parents[1]))  # $FLEXWING_DDS_DOMAIN: this test's
    other = subprocess.Popen([sys.executable, str(HERE / "foreign_writer.py")], stdout=subprocess.PIPE,
                             text=True, env=env)
    try:
        assert line_reader(other, 60).strip() == "WRITING"
        with pytest.raises(TransportError, match=r"another process publishes /clock on DDS domain "
                                                 + os.environ["FLEXWING_DDS_DOMAIN"] + r" \(writer ") as caught:
            run_graph(TOY_GRAPH, "dds", parameters=toy_parameters(steps=10**6), timeout=60)
        assert caught.value.exit_code == 2 and "this run stops before publishing anything" in str(caught.value)
    finally:
        other.kill()
        other.communicate()


@pytest.mark.slow
def test_keep_last_overwrites_still_end_the_graph() -> None:
    """A reliable keep-last-1 burst: the sink's reader keeps only the newest samples, so it takes
    fewer than were sent, for good. The run must end (quiescent once calm), not wait for samples
    that no longer exist; the recorder (keep-all readers) still gets them in order."""
    from flexwing_ros.transport.toy import BURST_GRAPH

    rows: list = []
    params = {"burst": {"count": 2000, "use_sim_time": False}, "burst_sink": {"use_sim_time": False}}
    result = run_graph(BURST_GRAPH, "dds", recorder=lambda *r: rows.append(r), parameters=params,
                       timeout=60)
    assert result.reason == "quiescent"
    assert result.published == {"/toy/burst": 2000}
    # 2000 samples written in one callback into a history of 1: the sink missed most of them
    assert 1 <= result.delivered < 2000
    # The recorder's reader is keep-all; only a wire loss the keep-last-1 writer cannot repair
    # could cost it a sample. What it has is in order and ends with the newest.
    xs = [msgs.deserialize(d, t).point.x for _, t, _, d in rows]
    assert 1 <= len(xs) <= 2000 and xs == sorted(set(xs)) and xs[-1] == 1999.0
    # inproc queues without bound: it delivers all of them
    every: list = []
    run_graph(BURST_GRAPH, "inproc", recorder=lambda *r: every.append(r), parameters=params)
    assert len(every) == 2000


def _child(name: str, published: dict, received: dict, timers: bool = False, busy: bool = False):
    from flexwing_ros.transport.dds import _Child
    from flexwing_ros.transport.dds.protocol import Idle

    return _Child(0, None, None, name=name, status=Idle(published, received, timers, False, 0), busy=busy)


@pytest.mark.slow
def test_a_slow_callback_is_not_a_stall() -> None:
    """Both nodes report idle, then the sink spends 2.5 s in one callback with the counts
    disagreeing (a tick published, not yet answered): longer than the 1 s stall timeout. The
    child said it was busy, so the launcher waits for it and the run ends normally."""
    from flexwing_ros.transport.dds import DdsSettings
    from flexwing_ros.transport.toy import SLOW_GRAPH

    rows: list = []
    params = {"ticker": {"use_sim_time": False, "delay": 0.3},
              "slow_sink": {"use_sim_time": False, "pause": 2.5}}
    result = run_graph(SLOW_GRAPH, "dds", recorder=lambda *r: rows.append(r), parameters=params,
                       dds_settings=DdsSettings(stall_timeout=1.0), timeout=60)
    assert result.reason == "quiescent" and result.wall_time > 2.5
    assert [r[0] for r in rows] == ["/toy/tick", "/toy/done"]


def test_quiescence_counts_and_the_stall_report() -> None:
    from flexwing_ros.transport.api import LOCKSTEP, QoSProfile
    from flexwing_ros.transport.dds import DdsSettings, _quiescent, _stall_report

    qos = {"/clock": LOCKSTEP, "/toy/state": LOCKSTEP, "/toy/last": QoSProfile(depth=1)}
    settled = [_child("clock", {"/clock": 5}, {"/toy/state": 5}),
               _child("solver", {"/toy/state": 5, "/toy/last": 9}, {"/clock": 5})]
    assert _quiescent(settled, {"/clock": 5, "/toy/state": 5, "/toy/last": 9}, qos)
    # keep-last shortfall: quiescent only when overwrites are allowed; never a surplus
    assert not _quiescent(settled, {"/clock": 5, "/toy/state": 5, "/toy/last": 4}, qos)
    assert _quiescent(settled, {"/clock": 5, "/toy/state": 5, "/toy/last": 4}, qos, overwrites=True)
    assert not _quiescent(settled, {"/clock": 5, "/toy/state": 5, "/toy/last": 10}, qos, overwrites=True)
    # a keep-all shortfall is never settled
    assert not _quiescent(settled, {"/clock": 5, "/toy/state": 4, "/toy/last": 9}, qos, overwrites=True)
    # a child at work since its last report: neither quiescent nor idle for the stall watch
    from flexwing_ros.transport.dds import _StallWatch

    working = [settled[0], _child("solver", {"/toy/state": 5, "/toy/last": 9}, {"/clock": 5}, busy=True)]
    assert not _quiescent(working, {"/clock": 5, "/toy/state": 5, "/toy/last": 9}, qos)
    watch = _StallWatch()
    watch.idle_for(working, {"/clock": 5})
    watch.since -= 100.0  # as if nothing had changed for 100 s
    assert watch.idle_for(working, {"/clock": 5}) == 0.0
    assert watch.idle_for(settled, {"/clock": 5}) == 0.0  # a change restarts the watch
    watch.since -= 100.0
    assert watch.idle_for(settled, {"/clock": 5}) > 99.0
    # a wall timer pending: not quiescent whatever the counts
    busy = [settled[0], _child("solver", {"/toy/state": 5, "/toy/last": 9}, {"/clock": 5}, timers=True)]
    assert not _quiescent(busy, {"/clock": 5, "/toy/state": 5, "/toy/last": 9}, qos)

    settings = DdsSettings(domain_id=42, stall_timeout=30)
    lost = [_child("clock", {"/clock": 5}, {"/toy/state": 4}),
            _child("solver", {"/toy/state": 5}, {"/clock": 5})]
    report = _stall_report(lost, {"/clock": 5, "/toy/state": 5}, qos, settings, 40_000_000)
    assert "stalled at sim time 0.040000 s" in report
    assert "/toy/state: published 5, recorded 5, clock 4" in report
    assert "samples lost in transport, or a node that stopped answering" in report and "/clock:" not in report
    surplus = _stall_report(settled, {"/clock": 7, "/toy/state": 5, "/toy/last": 9}, qos, settings, 0)
    assert "/clock: published 5, recorded 7" in surplus
    assert "another process is publishing on DDS domain 42" in surplus


def test_a_reader_that_may_drop_is_not_held_to_the_count() -> None:
    """A keep-all writer read by a best-effort or keep-last subscriber: that reader's count may
    fall short once calm, never before (the sample may be in flight); a keep-all reader's may not."""
    from flexwing_ros.transport.api import LOCKSTEP, SENSOR_DATA, QoSProfile
    from flexwing_ros.transport.dds import _quiescent

    qos = {"/toy/state": LOCKSTEP}
    writer = _child("solver", {"/toy/state": 5}, {})

    def reader(qos_of_reader, got):
        child = _child("sink", {}, {"/toy/state": got})
        child.endpoints = {"subscribes": [("/toy/state", "flexwing_msgs/msg/BeamState", qos_of_reader)]}
        return child

    own = {"/toy/state": 5}
    assert not _quiescent([writer, reader(SENSOR_DATA, 2)], own, qos)
    assert _quiescent([writer, reader(SENSOR_DATA, 2)], own, qos, overwrites=True)
    assert _quiescent([writer, reader(SENSOR_DATA, 5)], own, qos)
    assert not _quiescent([writer, reader(QoSProfile(depth=1), 2)], own, qos)
    assert _quiescent([writer, reader(QoSProfile(depth=1), 2)], own, qos, overwrites=True)
    assert not _quiescent([writer, reader(LOCKSTEP, 2)], own, qos, overwrites=True)
    assert not _quiescent([writer, reader(QoSProfile(depth=1), 7)], own, qos, overwrites=True)
