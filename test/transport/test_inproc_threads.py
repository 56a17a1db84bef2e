"""inproc on two threads: the instruments on a worker, the same bag, order and failures as on one."""

from __future__ import annotations

import threading
from pathlib import Path

import pytest

from flexwing_ros import msgs
from flexwing_ros.bag import read_messages
from flexwing_ros.config import config_from_dict, load_config, to_dict
from flexwing_ros.errors import ConfigError, FlexwingError
from flexwing_ros.transport import LOCKSTEP, Node, run_graph
from flexwing_ros.tunnel_graph import run_tunnel

SMALL = Path(__file__).resolve().parents[1] / "nodes" / "small.yaml"
STATE = "flexwing_msgs/msg/BeamState"
CLOCK = "rosgraph_msgs/msg/Clock"


def _mcap(bag: Path) -> bytes:
    return next(bag.glob("*.mcap")).read_bytes()


class ThreadProbe(Node):
    """A sink node (reads /wing/state, publishes nothing) noting the thread of its callbacks."""

    seen: set[int] = set()

    def __init__(self, context):
        super().__init__("thread_probe", context)
        self.create_subscription(STATE, "/wing/state", self.on_state, LOCKSTEP)

    def on_state(self, msg):
        ThreadProbe.seen.add(threading.get_ident())


def _run(tmp: Path, name: str, threads: int, **kw):
    ThreadProbe.seen = set()
    summary = run_tunnel(load_config(SMALL), tmp / name, inproc_threads=threads,
                         extra_factories=[ThreadProbe], **kw)
    return summary, set(ThreadProbe.seen)


def test_two_threads_record_the_bag_of_one_thread_byte_for_byte(tmp_path):
    one, seen1 = _run(tmp_path, "one", 1)
    two, seen2 = _run(tmp_path, "two", 2)
    assert seen1 == {threading.get_ident()}
    assert seen2 and threading.get_ident() not in seen2, "the sink nodes did not run on the worker"
    assert _mcap(tmp_path / "one") == _mcap(tmp_path / "two")
    assert (one.steps, one.messages, one.topics) == (two.steps, two.messages, two.topics)
    assert one.steps == 20 and one.topics["/sdt/tip"] == 21


class FailingProbe(Node):
    """A sink node that fails on the state of step 7."""

    def __init__(self, context):
        super().__init__("failing_probe", context)
        self.create_subscription(STATE, "/wing/state", self.on_state, LOCKSTEP)

    def on_state(self, msg):
        if msg.step == 7:
            raise ValueError("probe broke")


def _failure(tmp: Path, name: str, threads: int, **kw) -> tuple[str, object]:
    with pytest.raises(FlexwingError) as info:
        run_tunnel(load_config(SMALL), tmp / name, inproc_threads=threads, **kw)
    return str(info.value), info.value.summary  # type: ignore[attr-defined]


@pytest.mark.parametrize("where", ["probe", "sdt"])
def test_a_failure_on_the_worker_ends_the_run_as_on_one_thread(where, tmp_path, monkeypatch):
    if where == "sdt":
        from flexwing_ros.nodes.sdt import SdtNode

        real = SdtNode.on_scan

        def broken(self, msg):
            if msgs.stamp_seconds(msg.header.stamp) > 0.0119:
                raise ValueError("grating table corrupt")
            real(self, msg)

        monkeypatch.setattr(SdtNode, "on_scan", broken)
        kw = {}
    else:
        kw = {"extra_factories": [FailingProbe]}
    err1, s1 = _failure(tmp_path, "one", 1, **kw)
    err2, s2 = _failure(tmp_path, "two", 2, **kw)
    node = "sdt" if where == "sdt" else "failing_probe"
    assert f"node '{node}' failed at sim time" in err1
    assert err1 == err2  # the node, its sim time and the error
    assert (s1.steps, s1.messages, s1.topics) == (s2.steps, s2.messages, s2.topics)
    assert _mcap(tmp_path / "one") == _mcap(tmp_path / "two")  # both bags closed, the same records
    states = [m for m in read_messages(tmp_path / "two") if m.topic == "/wing/state"]
    assert len(states) == s2.steps + 1 and s2.steps < 20


def test_a_main_thread_failure_after_worker_records_keeps_them(tmp_path, monkeypatch):
    """The structure fails with the worker busy: the instruments' records the serial order puts
    before the failure are in the bag, as on one thread."""
    from flexwing_ros.core.aeroelastic.coupling import StructurePart

    real = StructurePart.step

    def diverging(self, state, loads, dt):
        result = real(self, state, loads, dt)
        return type(result)(result.state, False, 25, 3.0e2) if state.t > 0.0099 else result

    monkeypatch.setattr(StructurePart, "step", diverging)
    err1, s1 = _failure(tmp_path, "one", 1)
    err2, s2 = _failure(tmp_path, "two", 2)
    assert "did not converge" in err1 and err1 == err2
    assert (s1.steps, s1.topics) == (s2.steps, s2.topics) and s1.topics.get("/sdt/tip")
    assert _mcap(tmp_path / "one") == _mcap(tmp_path / "two")


# --- the executor on a toy graph -------------------------------------------------------------

class Ticker(Node):
    """The main-thread driver: /clock 1..n ms, one per /tick/echo (a loop the sinks are not in)."""

    def __init__(self, context, n=30):
        super().__init__("ticker", context)
        self.n = n
        self.clock = self.create_publisher(CLOCK, "/clock", LOCKSTEP)
        self.create_subscription(CLOCK, "/clock", self.on_clock, LOCKSTEP)

    def start(self):
        self._tick(1)

    def _tick(self, k):
        self.clock.publish(msgs.make(CLOCK, clock=msgs.time_msg(k * 1e-3)))

    def on_clock(self, msg):
        k = round(msgs.time_to_ns(msg.clock) / 1e6)
        if k < self.n:
            self._tick(k + 1)


class Relay(Node):
    """A sink that republishes /clock as a header-stamped message to another sink."""

    log: list[tuple[str, int, int]] = []

    def __init__(self, context):
        super().__init__("relay", context)
        self.pub = self.create_publisher("geometry_msgs/msg/PointStamped", "/relay", LOCKSTEP)
        self.create_subscription(CLOCK, "/clock", self.on_clock, LOCKSTEP)

    def on_clock(self, msg):
        ns = msgs.time_to_ns(msg.clock)
        Relay.log.append(("relay", ns, self.get_clock().now().nanoseconds))
        self.pub.publish(msgs.make("geometry_msgs/msg/PointStamped", header=msgs.header(ns * 1e-9, "x")))


class Leaf(Node):
    def __init__(self, context):
        super().__init__("leaf", context)
        self.create_subscription("geometry_msgs/msg/PointStamped", "/relay", self.on_point, LOCKSTEP)

    def on_point(self, msg):
        Relay.log.append(("leaf", msgs.time_to_ns(msg.header.stamp), self.get_clock().now().nanoseconds))
        if msgs.time_to_ns(msg.header.stamp) == Leaf.fail_at:
            raise RuntimeError("leaf broke")

    fail_at = -1


def _toy(threads: int, fail_at: int = -1):
    Relay.log, Leaf.fail_at = [], fail_at
    records: list[tuple[str, int, bytes]] = []
    try:
        result = run_graph([Ticker, Relay, Leaf], recorder=lambda t, ty, s, d: records.append((t, s, d)),
                           threads=threads)
        error = None
    except FlexwingError as exc:
        result, error = None, str(exc)
    return result, error, records, list(Relay.log)


def test_the_toy_graph_runs_its_sinks_on_the_worker_in_the_serial_order():
    r1, e1, rec1, log1 = _toy(1)
    r2, e2, rec2, log2 = _toy(2)
    assert e1 is e2 is None and (r1.threads, r2.threads) == (1, 2)
    assert rec1 == rec2 and len(rec1) == 30 * 2  # every record in the same place
    assert log1 == log2  # every sink callback, with the sink's own clock, in the same order
    assert (r1.published, r1.delivered) == (r2.published, r2.delivered)


def test_the_toy_graph_fails_on_the_worker_as_on_one_thread():
    _, e1, rec1, log1 = _toy(1, fail_at=17_000_000)
    _, e2, rec2, log2 = _toy(2, fail_at=17_000_000)
    assert e1 is not None and "node 'leaf' failed at sim time" in e1 and "leaf broke" in e1
    assert e1 == e2 and rec1 == rec2 and log1 == log2


def test_inproc_threads_is_a_config_key(tmp_path):
    data = to_dict(load_config(SMALL))
    assert data["run"]["inproc_threads"] is None  # one thread: the faster on the tunnel graph
    data["run"]["inproc_threads"] = 3
    with pytest.raises(ConfigError, match="run.inproc_threads"):
        config_from_dict(data)
    data["run"]["inproc_threads"] = 2
    assert config_from_dict(data).run.inproc_threads == 2
