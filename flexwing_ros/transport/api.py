"""The Node API every flexwing node is written against, with rclpy's names.

A node subclasses :class:`Node` and, like an rclpy node, creates its publishers, subscriptions,
timers and parameters in ``__init__``::

    class Solver(Node):
        def __init__(self, context):
            super().__init__("solver", context)
            self.gain = self.declare_parameter("gain", 2.0).value
            self.pub = self.create_publisher(STATE, "/state", LOCKSTEP)
            self.create_subscription(CLOCK, "/clock", self.on_clock, LOCKSTEP)

        def on_clock(self, msg):
            self.pub.publish(...)

Messages are the typestore dataclasses of :mod:`flexwing_ros.msgs`; a message type is named
either by its dataclass or by its typename string (``"sensor_msgs/msg/Imu"``).

The backend (inproc, dds or ros) is reached only through the ``context`` handed to the node's
factory; the node class never knows which one it runs on. Publishing is allowed from
:meth:`Node.start` (called once every node of the graph is connected) and from callbacks, not
from ``__init__``: on DDS a sample written before discovery completes would be lost.

Time is simulated by default (``use_sim_time``): :meth:`Node.get_clock` follows the last
``/clock`` (rosgraph_msgs/Clock) this node received, and timers fire when that clock passes
their deadline, as in rclpy with ``use_sim_time:=true``.
"""

from __future__ import annotations

import enum
import logging
import time as _time
from dataclasses import dataclass
from typing import Any, Callable, Protocol

from flexwing_ros import msgs

CLOCK_TOPIC = "/clock"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"


class Reliability(str, enum.Enum):
    RELIABLE = "reliable"
    BEST_EFFORT = "best_effort"


class Durability(str, enum.Enum):
    VOLATILE = "volatile"
    TRANSIENT_LOCAL = "transient_local"


class History(str, enum.Enum):
    KEEP_LAST = "keep_last"
    KEEP_ALL = "keep_all"


@dataclass(frozen=True)
class QoSProfile:
    """Quality of service of one publisher or subscription (the subset rclpy and DDS share).

    Attributes:
        reliability: RELIABLE retransmits until acknowledged; BEST_EFFORT may drop.
        durability: TRANSIENT_LOCAL replays the last ``depth`` samples to late joiners.
        history: KEEP_ALL never discards an undelivered sample (the writer blocks instead);
            KEEP_LAST keeps the newest ``depth``.
        depth: history depth for KEEP_LAST (and the queue size the ros adapter asks for).
    """

    reliability: Reliability = Reliability.RELIABLE
    durability: Durability = Durability.VOLATILE
    history: History = History.KEEP_LAST
    depth: int = 10

    def __post_init__(self) -> None:
        if self.depth < 1:
            raise ValueError(f"`depth` must be >= 1, got {self.depth}")

    @property
    def lossless(self) -> bool:
        """Reliable and keep-all: the transport never discards a sample (the writer waits)."""
        return self.reliability is Reliability.RELIABLE and self.history is History.KEEP_ALL


#: The lock-step coupling topics: reliable and unbounded, so nothing is ever dropped (a full
#: reader queue makes the writer wait rather than discard). The depth is what the ros adapter
#: requests where KEEP_ALL is mapped to a queue.
LOCKSTEP = QoSProfile(Reliability.RELIABLE, Durability.VOLATILE, History.KEEP_ALL, 1000)
#: rclpy's qos_profile_sensor_data: best effort, newest 5. Drops under load on dds/ros.
SENSOR_DATA = QoSProfile(Reliability.BEST_EFFORT, Durability.VOLATILE, History.KEEP_LAST, 5)
#: Latched: late joiners get the last sample (e.g. /tunnel/condition).
LATCHED = QoSProfile(Reliability.RELIABLE, Durability.TRANSIENT_LOCAL, History.KEEP_LAST, 1)


def as_qos(qos: QoSProfile | int) -> QoSProfile:
    """rclpy accepts a bare depth for a reliable keep-last profile; so do we."""
    if isinstance(qos, QoSProfile):
        return qos
    if isinstance(qos, int) and not isinstance(qos, bool):
        return QoSProfile(depth=qos)
    raise TypeError(f"`qos` must be a QoSProfile or an int depth, got {qos!r}")


def typename_of(msgtype: type | str) -> str:
    """Typename (``pkg/msg/Name``) of a typestore dataclass or of a typename string."""
    if isinstance(msgtype, str):
        name = msgtype
    else:
        name = getattr(msgtype, "__msgtype__", None)
        if name is None:
            raise TypeError(f"{msgtype!r} is not a typestore message class")
    if name not in msgs.TYPESTORE.types:
        raise TypeError(f"unknown message type {name!r}")
    return name


@dataclass(frozen=True, order=True)
class Time:
    """A point in (simulated or wall) time, integer nanoseconds like rclpy.time.Time."""

    nanoseconds: int = 0

    @property
    def seconds(self) -> float:
        return self.nanoseconds * 1e-9

    def seconds_nanoseconds(self) -> tuple[int, int]:
        return divmod(self.nanoseconds, 1_000_000_000)

    def to_msg(self) -> Any:
        sec, nsec = self.seconds_nanoseconds()
        return msgs.msg_class("builtin_interfaces/msg/Time")(sec=sec, nanosec=nsec)

    @classmethod
    def from_msg(cls, stamp: Any) -> Time:
        return cls(msgs.time_to_ns(stamp))


class Clock:
    """A node's clock: simulated (from /clock) when ``use_sim_time``, else wall time."""

    def __init__(self, use_sim_time: bool) -> None:
        self.use_sim_time = use_sim_time
        self._sim_ns = 0

    def now(self) -> Time:
        if self.use_sim_time:
            return Time(self._sim_ns)
        return Time(_time.time_ns())

    def _set(self, ns: int) -> None:
        self._sim_ns = ns


@dataclass(frozen=True)
class Parameter:
    name: str
    value: Any


class NodeLogger(logging.LoggerAdapter):
    """A logging adapter with rclpy's method names (``warn`` as well as ``warning``)."""

    def warn(self, msg: str, *args: Any, **kwargs: Any) -> None:
        self.warning(msg, *args, **kwargs)

    def fatal(self, msg: str, *args: Any, **kwargs: Any) -> None:
        self.critical(msg, *args, **kwargs)


class Publisher:
    """Returned by :meth:`Node.create_publisher`; ``publish(msg)`` sends a typestore message."""

    def __init__(self, node: Node, topic: str, typename: str, qos: QoSProfile) -> None:
        self.node = node
        self.topic_name = topic
        self.typename = typename
        self.qos = qos
        self._cls = msgs.msg_class(typename)
        self._send: Callable[[Any], None] = lambda msg: None

    def publish(self, msg: Any) -> None:
        if type(msg) is not self._cls:
            raise TypeError(f"{self.topic_name} carries {self.typename}, got {type(msg).__name__}")
        self._send(msg)


class Subscription:
    def __init__(self, node: Node, topic: str, typename: str, callback: Callable[[Any], None],
                 qos: QoSProfile) -> None:
        self.node = node
        self.topic_name = topic
        self.typename = typename
        self.callback = callback
        self.qos = qos


class Timer:
    """A periodic timer on the node's clock; the first call is one period after creation."""

    def __init__(self, node: Node, period: float, callback: Callable[[], None]) -> None:
        if not period > 0.0:
            raise ValueError(f"`period` must be > 0 s, got {period}")
        self.node = node
        self.period_ns = round(period * 1e9)
        self.callback = callback
        self.next_ns = node.get_clock().now().nanoseconds + self.period_ns
        self.cancelled = False

    def cancel(self) -> None:
        self.cancelled = True

    def due(self, now_ns: int) -> bool:
        return not self.cancelled and now_ns >= self.next_ns

    def advance(self, now_ns: int) -> None:
        """Next deadline: the first grid point after ``now_ns`` (one call per clock jump, as rclpy)."""
        missed = (now_ns - self.next_ns) // self.period_ns + 1
        self.next_ns += missed * self.period_ns


class Backend(Protocol):
    """What a transport provides to a node (one per node)."""

    def add_publisher(self, pub: Publisher) -> None: ...
    def add_subscription(self, sub: Subscription) -> None: ...
    def add_timer(self, timer: Timer) -> None: ...


class Context(Protocol):
    """Handed to every node factory; it makes the node's backend."""

    def parameters_for(self, node_name: str) -> dict[str, Any]: ...
    def create_backend(self, node: Node) -> Backend: ...


class Node:
    """Base class of every flexwing node; the same class runs on inproc, dds and ros.

    Args:
        name: node name (unique in the graph; used in errors and logs).
        context: the transport's context given to the node factory.
    """

    def __init__(self, name: str, context: Context) -> None:
        if not name or "/" in name:
            raise ValueError(f"`name` must be a non-empty name without '/', got {name!r}")
        self._name = name
        self._context = context
        self._overrides = dict(context.parameters_for(name))
        self._parameters: dict[str, Parameter] = {}
        use_sim = self.declare_parameter("use_sim_time", True).value
        self._clock = Clock(bool(use_sim))
        self._logger = NodeLogger(logging.getLogger(f"flexwing_ros.node.{name}"), {})
        self.publishers: list[Publisher] = []
        self.subscriptions: list[Subscription] = []
        self.timers: list[Timer] = []
        self._backend = context.create_backend(self)

    # --- rclpy-named API -------------------------------------------------------------------
    def get_name(self) -> str:
        return self._name

    def get_clock(self) -> Clock:
        return self._clock

    def get_logger(self) -> NodeLogger:
        return self._logger

    def declare_parameter(self, name: str, default: Any = None) -> Parameter:
        """Declare a parameter; its value is the graph's override for this node if any, else ``default``."""
        if name in self._parameters:
            raise ValueError(f"parameter {name!r} of node {self._name!r} declared twice")
        param = Parameter(name, self._overrides.get(name, default))
        self._parameters[name] = param
        return param

    def get_parameter(self, name: str) -> Parameter:
        try:
            return self._parameters[name]
        except KeyError:
            raise ValueError(f"node {self._name!r} has no declared parameter {name!r}") from None

    def has_parameter(self, name: str) -> bool:
        return name in self._parameters

    def create_publisher(self, msgtype: type | str, topic: str, qos: QoSProfile | int = LOCKSTEP) -> Publisher:
        pub = Publisher(self, _check_topic(topic), typename_of(msgtype), as_qos(qos))
        msgs.prepare(pub.typename)  # its serializer now, not at the first publish
        self.publishers.append(pub)
        self._backend.add_publisher(pub)
        return pub

    def create_subscription(self, msgtype: type | str, topic: str, callback: Callable[[Any], None],
                            qos: QoSProfile | int = LOCKSTEP) -> Subscription:
        sub = Subscription(self, _check_topic(topic), typename_of(msgtype), callback, as_qos(qos))
        self.subscriptions.append(sub)
        self._backend.add_subscription(sub)
        return sub

    def create_timer(self, period: float, callback: Callable[[], None]) -> Timer:
        """A timer on this node's clock, ``period`` seconds (simulated time under use_sim_time)."""
        timer = Timer(self, period, callback)
        self.timers.append(timer)
        self._backend.add_timer(timer)
        return timer

    def destroy_node(self) -> None:
        """Release resources; nodes override to close files and call super()."""

    # --- graph hook ------------------------------------------------------------------------
    def start(self) -> None:
        """Called once, after every node of the graph is connected: publish the first message here."""


def _check_topic(topic: str) -> str:
    if not isinstance(topic, str) or not topic.startswith("/") or topic.endswith("/") or " " in topic:
        raise ValueError(f"`topic` must be an absolute ROS name like '/wing/state', got {topic!r}")
    return topic


def record_stamp_ns(node: Node, typename: str, msg: Any) -> int:
    """Timestamp given to a published message for recording (same rule on every transport).

    A ``/clock`` message is stamped with the time it carries, a message with a
    ``std_msgs/Header`` with its header stamp, a sequence of stamped items (``/tf``,
    ``/wing/markers``) with its first item's, anything else with the publishing node's clock.
    The first two make recordings independent of the order in which a node happened to receive
    /clock and its other inputs (which DDS does not fix across topics).
    """
    if typename == CLOCK_TYPE:
        return msgs.time_to_ns(msg.clock)
    head = getattr(msg, "header", None)
    if head is not None and hasattr(head, "stamp"):
        return msgs.time_to_ns(head.stamp)
    items = _stamped_items(typename, msg)
    if items is not None:  # a TFMessage or MarkerArray: the stamp of the state its first item draws
        return msgs.time_to_ns(items[0].header.stamp) if items else 0  # (an empty one draws nothing)
    return node.get_clock().now().nanoseconds


def _stamped_items(typename: str, msg: Any) -> Any:
    """The items of a message whose one field is a sequence of messages with a header
    (tf2_msgs/TFMessage, visualization_msgs/MarkerArray), or None."""
    fields = msgs.TYPESTORE.get_msgdef(typename).fields
    if len(fields) != 1 or fields[0][1][0] != 4 or fields[0][1][1][0][0] != 2:
        return None
    sub = fields[0][1][1][0][1]
    if not any(name == "header" for name, _ in msgs.TYPESTORE.get_msgdef(sub).fields):
        return None
    return getattr(msg, fields[0][0])


#: recorder(topic, typename, timestamp_ns, cdr_bytes), called for every message on every transport.
Recorder = Callable[[str, str, int, bytes], None]
#: until(topic, typename, timestamp_ns, cdr_bytes) -> True to stop the graph.
StopPredicate = Callable[[str, str, int, bytes], bool]
#: factory(context) -> Node; must be picklable (module-level, or functools.partial) for dds.
NodeFactory = Callable[[Context], Node]
