"""The inproc transport: every node in this process on one deterministic single-threaded executor.

Delivery is FIFO over the whole graph: a publish appends one delivery per matching subscription
(nodes in factory order, subscriptions in creation order) to a single queue, and the executor
pops deliveries one at a time. Nothing is ever dropped and nothing runs concurrently, so the
same graph and inputs give the same sequence of callbacks, bit for bit.

Messages are passed by reference (no copy, no serialization unless a recorder or a stop
predicate asks for the bytes): a publisher must not mutate a message after publishing it, and
a subscriber must treat what it receives as read-only.
"""

from __future__ import annotations

import collections
import functools
import time
from typing import Any, Callable, Sequence

from flexwing_ros import msgs
from flexwing_ros.errors import FlexwingError, TransportError
from flexwing_ros.transport import _runtime as rt
from flexwing_ros.transport.api import (
    CLOCK_TOPIC,
    CLOCK_TYPE,
    Node,
    NodeFactory,
    Publisher,
    Recorder,
    StopPredicate,
    Subscription,
    Timer,
)
from flexwing_ros.transport.result import GraphResult, Progress, ProgressMeter


class InprocContext:
    """The context handed to node factories on inproc."""

    def __init__(self, graph: InprocGraph, parameters: dict[str, dict[str, Any]]) -> None:
        self._graph = graph
        self._parameters = parameters

    def parameters_for(self, node_name: str) -> dict[str, Any]:
        return self._parameters.get(node_name, {})

    def create_backend(self, node: Node) -> _Backend:
        return self._graph._attach(node)


class _Backend:
    def __init__(self, graph: InprocGraph, slot: rt.NodeSlot) -> None:
        self.graph = graph
        self.slot = slot

    def add_publisher(self, pub: Publisher) -> None:
        graph = self.graph
        rt.check_not_started(graph.started, pub.node, "publisher")
        rt.check_topic_type(graph.types, pub.topic_name, pub.typename, pub.node.get_name())
        graph.pub_counts.setdefault(pub.topic_name, 0)

        pub._send = graph._sender(pub)

    def add_subscription(self, sub: Subscription) -> None:
        rt.check_not_started(self.graph.started, sub.node, "subscription")
        rt.check_topic_type(self.graph.types, sub.topic_name, sub.typename, sub.node.get_name())
        self.slot.add(sub)
        self.graph._route(sub.topic_name, self.slot)

    def add_timer(self, timer: Timer) -> None:
        """Timers are polled by the executor (sim timers on /clock, wall timers when idle)."""


class InprocGraph:
    """The single-process graph and its executor. Use :func:`run_inproc` or ``run_graph``."""

    def __init__(self, recorder: Recorder | None = None, until: StopPredicate | None = None,
                 end_ns: int | None = None) -> None:
        self.types: dict[str, str] = {CLOCK_TOPIC: CLOCK_TYPE}
        self.slots: list[rt.NodeSlot] = []
        self.routes: dict[str, list[rt.NodeSlot]] = {}
        self.queue: collections.deque[tuple[rt.NodeSlot, str, Any]] = collections.deque()
        self.pub_counts: dict[str, int] = {}
        self.recorder = recorder
        self.until = until
        self.end_ns = end_ns
        self.end_reached = False
        self.stop_requested = False
        self.started = False
        self.sim_ns = 0
        self.current = rt.Current()

    def _attach(self, node: Node) -> _Backend:
        if any(s.node.get_name() == node.get_name() for s in self.slots):
            raise TransportError(f"two nodes are named {node.get_name()!r}")
        slot = rt.NodeSlot(node)
        self.slots.append(slot)
        if node.get_clock().use_sim_time:
            self._route(CLOCK_TOPIC, slot)
        return _Backend(self, slot)

    def _route(self, topic: str, slot: rt.NodeSlot) -> None:
        targets = self.routes.setdefault(topic, [])
        if slot not in targets:
            targets.append(slot)

    def _publish(self, pub: Publisher, msg: Any) -> None:
        self._sender(pub)(msg)

    def _sender(self, pub: Publisher) -> Callable[[Any], None]:
        """The publish function of ``pub``: everything that depends only on the publisher (its
        topic's routes, the stamp rule and serializer of its type, whether anything records)
        decided once, so a publish costs the serialization and the bag write, little more."""
        graph = self
        topic, typename = pub.topic_name, pub.typename
        routes = self.routes.setdefault(topic, [])  # filled in as subscriptions are made; same list
        queue_append = self.queue.append
        counts = self.pub_counts
        is_clock = typename == CLOCK_TYPE
        rule = rt.stamp_rule(typename)
        serialize = functools.partial(msgs.serialize, typename=typename)

        def send(msg: Any) -> None:
            if not graph.started:
                raise TransportError(
                    f"node '{pub.node.get_name()}' published on {topic} before the graph "
                    "started; publish from start() or from a callback"
                )
            if is_clock:
                now = msgs.time_to_ns(msg.clock)
                if graph.end_ns is not None and now > graph.end_ns:  # /clock beyond the end is held back
                    graph.end_reached = True
                    return
                if now > graph.sim_ns:
                    graph.sim_ns = now
            counts[topic] += 1
            recorder, until = graph.recorder, graph.until
            if recorder is not None or until is not None:
                stamp = rule(msg) if rule is not None else pub.node.get_clock().now().nanoseconds
                data = serialize(msg)
                try:
                    if recorder is not None:
                        recorder(topic, typename, stamp, data)
                    if until is not None and until(topic, typename, stamp, data):
                        graph.stop_requested = True
                except Exception as exc:
                    raise rt.HookFailure(exc) from exc
            for slot in routes:
                queue_append((slot, topic, msg))

        return send

    def run(self, progress: Progress | None = None, timeout: float | None = None) -> GraphResult:
        """Start every node (factory order) and execute until quiescent, stopped or failed."""
        wall0 = time.perf_counter()
        give_up = None if timeout is None else wall0 + timeout
        meter = ProgressMeter(progress, wall0)
        delivered = 0
        queue = self.queue
        current = self.current
        reason = "quiescent"
        try:
            self.started = True
            for slot in self.slots:
                rt.call(slot.node, current, slot.node.start)
            while True:
                if self.stop_requested:
                    reason = "until"
                    break
                if queue:
                    slot, topic, msg = queue.popleft()
                    slot.deliver(topic, msg, current)
                    delivered += 1
                    if not delivered & 0xFF:
                        meter.update(self.sim_ns)
                        if give_up is not None and time.perf_counter() > give_up:
                            raise rt.timed_out(timeout, self.sim_ns)
                    continue
                deadlines = [d for d in (s.next_wall_deadline() for s in self.slots) if d is not None]
                if not deadlines:
                    break
                if give_up is not None and time.perf_counter() > give_up:
                    raise rt.timed_out(timeout, self.sim_ns)
                delay = (min(deadlines) - time.time_ns()) * 1e-9
                if delay > 0:
                    time.sleep(delay)
                now = time.time_ns()
                for slot in self.slots:
                    slot.fire_wall_timers(now, current)
        except rt.NodeFailure as exc:
            raise rt.graph_error(exc) from exc.exc
        except rt.HookFailure as exc:
            raise exc.exc from None
        except KeyboardInterrupt as exc:
            who = f"in node '{current.node}' " if current.node else ""
            raise TransportError(
                f"interrupted ({rt.signal_name(exc)}) {who}at sim time {self.sim_ns * 1e-9:.6f} s"
            ) from None
        finally:
            pacing = rt.pacing_report(s.node for s in self.slots)
            for slot in self.slots:
                slot.node.destroy_node()
        if self.end_reached and reason == "quiescent":
            reason = "duration"
        wall = time.perf_counter() - wall0
        meter.update(self.sim_ns, force=True)
        return GraphResult(
            transport="inproc",
            reason=reason,
            sim_time=self.sim_ns * 1e-9,
            wall_time=wall,
            published=dict(self.pub_counts),
            delivered=delivered,
            nodes=tuple(s.node.get_name() for s in self.slots),
            pacing=pacing,
        )


def run_inproc(node_factories: Sequence[NodeFactory], *, recorder: Recorder | None = None,
               until: StopPredicate | None = None, end_ns: int | None = None,
               parameters: dict[str, dict[str, Any]] | None = None,
               progress: Progress | None = None, timeout: float | None = None) -> GraphResult:
    """Build every node from its factory on one inproc graph and run it (see ``run_graph``)."""
    graph = InprocGraph(recorder=recorder, until=until, end_ns=end_ns)
    context = InprocContext(graph, parameters or {})
    try:
        for factory in node_factories:
            factory(context)
    except FlexwingError:
        raise  # a node's own ConfigError etc. keeps its type (and the CLI its exit status)
    except Exception as exc:
        raise TransportError(f"building the graph failed: {type(exc).__name__}: {exc}") from exc
    return graph.run(progress, timeout)
