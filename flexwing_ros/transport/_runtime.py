"""Dispatch shared by the inproc and dds executors: clocks, timers, callbacks, fault wrapping."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

from flexwing_ros import msgs
from flexwing_ros.errors import TransportError
from flexwing_ros.transport.api import CLOCK_TOPIC, CLOCK_TYPE, Node, Subscription


class NodeFailure(Exception):
    """A node callback raised; carries the node name and its sim time for the graph's error."""

    def __init__(self, node: str, sim_ns: int, exc: BaseException) -> None:
        self.node = node
        self.sim_ns = sim_ns
        self.exc = exc
        super().__init__(failure_message(node, sim_ns, exc))


class HookFailure(Exception):
    """The recorder or the stop predicate raised: re-raised as it is, not blamed on a node."""

    def __init__(self, exc: BaseException) -> None:
        self.exc = exc
        super().__init__(str(exc))


def run_hook(fn: Callable[..., Any], *args: Any) -> Any:
    try:
        return fn(*args)
    except Exception as exc:
        raise HookFailure(exc) from exc


def node_time_ns(node: Node) -> int:
    """The sim time a node's failure or state is reported at: its clock's, unless the node says
    where it is in recorded time (``recorded_time_ns()``: the replay node, which runs on wall
    time, gives the time of its message from the start of the bag, not an epoch)."""
    recorded = getattr(node, "recorded_time_ns", None)
    return int(recorded()) if callable(recorded) else node.get_clock().now().nanoseconds


def signal_name(exc: BaseException) -> str:
    """The signal a KeyboardInterrupt stands for: SIGINT, or the one the CLI's handler names."""
    return str(getattr(exc, "signame", "SIGINT"))


def failure_message(node: str, sim_ns: int, exc: BaseException) -> str:
    return f"node '{node}' failed at sim time {sim_ns * 1e-9:.6f} s: {type(exc).__name__}: {exc}"


def graph_error(exc: NodeFailure) -> TransportError:
    return TransportError(str(exc))


@dataclass
class Current:
    """Which node is executing (named when SIGINT interrupts the graph)."""

    node: str | None = None
    sim_ns: int = 0  # kept for callers that set it; the executors no longer do per callback


def call(node: Node, current: Current, fn: Callable[..., Any], *args: Any) -> None:
    """Run one callback of ``node``; any exception becomes a NodeFailure naming node and sim time.

    Runs once per delivery: it only names the node (the sim time is read when something fails).
    """
    current.node = node.get_name()
    try:
        fn(*args)
    except (NodeFailure, HookFailure):
        raise
    except Exception as exc:
        raise NodeFailure(node.get_name(), node_time_ns(node), exc) from exc
    # Left set when a BaseException (SIGINT) escapes, so the graph can name the node.
    current.node = None


@dataclass
class NodeSlot:
    """One node with its subscriptions grouped by topic (creation order kept)."""

    node: Node
    by_topic: dict[str, list[Subscription]] = field(default_factory=dict)
    worker: bool = False  # inproc on two threads: this node's callbacks run on the worker

    def add(self, sub: Subscription) -> None:
        self.by_topic.setdefault(sub.topic_name, []).append(sub)

    def topics(self) -> list[str]:
        """Topics this node reads, including /clock when it runs on sim time."""
        names = list(self.by_topic)
        if self.node.get_clock().use_sim_time and CLOCK_TOPIC not in names:
            names.append(CLOCK_TOPIC)
        return names

    def deliver(self, topic: str, msg: Any, current: Current) -> None:
        """Hand one message to this node: clock first, then due sim timers, then its callbacks."""
        node = self.node
        clock = node.get_clock()
        if topic == CLOCK_TOPIC and clock.use_sim_time:
            now = msgs.time_to_ns(msg.clock)
            if now > clock.now().nanoseconds:
                clock._set(now)
                for timer in node.timers:
                    if timer.due(now):
                        timer.advance(now)
                        call(node, current, timer.callback)
        for sub in self.by_topic.get(topic, ()):
            call(node, current, sub.callback, msg)

    def fire_wall_timers(self, now_ns: int, current: Current) -> None:
        if self.node.get_clock().use_sim_time:
            return
        for timer in self.node.timers:
            if timer.due(now_ns):
                timer.advance(now_ns)
                call(self.node, current, timer.callback)

    def next_wall_deadline(self) -> int | None:
        if self.node.get_clock().use_sim_time:
            return None
        live = [t.next_ns for t in self.node.timers if not t.cancelled]
        return min(live) if live else None


def check_topic_type(types: dict[str, str], topic: str, typename: str, where: str) -> None:
    known = types.setdefault(topic, typename)
    if known != typename:
        raise TransportError(f"{where}: topic {topic} carries {known}, not {typename}")


def stamp_rule(typename: str) -> Callable[[Any], int] | None:
    """``api.record_stamp_ns``'s rule for ``typename``, decided once: the time a /clock message
    carries, or the stamp of a message's ``header``; None: the publishing node's clock."""
    if typename == CLOCK_TYPE:
        return lambda msg: msgs.time_to_ns(msg.clock)
    for name, ftype in msgs.TYPESTORE.get_msgdef(typename).fields:  # a `header` field with a `stamp`
        if name == "header" and ftype[0] == 2 and any(f == "stamp" for f, _ in msgs.TYPESTORE.get_msgdef(ftype[1]).fields):
            return lambda msg: msgs.time_to_ns(msg.header.stamp)
    fields = msgs.TYPESTORE.get_msgdef(typename).fields
    if len(fields) == 1 and fields[0][1][0] == 4 and fields[0][1][1][0][0] == 2:  # TFMessage, MarkerArray
        name, sub = fields[0][0], fields[0][1][1][0][1]
        if any(f == "header" for f, _ in msgs.TYPESTORE.get_msgdef(sub).fields):
            def first_item(msg: Any, _name: str = name) -> int:
                items = getattr(msg, _name)
                # the graph never publishes an empty one (it would draw nothing); stamped 0 if so
                return msgs.time_to_ns(items[0].header.stamp) if items else 0
            return first_item
    return None


def clock_gate(typename: str, msg: Any, end_ns: int | None) -> bool:
    """True if this message may be published: /clock beyond the run's end is held back."""
    return end_ns is None or typename != CLOCK_TYPE or msgs.time_to_ns(msg.clock) <= end_ns


def pacing_report(nodes: Any) -> dict[str, Any] | None:
    """The report of the first node pacing the graph (an active ``pacer``: RealtimePacer), or None."""
    from flexwing_ros.transport.pacing import RealtimePacer

    for node in nodes:
        pacer = getattr(node, "pacer", None)
        if isinstance(pacer, RealtimePacer) and pacer.active:
            return pacer.report()
    return None


def attach_slot(slots: list, node: Any, route: Callable[[str, Any], None], clock_topic: str) -> Any:
    """A new node's slot, appended to ``slots`` (names are unique in a graph); a sim-time node is
    routed ``clock_topic`` for its clock."""
    if any(s.node.get_name() == node.get_name() for s in slots):
        raise TransportError(f"two nodes are named {node.get_name()!r}")
    slot = NodeSlot(node)
    slots.append(slot)
    if node.get_clock().use_sim_time:
        route(clock_topic, slot)
    return slot


class FrozenHeap:
    """Keep the set-up's objects out of the garbage collector's way while the graph runs.

    A run's set-up leaves a large heap (the kernels' dispatchers, the models, the imported
    modules: 1e5 objects and more) that lives for the whole run. Without this, every full
    collection walks all of it, about 25-50 ms on the default tunnel test, which a paced run sees
    as steps tens of ms late. ``freeze()`` (at the end of the set-up) collects once, then moves
    every live object to the collector's permanent generation (``gc.freeze``), so later
    collections only look at what the steps allocate; ``release()`` undoes it. Nothing is kept
    alive that would otherwise be freed: only objects already alive at set-up are frozen, and
    garbage cycles made during the run are still collected.
    """

    def __init__(self) -> None:
        self.frozen = False

    def freeze(self) -> None:
        import gc

        if not self.frozen and gc.isenabled():
            gc.collect()
            gc.freeze()
            self.frozen = True

    def release(self) -> None:
        import gc

        if self.frozen:
            gc.unfreeze()
            self.frozen = False


def timed_out(timeout: float | None, sim_ns: int) -> TransportError:
    return TransportError(
        f"the graph did not finish within {timeout:g} s of wall time (at sim time {sim_ns * 1e-9:.6f} s)"
    )


def check_not_started(started: bool, node: Node, what: str) -> None:
    """Endpoints are fixed at start: the dds launcher matches the whole graph before it runs."""
    if started:
        raise TransportError(
            f"node '{node.get_name()}' created a {what} after the graph started; create "
            "publishers and subscriptions in __init__"
        )
