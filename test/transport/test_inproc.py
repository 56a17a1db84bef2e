"""The Node API and the inproc executor: order, time, parameters, stop conditions, faults."""

from __future__ import annotations

import pytest

from flexwing_ros import msgs
from flexwing_ros.errors import TransportError
from flexwing_ros.transport import (
    LOCKSTEP,
    SENSOR_DATA,
    History,
    Node,
    QoSProfile,
    Reliability,
    Time,
    run_graph,
)
from flexwing_ros.transport.api import Timer, typename_of
from flexwing_ros.transport.toy import TOY_GRAPH, toy_parameters

CLOCK = "rosgraph_msgs/msg/Clock"
POINT = "geometry_msgs/msg/PointStamped"


def clock_msg(ns: int):
    return msgs.make(CLOCK, clock=msgs.time_msg(ns * 1e-9))


def point(t: float, x: float = 0.0):
    return msgs.make(POINT, header=msgs.header(t), point=msgs.make("geometry_msgs/msg/Point", x=x))


class Ticker(Node):
    """Publishes /clock 0, 10 ms, ... up to `steps` ticks, one per /ack."""

    def __init__(self, context, steps: int = 5) -> None:
        super().__init__("ticker", context)
        self.steps = self.declare_parameter("steps", steps).value
        self.pub = self.create_publisher(CLOCK, "/clock")
        self.create_subscription(POINT, "/ack", self.on_ack)
        self.n = 0

    def start(self) -> None:
        self.pub.publish(clock_msg(0))

    def on_ack(self, msg) -> None:
        if self.n < self.steps:
            self.n += 1
            self.pub.publish(clock_msg(self.n * 10_000_000))


class Acker(Node):
    def __init__(self, context, name: str = "acker", log: list | None = None, fail_at_ns: int = -1) -> None:
        super().__init__(name, context)
        self.log = log if log is not None else []
        self.fail_at_ns = fail_at_ns
        self.pub = self.create_publisher(POINT, "/ack")
        self.create_subscription(CLOCK, "/clock", self.on_clock)

    def on_clock(self, msg) -> None:
        now = self.get_clock().now().nanoseconds
        self.log.append((self.get_name(), now))
        if now == self.fail_at_ns:
            raise ValueError("boom")
        self.pub.publish(point(now * 1e-9))


def test_qos_and_types() -> None:
    assert LOCKSTEP.reliability is Reliability.RELIABLE and LOCKSTEP.history is History.KEEP_ALL
    assert SENSOR_DATA.reliability is Reliability.BEST_EFFORT
    with pytest.raises(ValueError, match="depth"):
        QoSProfile(depth=0)
    assert typename_of(msgs.msg_class("sensor_msgs/msg/Imu")) == "sensor_msgs/msg/Imu"
    with pytest.raises(TypeError, match="unknown message type"):
        typename_of("nope/msg/Nope")
    t = Time(1_500_000_001)
    assert t.seconds_nanoseconds() == (1, 500_000_001)
    assert Time.from_msg(t.to_msg()) == t


def test_fifo_order_clock_and_parameters() -> None:
    """Deliveries are FIFO over the graph in factory order; node clocks follow /clock."""
    log: list = []
    result = run_graph(
        [Ticker, lambda c: Acker(c, "a", log), lambda c: Acker(c, "b", log)],
        parameters={"ticker": {"steps": 3}},
    )
    # Both ackers answer each tick; the ticker advances on the first ack, and the second ack
    # of the same tick is delivered (FIFO) before the next /clock reaches anyone: the 4 ticks
    # each reach a then b, in order.
    assert log == [(n, t) for t in (0, 10_000_000, 20_000_000, 30_000_000) for n in ("a", "b")]
    assert result.reason == "quiescent"
    assert result.published == {"/clock": 4, "/ack": 8}
    assert result.sim_time == pytest.approx(0.03, abs=1e-12)


def test_duplicate_names_and_type_conflicts() -> None:
    with pytest.raises(TransportError, match="two nodes are named 'a'"):
        run_graph([lambda c: Acker(c, "a"), lambda c: Acker(c, "a")])

    class Wrong(Node):
        def __init__(self, context) -> None:
            super().__init__("wrong", context)
            self.create_publisher(POINT, "/clock")

    with pytest.raises(TransportError, match="/clock carries rosgraph_msgs/msg/Clock"):
        run_graph([Wrong])


def test_publish_outside_callbacks_is_refused() -> None:
    class Eager(Node):
        def __init__(self, context) -> None:
            super().__init__("eager", context)
            self.create_publisher(CLOCK, "/clock").publish(clock_msg(0))

    with pytest.raises(TransportError, match="before the graph started"):
        run_graph([Eager])


def test_duration_gates_the_clock() -> None:
    """until=T: no /clock beyond T is published; the graph drains and stops ("duration")."""
    rows: list = []
    result = run_graph([lambda c: Ticker(c, steps=100), Acker], until=0.025,
                       recorder=lambda *row: rows.append(row))
    clocks = [r[2] for r in rows if r[0] == "/clock"]
    assert clocks == [0, 10_000_000, 20_000_000]
    assert result.reason == "duration"
    # The tick at 20 ms is answered (drained) even though the next tick is held back.
    assert [r[2] for r in rows if r[0] == "/ack"] == clocks


def test_predicate_stops_immediately() -> None:
    seen: list = []

    def until(topic, typename, stamp, data):
        seen.append(topic)
        return topic == "/ack" and stamp >= 20_000_000

    result = run_graph([lambda c: Ticker(c, steps=100), Acker], until=until)
    assert result.reason == "until"
    assert result.sim_time == pytest.approx(0.02, abs=1e-12)
    assert seen[-1] == "/ack"


def test_recorder_gets_every_message_as_cdr() -> None:
    rows: list = []
    result = run_graph(TOY_GRAPH, recorder=lambda *row: rows.append(row),
                       parameters=toy_parameters(steps=10))
    assert len(rows) == sum(result.published.values()) == 1 + 4 * 11
    for _, typename, stamp, data in rows:
        msg = msgs.deserialize(data, typename)
        assert msgs.serialize(msg, typename) == data
        if typename == CLOCK:
            assert stamp == msgs.time_to_ns(msg.clock)
        else:
            assert stamp == msgs.time_to_ns(msg.header.stamp)


def test_sim_timers_follow_the_clock() -> None:
    fired: list = []

    class Sampler(Node):
        def __init__(self, context) -> None:
            super().__init__("sampler", context)
            self.create_timer(0.025, lambda: fired.append(self.get_clock().now().nanoseconds))

    run_graph([lambda c: Ticker(c, steps=10), Acker, Sampler])
    # Period 25 ms on a 10 ms clock: due at 25, 50, 75, 100 ms -> fires on the first tick at
    # or after each deadline, once per clock jump (rclpy's behaviour).
    assert fired == [30_000_000, 50_000_000, 80_000_000, 100_000_000]


def test_timer_advance_skips_missed_periods() -> None:
    class Dummy:
        def get_clock(self):
            class C:
                def now(self):
                    return Time(0)
            return C()

    timer = Timer(Dummy(), 0.01, lambda: None)
    assert timer.next_ns == 10_000_000
    timer.advance(35_000_000)
    assert timer.next_ns == 40_000_000
    with pytest.raises(ValueError, match="period"):
        Timer(Dummy(), 0.0, lambda: None)


def test_node_exception_names_node_and_sim_time() -> None:
    with pytest.raises(TransportError, match=r"node 'a' failed at sim time 0\.020000 s: ValueError: boom"):
        run_graph([lambda c: Ticker(c, steps=10), lambda c: Acker(c, "a", fail_at_ns=20_000_000)])


def test_sigint_names_node_and_sim_time() -> None:
    class Interrupted(Acker):
        def on_clock(self, msg) -> None:
            if msgs.time_to_ns(msg.clock) == 30_000_000:
                raise KeyboardInterrupt
            super().on_clock(msg)

    with pytest.raises(TransportError, match=r"interrupted \(SIGINT\) in node 'acker' at sim time 0\.030000 s"):
        run_graph([lambda c: Ticker(c, steps=10), Interrupted])


def test_parameters_and_logger() -> None:
    captured: dict = {}

    class P(Node):
        def __init__(self, context) -> None:
            super().__init__("p", context)
            self.declare_parameter("gain", 1.0)
            self.declare_parameter("name", "x")
            captured["gain"] = self.get_parameter("gain").value
            captured["name"] = self.get_parameter("name").value
            captured["sim"] = self.get_parameter("use_sim_time").value
            self.get_logger().warn("logger has rclpy's warn")
            with pytest.raises(ValueError, match="declared twice"):
                self.declare_parameter("gain", 2.0)
            with pytest.raises(ValueError, match="no declared parameter"):
                self.get_parameter("missing")

    run_graph([P], parameters={"p": {"gain": 3.5}})
    assert captured == {"gain": 3.5, "name": "x", "sim": True}


def test_exact_time_synchronizer() -> None:
    from flexwing_ros.transport.sync import ExactTimeSynchronizer

    pairs: list = []

    class Source(Node):
        def __init__(self, context) -> None:
            super().__init__("source", context)
            self.a = self.create_publisher(POINT, "/a")
            self.b = self.create_publisher(POINT, "/b")

        def start(self) -> None:
            # /b misses stamp 2 and sends stamp 1 late: 1 and 3 pair, 2 is dropped.
            self.a.publish(point(1.0, 10))
            self.a.publish(point(2.0, 20))
            self.b.publish(point(1.0, 11))
            self.a.publish(point(3.0, 30))
            self.b.publish(point(3.0, 31))

    class Pairer(Node):
        def __init__(self, context) -> None:
            super().__init__("pairer", context)
            self.sync = ExactTimeSynchronizer(self, [(POINT, "/a"), (POINT, "/b")],
                                              lambda a, b: pairs.append((a.point.x, b.point.x)))

    graph = run_graph([Source, Pairer])
    assert graph.reason == "quiescent"
    assert pairs == [(10, 11), (30, 31)]


@pytest.mark.parametrize("lossy", [False, True])
def test_a_lagging_topic_loses_no_stamp_on_the_lockstep_qos(lossy: bool, caplog) -> None:
    """/b lags /a by 250 stamps (an observer's topic on a busy host). On the lock-step QoS
    (reliable, keep-all: the transport loses nothing) every stamp still pairs. On keep-last only
    the newest LOSSY_QUEUE pending stamps are kept, and the first drop is logged (never silent)."""
    import logging

    from flexwing_ros.transport.api import LOCKSTEP, QoSProfile
    from flexwing_ros.transport.sync import LOSSY_QUEUE, ExactTimeSynchronizer

    n, lag = 400, 250
    assert lag > LOSSY_QUEUE  # so the bounded queue would drop
    qos = QoSProfile(depth=n + 1) if lossy else LOCKSTEP  # keep-last, deep enough that DDS keeps all
    pairs: list = []
    syncs: list = []

    class Source(Node):
        def __init__(self, context) -> None:
            super().__init__("source", context)
            self.a = self.create_publisher(POINT, "/a", qos)
            self.b = self.create_publisher(POINT, "/b", qos)

        def start(self) -> None:
            for k in range(n + lag):
                if k < n:
                    self.a.publish(point(k * 1e-3, k))
                if k >= lag:
                    self.b.publish(point((k - lag) * 1e-3, k - lag))

    class Pairer(Node):
        def __init__(self, context) -> None:
            super().__init__("pairer", context)
            syncs.append(ExactTimeSynchronizer(self, [(POINT, "/a"), (POINT, "/b")],
                                               lambda a, b: pairs.append((a.point.x, b.point.x)), qos=qos))

    caplog.set_level(logging.WARNING)
    assert run_graph([Source, Pairer]).reason == "quiescent"
    warned = [r.getMessage() for r in caplog.records if "synchronizer dropped" in r.getMessage()]
    if lossy:
        # /b's stamps reach a queue that has already dropped their /a partners
        assert syncs[0].dropped > 0 and len(pairs) < n and all(a == b for a, b in pairs)
        assert len(warned) == 1 and "more than 100 stamps pending" in warned[0]
    else:
        assert pairs == [(k, k) for k in range(n)] and syncs[0].dropped == 0 and warned == []


def test_build_errors() -> None:
    from flexwing_ros.errors import ConfigError

    def bad_config(context):
        raise ConfigError("must be > 0", path="wing.span")

    def broken(context):
        raise RuntimeError("no solver")

    with pytest.raises(ConfigError, match="wing.span: must be > 0"):
        run_graph([bad_config])
    with pytest.raises(TransportError, match="building the graph failed: RuntimeError: no solver"):
        run_graph([broken])
    with pytest.raises(ValueError, match="transport"):
        run_graph([Ticker], "carrier-pigeon")
    with pytest.raises(ValueError, match="until"):
        run_graph([Ticker], until=-1.0)


def test_wall_timeout_guards_a_waiting_graph() -> None:
    class Waiter(Node):
        """Wall-clock keep-alive timer, waiting for an input nobody sends."""

        def __init__(self, context) -> None:
            super().__init__("waiter", context)
            self.create_timer(0.01, lambda: None)

    with pytest.raises(TransportError, match=r"did not finish within 0.2 s of wall time"):
        run_graph([Waiter], parameters={"waiter": {"use_sim_time": False}}, timeout=0.2)


def test_recorder_errors_propagate_unchanged() -> None:
    """A failing bag writer is the recorder's error, not the publishing node's."""
    from flexwing_ros.errors import BagError

    def recorder(topic, typename, stamp, data):
        if stamp >= 20_000_000:
            raise BagError("disk full")

    with pytest.raises(BagError, match="disk full"):
        run_graph([lambda c: Ticker(c, steps=10), Acker], recorder=recorder)


def test_endpoints_are_fixed_at_start() -> None:
    class Late(Node):
        def __init__(self, context) -> None:
            super().__init__("late", context)

        def start(self) -> None:
            self.create_publisher(POINT, "/late")

    with pytest.raises(TransportError, match="created a publisher after the graph started"):
        run_graph([Late])
