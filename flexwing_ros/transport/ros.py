"""The ros transport: the same node classes as rclpy nodes, where rclpy is importable.

A thin adapter. Every flexwing node gets an rclpy node of the same name; all of them spin in one
process on an rclpy SingleThreadedExecutor (``ros2 launch`` can still start one process per node
through the console scripts). Messages cross the adapter as CDR bytes: publishers publish
``msgs.serialize(msg)`` (rclpy accepts serialized messages) and subscriptions are ``raw`` and
deserialize with the typestore, so node code keeps using the typestore dataclasses and no
per-type conversion exists. rclpy still needs the ROS type support of each type: on a sourced
ROS 2 install with flexwing_msgs built by colcon (msg_defs/) every topic works; with the PyPI
``ros-rclpy`` wheels only the standard message packages exist and a custom type is refused
up front with a TransportError naming it.

Recording and the stop predicate are fed in-process at publish time (as on inproc). Quiescence:
every message published to a subscription of this process has been delivered, and no wall
timer is armed.
"""

from __future__ import annotations

import importlib
import time
from typing import Any, Sequence

from flexwing_ros import msgs
from flexwing_ros.errors import TransportError
from flexwing_ros.transport import _runtime as rt
from flexwing_ros.transport.api import (
    CLOCK_TOPIC,
    CLOCK_TYPE,
    LOCKSTEP,
    Durability,
    History,
    Node,
    NodeFactory,
    Publisher,
    QoSProfile,
    Recorder,
    Reliability,
    StopPredicate,
    Subscription,
    Timer,
    record_stamp_ns,
)
from flexwing_ros.transport.result import GraphResult, Progress, ProgressMeter


def rclpy_available() -> bool:
    try:
        importlib.import_module("rclpy")
    except ImportError:
        return False
    return True


def ros_message_class(typename: str) -> type:
    """The rclpy (rosidl) class of ``pkg/msg/Name``; TransportError if its type support is missing."""
    pkg, kind, name = typename.split("/")
    try:
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ImportError, AttributeError):
        raise TransportError(
            f"the ros transport has no type support for {typename}: build msg_defs/{pkg} with "
            "colcon and source it (the PyPI rclpy wheels ship the standard messages only)"
        ) from None


def ros_qos(qos: QoSProfile) -> Any:
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile as RclQoS, ReliabilityPolicy

    return RclQoS(
        reliability=ReliabilityPolicy.RELIABLE if qos.reliability is Reliability.RELIABLE
        else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if qos.durability is Durability.TRANSIENT_LOCAL
        else DurabilityPolicy.VOLATILE,
        history=HistoryPolicy.KEEP_ALL if qos.history is History.KEEP_ALL else HistoryPolicy.KEEP_LAST,
        depth=qos.depth,
    )


class RosGraph:
    """All flexwing nodes of this process as rclpy nodes on one executor."""

    def __init__(self, recorder: Recorder | None, until: StopPredicate | None,
                 end_ns: int | None, parameters: dict[str, dict[str, Any]]) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.rclpy = rclpy
        self.rcl_context = rclpy.Context()
        rclpy.init(context=self.rcl_context)
        self.executor = SingleThreadedExecutor(context=self.rcl_context)
        self.recorder, self.until, self.end_ns = recorder, until, end_ns
        self.parameters = parameters
        self.slots: list[rt.NodeSlot] = []
        self.rcl_nodes: list[Any] = []
        self.types: dict[str, str] = {CLOCK_TOPIC: CLOCK_TYPE}
        self.readers_of: dict[str, int] = {}
        self.rcl_pubs: list[tuple[str, Any]] = []
        self.pub_counts: dict[str, int] = {}
        self.expected = 0
        self.delivered = 0
        self.started = False
        self.stop_requested = False
        self.end_reached = False
        self.sim_ns = 0
        self.current = rt.Current()
        self.failure: rt.NodeFailure | rt.HookFailure | None = None

    # Context protocol
    def parameters_for(self, node_name: str) -> dict[str, Any]:
        """Graph parameters, overridden by ROS parameters (``--ros-args -p name:=value``)."""
        rcl_node = self._rcl_node(node_name)
        ros_overrides = getattr(rcl_node, "_parameter_overrides", {})
        merged = dict(self.parameters.get(node_name, {}))
        merged.update({name: p.value for name, p in ros_overrides.items()})
        return merged

    def _rcl_node(self, name: str) -> Any:
        for rcl_node in self.rcl_nodes:
            if rcl_node.get_name() == name:
                return rcl_node
        rcl_node = self.rclpy.create_node(name, context=self.rcl_context)
        self.rcl_nodes.append(rcl_node)
        self.executor.add_node(rcl_node)
        return rcl_node

    def create_backend(self, node: Node) -> _RosBackend:
        if any(s.node.get_name() == node.get_name() for s in self.slots):
            raise TransportError(f"two nodes are named {node.get_name()!r}")
        rcl_node = self._rcl_node(node.get_name())
        slot = rt.NodeSlot(node)
        self.slots.append(slot)
        backend = _RosBackend(self, slot, rcl_node)
        if node.get_clock().use_sim_time:
            backend.ensure_subscription(CLOCK_TOPIC, CLOCK_TYPE, LOCKSTEP)
        return backend

    def publish(self, pub: Publisher, rcl_pub: Any, msg: Any) -> None:
        if not self.started:
            raise TransportError(
                f"node '{pub.node.get_name()}' published on {pub.topic_name} before the graph started"
            )
        if not rt.clock_gate(pub.typename, msg, self.end_ns):
            self.end_reached = True
            return
        data = msgs.serialize(msg, pub.typename)
        topic = pub.topic_name
        self.pub_counts[topic] = self.pub_counts.get(topic, 0) + 1
        self.expected += self.readers_of.get(topic, 0)
        if pub.typename == CLOCK_TYPE:
            self.sim_ns = max(self.sim_ns, msgs.time_to_ns(msg.clock))
        stamp = record_stamp_ns(pub.node, pub.typename, msg)
        if self.recorder is not None:
            rt.run_hook(self.recorder, topic, pub.typename, stamp, data)
        if self.until is not None and rt.run_hook(self.until, topic, pub.typename, stamp, data):
            self.stop_requested = True
        rcl_pub.publish(data)

    def run(self, progress: Progress | None, match_timeout: float = 30.0,
            stop_when_quiescent: bool = True, timeout: float | None = None) -> GraphResult:
        deadline = time.monotonic() + match_timeout
        for topic, rcl_pub in self.rcl_pubs:
            while rcl_pub.get_subscription_count() < self.readers_of.get(topic, 0):
                if time.monotonic() > deadline:
                    raise TransportError(f"{topic}: rclpy subscriptions did not match within {match_timeout:.0f} s")
                self.executor.spin_once(timeout_sec=0.01)
        wall0 = time.perf_counter()
        give_up = None if timeout is None else wall0 + timeout
        meter = ProgressMeter(progress, wall0)
        reason = "quiescent"
        heap = rt.FrozenHeap()
        try:
            self.started = True
            for slot in self.slots:
                rt.call(slot.node, self.current, slot.node.start)
            heap.freeze()  # the set-up is done: full collections need not walk its heap again
            while True:
                if self.failure is not None:
                    raise self.failure
                if self.stop_requested:
                    reason = "until"
                    break
                wall_timers = any(s.next_wall_deadline() is not None for s in self.slots)
                if stop_when_quiescent and self.delivered >= self.expected and not wall_timers:
                    break
                if give_up is not None and time.perf_counter() > give_up:
                    raise rt.timed_out(timeout, self.sim_ns)
                self.executor.spin_once(timeout_sec=0.1)
                for slot in self.slots:
                    slot.fire_wall_timers(time.time_ns(), self.current)
                meter.update(self.sim_ns)
        except rt.NodeFailure as exc:
            raise rt.graph_error(exc) from exc.exc
        except rt.HookFailure as exc:
            raise exc.exc from None
        except KeyboardInterrupt as exc:
            who = f"in node '{self.current.node}' " if self.current.node else ""
            raise TransportError(
                f"interrupted ({rt.signal_name(exc)}) {who}at sim time {self.sim_ns * 1e-9:.6f} s"
            ) from None
        finally:
            heap.release()
            self.close()
        if self.end_reached and reason == "quiescent":
            reason = "duration"
        meter.update(self.sim_ns, force=True)
        return GraphResult(
            transport="ros", reason=reason, sim_time=self.sim_ns * 1e-9,
            wall_time=time.perf_counter() - wall0, published=dict(self.pub_counts),
            delivered=self.delivered, nodes=tuple(s.node.get_name() for s in self.slots),
        )

    def close(self) -> None:
        for slot in self.slots:
            slot.node.destroy_node()
        for rcl_node in self.rcl_nodes:
            self.executor.remove_node(rcl_node)
            rcl_node.destroy_node()
        self.executor.shutdown()
        self.rclpy.try_shutdown(context=self.rcl_context)


class _RosBackend:
    def __init__(self, graph: RosGraph, slot: rt.NodeSlot, rcl_node: Any) -> None:
        self.graph, self.slot, self.rcl_node = graph, slot, rcl_node
        self.topics: set[str] = set()
        self.rcl_pubs: dict[str, Any] = {}

    def add_publisher(self, pub: Publisher) -> None:
        rt.check_topic_type(self.graph.types, pub.topic_name, pub.typename, pub.node.get_name())
        if pub.topic_name not in self.rcl_pubs:
            rcl_pub = self.rcl_node.create_publisher(
                ros_message_class(pub.typename), pub.topic_name, ros_qos(pub.qos))
            self.rcl_pubs[pub.topic_name] = rcl_pub
            self.graph.rcl_pubs.append((pub.topic_name, rcl_pub))
        rcl_pub = self.rcl_pubs[pub.topic_name]

        def send(msg: Any, pub: Publisher = pub) -> None:
            self.graph.publish(pub, rcl_pub, msg)

        pub._send = send

    def add_subscription(self, sub: Subscription) -> None:
        rt.check_topic_type(self.graph.types, sub.topic_name, sub.typename, sub.node.get_name())
        self.slot.add(sub)
        self.ensure_subscription(sub.topic_name, sub.typename, sub.qos)

    def ensure_subscription(self, topic: str, typename: str, qos: QoSProfile) -> None:
        if topic in self.topics:
            return
        self.topics.add(topic)
        graph = self.graph
        graph.readers_of[topic] = graph.readers_of.get(topic, 0) + 1
        slot = self.slot

        def receive(data: bytes) -> None:
            graph.delivered += 1
            if graph.failure is not None:
                return
            try:
                slot.deliver(topic, msgs.deserialize(data, typename), graph.current)
            except (rt.NodeFailure, rt.HookFailure) as exc:
                # rclpy would swallow or re-wrap it inside spin; keep it for run() to raise.
                graph.failure = exc

        self.rcl_node.create_subscription(ros_message_class(typename), topic, receive, ros_qos(qos), raw=True)

    def add_timer(self, timer: Timer) -> None:
        """Polled by the run loop (sim timers fire on /clock, wall timers after each spin)."""


def run_ros(node_factories: Sequence[NodeFactory], *, recorder: Recorder | None = None,
            until: StopPredicate | None = None, end_ns: int | None = None,
            parameters: dict[str, dict[str, Any]] | None = None,
            progress: Progress | None = None, stop_when_quiescent: bool = True,
            timeout: float | None = None) -> GraphResult:
    """Run the graph as rclpy nodes in this process (see ``run_graph``).

    ``stop_when_quiescent=False`` spins until SIGINT or a failure: one node of a graph whose
    other nodes run elsewhere (``ros2 run`` / ``ros2 launch``), see :func:`node_main`.
    """
    if not rclpy_available():
        raise TransportError("the ros transport needs rclpy (source a ROS 2 install or use .venv-ros)")
    graph = RosGraph(recorder, until, end_ns, parameters or {})
    try:
        for factory in node_factories:
            factory(graph)
    except BaseException:
        graph.close()
        raise
    return graph.run(progress, stop_when_quiescent=stop_when_quiescent, timeout=timeout)


def node_main(factory: NodeFactory, parameters: dict[str, Any] | None = None) -> int:
    """Console-script body for ``ros2 run flexwing_ros NAME``: spin one node under rclpy.

    Returns the exit status: 0 after SIGINT (the normal way to stop a ROS 2 node), 1 with the
    reason on stderr if the node failed.
    """
    import sys

    try:
        run_ros([factory], parameters=_ForAnyNode(parameters or {}), stop_when_quiescent=False)
    except TransportError as exc:
        if str(exc).startswith(("interrupted (SIGINT)", "interrupted (SIGTERM)")):
            return 0  # the normal ways a ROS 2 node is stopped (ros2 launch sends SIGINT, then SIGTERM)
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


class _ForAnyNode(dict):
    """Parameter overrides for the one node of the process, whatever its name."""

    def __init__(self, params: dict[str, Any]) -> None:
        super().__init__()
        self.params = params

    def get(self, key: str, default: Any = None) -> Any:
        return self.params
