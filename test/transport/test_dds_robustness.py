"""The dds launcher against a node that stops answering (SIGSTOP, a callback that never ends)
and against a second graph on its domain."""

from __future__ import annotations

import multiprocessing
import os
import signal
import time
from pathlib import Path

import pytest

from flexwing_ros.errors import TransportError
from flexwing_ros.transport.runner import run_graph
from flexwing_ros.transport.toy import TOY_GRAPH, toy_parameters

HERE = Path(__file__).resolve().parent


def node_pids() -> dict[str, int]:
    """Node name -> pid of this process's running dds node processes (each names itself fw-<node>)."""
    pids = {}
    for proc in multiprocessing.active_children():
        try:
            comm = Path(f"/proc/{proc.pid}/comm").read_text().strip()
        except OSError:
            continue
        if comm.startswith("fw-"):
            pids[comm[3:]] = proc.pid
    return pids


class PauseNode:
    """A recorder that keeps every message and, at the first one stamped at or after `at_ns`,
    sends SIGSTOP to one node process (then runs `during()`, with the graph held, and sends
    SIGCONT after `resume_after` s from a timer, or never). Deterministic: it fires on the
    graph's own messages, whatever the machine's speed."""

    def __init__(self, node: str, at_ns: int = 100_000_000, resume_after: float | None = None,
                 during=None) -> None:
        self.node, self.at_ns, self.resume_after, self.during = node, at_ns, resume_after, during
        self.rows: list = []
        self.pid: int | None = None
        self.stopped_at: float | None = None
        self._timer = None

    def __call__(self, topic, typename, stamp, data) -> None:
        self.rows.append((topic, typename, stamp, data))
        if self.pid is None and stamp >= self.at_ns:
            self.pid = node_pids()[self.node]
            os.kill(self.pid, signal.SIGSTOP)
            self.stopped_at = time.monotonic()
            if self.resume_after is not None:
                import threading

                self._timer = threading.Timer(self.resume_after, self.release)
                self._timer.start()
            if self.during is not None:
                self.during()

    def release(self) -> None:
        if self.pid is not None:
            try:
                os.kill(self.pid, signal.SIGCONT)
            except ProcessLookupError:
                pass

    def close(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
        self.release()


def by_topic(rows: list) -> dict:
    return {t: [(s, d) for tt, _, s, d in rows if tt == t] for t in {r[0] for r in rows}}


@pytest.mark.slow
def test_a_stopped_node_fails_the_run_naming_it_after_node_timeout() -> None:
    from flexwing_ros.transport.dds import DdsSettings

    stopper = PauseNode("solver")
    t0 = time.monotonic()
    try:
        with pytest.raises(TransportError, match=r"node 'solver' has not answered for 2\.\d s at sim time \d+\.\d{6} s "
                                                 r"\(run\.dds\.node_timeout is 2 s\)") as caught:
            run_graph(TOY_GRAPH, "dds", parameters=toy_parameters(steps=10**7), recorder=stopper,
                      dds_settings=DdsSettings(node_timeout=2.0), timeout=120)
    finally:
        stopper.close()
    assert "\n" not in str(caught.value)
    # the bound is wall time since the node's last word, not since the run started: it fires
    # 2 s (plus a watch period and the others' stop) after the SIGSTOP, wherever the run was
    assert stopper.stopped_at is not None and time.monotonic() - stopper.stopped_at < 2.0 + 10.0
    assert time.monotonic() - t0 > 2.0
    assert not Path(f"/proc/{stopper.pid}").exists() or "zombie" in Path(f"/proc/{stopper.pid}/status").read_text()


@pytest.mark.slow
def test_a_node_stopped_then_continued_lets_the_graph_finish() -> None:
    """SIGSTOP for longer than DDS's participant lease (10 s by default, after which the other
    participants forget a silent one), then SIGCONT: the graph resumes and ends with every
    message, the same as inproc."""
    from flexwing_ros.transport.dds import DdsSettings

    stopper = PauseNode("solver", resume_after=12.0)
    params = toy_parameters(steps=400, seed=5)
    try:
        result = run_graph(TOY_GRAPH, "dds", parameters=params, recorder=stopper,
                           dds_settings=DdsSettings(node_timeout=60.0), timeout=120)
    finally:
        stopper.close()
    assert stopper.pid is not None and result.reason == "quiescent"
    assert result.wall_time > 12.0
    ref: list = []
    run_graph(TOY_GRAPH, "inproc", parameters=params, recorder=lambda *r: ref.append(r))
    assert by_topic(stopper.rows) == by_topic(ref)


def _child(name: str, published: dict, received: dict, busy: bool = False, heard: float = 0.0):
    from flexwing_ros.transport.dds import _Child
    from flexwing_ros.transport.dds.protocol import Idle

    class Proc:
        pid = 4242

    return _Child(0, Proc(), None, name=name, status=Idle(published, received, False, False, 0),
                  busy=busy, heard=heard)


def test_node_timeout_counts_from_the_last_word_or_from_when_work_arrived() -> None:
    from flexwing_ros.transport.api import LOCKSTEP, QoSProfile
    from flexwing_ros.transport.dds import DdsSettings, _check_answering
    from flexwing_ros.transport.dds.protocol import Idle

    settings = DdsSettings(node_timeout=30.0)
    qos = {"/clock": LOCKSTEP, "/toy/state": LOCKSTEP, "/toy/last": QoSProfile(depth=1)}
    clock = _child("clock", {"/clock": 5}, {"/toy/state": 5}, heard=0.0)
    solver = _child("solver", {"/toy/state": 5, "/toy/last": 9}, {"/clock": 5}, heard=0.0)
    # both idle, counts met: silence is not a hang, however long
    _check_answering([clock, solver], qos, settings, 0, now=1000.0)
    # a busy node silent for 31 s fails the run, naming it and the sim time
    solver.busy, solver.heard = True, 1000.0
    _check_answering([clock, solver], qos, settings, 0, now=1029.0)
    with pytest.raises(TransportError, match=r"node 'solver' has not answered for 31\.0 s at sim time 0\.050000 s"):
        _check_answering([clock, solver], qos, settings, 50_000_000, now=1031.0)
    # an idle node that has since been sent work (a lock-step sample beyond its reported count)
    # owes it from when the launcher learnt of it, not from its last report long ago
    solver.busy, solver.heard = False, 0.0
    sink = _child("sink", {}, {"/toy/state": 5}, heard=0.0)
    clock.status = Idle({"/clock": 5}, {"/toy/state": 5}, False, False, 0)
    solver.status = Idle({"/toy/state": 6, "/toy/last": 9}, {"/clock": 5}, False, False, 0)
    _check_answering([clock, solver, sink], qos, settings, 0, now=2000.0)  # sink and clock owe /toy/state 6
    _check_answering([clock, solver, sink], qos, settings, 0, now=2029.0)
    sink.heard = 2029.5  # the sink answers; the clock does not
    with pytest.raises(TransportError, match="node 'clock' has not answered for 31.0 s"):
        _check_answering([clock, solver, sink], qos, settings, 0, now=2031.0)
    # two nodes past the timeout: the one silent longest is named (a writer to a stopped reader
    # blocks and falls silent after it), whatever their order
    sink.heard, clock.heard = 2000.0, 2003.0
    for order in ([clock, solver, sink], [sink, solver, clock]):
        with pytest.raises(TransportError, match="node 'sink' has not answered for 35.0 s"):
            _check_answering(order, qos, settings, 0, now=2035.0)
    # a keep-last shortfall may be a drop: it is not owed work
    late = _child("late", {}, {"/toy/last": 3}, heard=0.0)
    late.endpoints = {"subscribes": [("/toy/last", "t", QoSProfile(depth=1))]}
    _check_answering([late, _child("solver", {"/toy/last": 9}, {}, heard=1e9)], qos, settings, 0, now=1e9)


def descendants_named(root: int) -> dict[str, int]:
    """Node name -> pid among the descendants of `root` (a /proc scan: dds node processes name
    themselves fw-<node>; they are children of the forkserver, itself a child of the launcher)."""
    parent, comm = {}, {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        name_end = stat.rindex(")")
        parent[int(entry.name)] = int(stat[name_end + 2:].split()[1])
        comm[int(entry.name)] = stat[stat.index("(") + 1:name_end]
    found = {}
    for pid in parent:
        p = pid
        while p in parent and p != root and p > 1:
            p = parent[p]
        if p == root and comm[pid].startswith("fw-"):
            found[comm[pid][3:]] = pid
    return found


LOOP = "nodes 'tunnel', 'gust_generator', 'aero', 'structure' (one process) have"


@pytest.mark.slow
@pytest.mark.parametrize("process, containers, named", [
    ("tunnel+3", None, LOOP),  # the default: the coupled loop composed in one process
    ("sdt", "[]", "node 'sdt' has"),  # a process per node
])
def test_flexwing_run_fails_in_one_line_when_a_node_process_is_stopped(tmp_path, line_reader, process, containers,
                                                                       named):
    """SIGSTOP on the process of the aero node (in the lock step: the graph waits for it; by
    default it runs the whole coupled loop) or on the SDT's own (a sink: the graph goes on
    without it): beyond run.dds.node_timeout the run fails naming the process's node(s) and the
    sim time, exit 1 (the graph failed, not the user's input), the bag closed."""
    import json
    import select
    import subprocess
    import sys

    from flexwing_ros.bag import bag_info

    small = HERE.parent / "nodes" / "small.yaml"
    cfg = tmp_path / "hang.yaml"
    cfg.write_text(small.read_text().replace("run: {duration: 0.04, dt: 0.002, seed: 3}",
                                             "run: {duration: 30.0, dt: 0.002, seed: 3, dds: {node_timeout: 2"
                                             + (f", containers: {containers}" if containers else "") + "}}"))
    out = tmp_path / "bag"
    proc = subprocess.Popen([str(Path(sys.executable).parent / "flexwing"), "run", str(cfg), "--transport", "dds",
                             "--out", str(out), "--json", str(tmp_path / "s.json")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    stopped = None
    try:
        assert line_reader(proc, 60).startswith("running ")
        # A bound on the set-up (process start, static equilibrium), not on the behaviour under
        # test: generous, since a loaded 2-core machine was seen to need more than 120 s.
        deadline = time.monotonic() + 300
        while True:  # the progress line (every 5 s off a terminal) shows simulated time: running
            ready, _, _ = select.select([proc.stderr], [], [], max(0.0, deadline - time.monotonic()))
            assert ready and proc.poll() is None, "no progress within 300 s"
            line = proc.stderr.readline()
            if line.startswith("sim ") and float(line.split()[1]) > 0:
                break
        pids = descendants_named(proc.pid)
        stopped = pids[process]
        os.kill(stopped, signal.SIGSTOP)
        _, err = proc.communicate(timeout=60)
    finally:
        if stopped is not None:
            try:
                os.kill(stopped, signal.SIGCONT)
            except ProcessLookupError:
                pass
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 1, err
    lines = err.strip().splitlines()
    assert "Traceback" not in err
    assert lines[-1].startswith(f"flexwing: error: {named} not answered for 2.") and "at sim time" in lines[-1]
    assert lines[-2].startswith("stopped after ") and "is closed and holds" in lines[-2]
    assert bag_info(out).message_count == json.loads((tmp_path / "s.json").read_text())["messages"] > 0
    for pid in pids.values():  # every node process is gone
        assert not Path(f"/proc/{pid}").exists() or "zombie" in Path(f"/proc/{pid}/status").read_text(), pid


@pytest.mark.slow
def test_a_second_graph_is_refused_before_it_publishes_and_the_running_one_goes_on(line_reader, caplog):
    """Graph A runs (held by a SIGSTOP on its solver so that the newcomer surely meets it). Graph B
    starts on the same domain: refused in one line, exit 2, told to choose another domain, and
    nothing it could publish reaches A (A logs no foreign writer). Then a bare writer publishes
    /clock into A's domain: A ignores its samples (logged once) and ends with the same payloads
    as inproc."""
    import logging
    import subprocess
    import sys

    from flexwing_ros.transport.dds import DdsSettings

    env = dict(os.environ, PYTHONPATH=str(HERE.parents[1]))  # $FLEXWING_DDS_DOMAIN: this test's
    domain = os.environ["FLEXWING_DDS_DOMAIN"]
    seen: dict = {}
    others: list = []

    def newcomer_then_foreign_writer() -> None:
        b = subprocess.run([sys.executable, str(HERE / "second_graph.py")], capture_output=True, text=True,
                           env=env, timeout=120)
        seen["b"] = b
        seen["foreign_before_writer"] = [r.getMessage() for r in caplog.records if "another process" in r.getMessage()]
        w = subprocess.Popen([sys.executable, str(HERE / "foreign_writer.py")], stdout=subprocess.PIPE, text=True,
                             env=env)
        others.append(w)
        assert line_reader(w, 60).strip() == "WRITING"
        time.sleep(0.5)  # its 20 ms /clock samples reach A's readers while A is held

    pause = PauseNode("solver", resume_after=None, during=newcomer_then_foreign_writer)
    params = toy_parameters(steps=300, seed=9)
    caplog.set_level(logging.WARNING, logger="flexwing_ros.transport.dds")

    def during_then_resume() -> None:
        try:
            newcomer_then_foreign_writer()
        finally:
            pause.release()

    pause.during = during_then_resume
    try:
        result = run_graph(TOY_GRAPH, "dds", parameters=params, recorder=pause,
                           dds_settings=DdsSettings(node_timeout=120.0), timeout=240)
    finally:
        pause.close()
        for w in others:
            w.kill()
            w.communicate()
    b = seen["b"]
    assert b.returncode == 2, b.stderr
    assert "RAN" not in b.stdout and "Traceback" not in b.stderr
    line = b.stderr.strip()
    assert "\n" not in line
    assert line.startswith(f"flexwing: error: DDS domain {domain} is in use by another flexwing graph (launcher pid {os.getpid()})")
    assert ", so this run stops before publishing anything; give it a domain of its own (run.dds.domain_id in " \
           "the config, or $FLEXWING_DDS_DOMAIN), e.g. " in line
    suggested = int(line.rsplit("e.g. ", 1)[1])
    assert suggested != int(domain) and 0 <= suggested <= 232
    assert seen["foreign_before_writer"] == []  # the newcomer's nodes never published
    warned = [r.getMessage() for r in caplog.records if "another process publishes" in r.getMessage()]
    assert len(warned) == 1 and warned[0].startswith("another process publishes /clock on this graph's DDS domain")
    assert result.reason == "quiescent"
    ref: list = []
    reference = run_graph(TOY_GRAPH, "inproc", parameters=params, recorder=lambda *r: ref.append(r))
    assert result.published == reference.published
    assert by_topic(pause.rows) == by_topic(ref)
