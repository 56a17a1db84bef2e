"""The dds transport: every node in its own OS process on Eclipse Cyclone DDS.

Naming follows ROS 2 (rmw_cyclonedds): topic ``/wing/state`` is the DDS topic ``rt/wing/state``,
type ``flexwing_msgs/msg/BeamState`` the DDS type ``flexwing_msgs::msg::dds_::BeamState_``
(:mod:`flexwing_ros.transport.dds_types` builds the types from the typestore). Payloads are the
rosbags CDR bytes of :func:`flexwing_ros.msgs.serialize`, written as they are (plus XTypes
padding to 4 bytes, counted in the encapsulation options), and stamped with the publisher's
sim time as the DDS source timestamp.

Discovery is loopback-only unless :class:`DdsSettings` names peers: the Cyclone configuration
built by :func:`cyclonedds_xml` selects the 127.0.0.1 interface only, disables multicast and
lists 127.0.0.1 as the only peer. It is passed to every participant in code (``Domain(id, xml)``),
so an inherited ``CYCLONEDDS_URI`` can never widen it.

The launcher (:func:`run_dds`) runs in the calling process:

1. starts one process per node factory (forked from a ``multiprocessing`` forkserver that
   preloads the transport and the factories' modules: factories must pickle);
2. each child builds its node and reports its endpoints; the launcher tells every child how
   many readers each of its topics has (other nodes plus the launcher's own recording
   readers) and the child waits until its writers have matched them all;
3. once all are ready, it starts every child (each calls ``node.start()`` and spins);
4. it records every topic through its own readers, watches the children (a dead process is
   noticed within ``poll`` seconds, 0.05 s by default, well inside the 2 s the issue asks) and
   stops the graph when it is quiescent (every child idle and every published sample taken
   by every reader), when the stop predicate fires, on a node failure or on SIGINT;
5. it fails the run, rather than wait for ever, on a stall (every child idle, nothing changing
   for ``stall_timeout`` s, counts disagreeing; pairs whose QoS may drop samples, best effort or
   keep-last history, may fall short after 1 s of calm) and on a node that has work and says
   nothing for ``node_timeout`` s (one callback that long, a stopped process). A callback
   shorter than that is not a stall: the child said it was busy.

One graph per domain. Before any node may publish, the launcher listens on the domain for
``DISCOVERY_WINDOW`` s (while the nodes build): another flexwing graph there (its participants
carry a claim in their USER_DATA, the older claim wins) or another process publishing a topic
this graph publishes refuses the run (:class:`~flexwing_ros.errors.DomainInUseError`, exit 2)
with a domain to choose instead. A running graph never stops for a newcomer: samples from
writers outside it are dropped by its nodes and its recorder (logged once per writer).
"""

from __future__ import annotations

import dataclasses
import logging
import multiprocessing as mp
import multiprocessing.connection as mpc
import os
import signal
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from flexwing_ros import msgs
from flexwing_ros.blas import limit_blas_threads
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

_log = logging.getLogger(__name__)

#: A node process reports "idle" to the launcher after this long without work (ns).
REPORT_AFTER_NS = 2_000_000

#: Environment variable that overrides the derived domain id.
DOMAIN_ENV = "FLEXWING_DDS_DOMAIN"


@dataclass(frozen=True)
class DdsSettings:
    """How the dds transport connects.

    Attributes:
        domain_id: DDS domain (= ROS_DOMAIN_ID); None derives one from $FLEXWING_DDS_DOMAIN or
            the launcher's pid, so parallel runs rarely share one (if they do, the one started
            later is refused before it publishes, see the module docstring).
        peers: addresses of other hosts to discover; empty keeps everything on loopback.
        interface: network interface (name or address) to use when ``peers`` are given.
        start_timeout: s, for every child to build its node and match its readers.
        stop_timeout: s, for a child to exit after being told to stop before it is killed.
        poll: s, the launcher's watch period (bounds how late a dead node is noticed).
        stall_timeout: s that every node may sit idle with the message counts disagreeing
            before the run fails with a report of what disagrees (instead of waiting for ever).
        node_timeout: s of wall time a node may work without a word to the launcher (one
            callback that long, or a process stopped by SIGSTOP or a debugger) before the run
            fails naming it (``run.dds.node_timeout``). A node at work between callbacks says
            so at least every ``min(1, node_timeout / 4)`` s, so only a single callback counts.
        external_readers: ``(topic, count)`` pairs: readers outside the graph (a ROS 2 tool,
            a probe) that every writer of ``topic`` must match before the graph starts.
        trace_file: write Cyclone's config and discovery trace here (debugging, and the test
            that proves discovery stays on loopback); "{pid}" in it is replaced per process.
        blas_threads: BLAS/OpenMP threads of each node process (``run.blas_threads``).
    """

    domain_id: int | None = None
    peers: tuple[str, ...] = ()
    interface: str | None = None
    start_timeout: float = 60.0
    stop_timeout: float = 5.0
    poll: float = 0.05
    stall_timeout: float = 30.0
    node_timeout: float = 30.0
    #: set by the launcher: its graph's claim, carried in every participant's USER_DATA
    graph_token: str | None = None
    external_readers: tuple[tuple[str, int], ...] = ()
    trace_file: str | None = None
    blas_threads: int = 1

    def resolved_domain(self) -> int:
        if self.domain_id is not None:
            domain = self.domain_id
        elif os.environ.get(DOMAIN_ENV):
            domain = int(os.environ[DOMAIN_ENV])
        else:
            # 1..200: avoids ROS's default domain 0 and stays below 232 (the RTPS port limit).
            domain = 1 + os.getpid() % 200
        if not 0 <= domain <= 232:
            raise ValueError(f"`domain_id` must be in 0..232, got {domain}")
        return domain


def cyclonedds_xml(settings: DdsSettings) -> str:
    """Cyclone DDS configuration: loopback only, no multicast, unless peers are configured."""
    if settings.peers:
        iface = settings.interface
        if not iface:
            raise ValueError("`interface` is required when `peers` are configured")
        attr = "address" if iface[0].isdigit() else "name"
        iface_xml = f'<NetworkInterface {attr}="{iface}"/>'
        peers = "".join(f'<Peer address="{p}"/>' for p in settings.peers)
    else:
        iface_xml = '<NetworkInterface address="127.0.0.1"/>'
        peers = '<Peer address="127.0.0.1"/>'
    tracing = ""
    if settings.trace_file:
        path = settings.trace_file.replace("{pid}", str(os.getpid()))
        tracing = (f"<Tracing><Category>config,discovery</Category>"
                   f"<OutputFile>{path}</OutputFile></Tracing>")
    return (
        '<CycloneDDS><Domain Id="any">'
        f"<General><Interfaces>{iface_xml}</Interfaces><AllowMulticast>false</AllowMulticast></General>"
        # A participant that says nothing for its lease is forgotten, and the samples its readers
        # had not acknowledged are dropped for them: a node stopped (SIGSTOP, a debugger) longer
        # than Cyclone's 10 s default would resume to a graph that never settles. The lease
        # outlasts node_timeout, after which the launcher fails the run anyway; a dead node
        # process is noticed through its process, not its lease.
        f"<Discovery><LeaseDuration>{max(10.0, 2 * settings.node_timeout):g} s</LeaseDuration>"
        "<ParticipantIndex>auto</ParticipantIndex>"
        "<MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>"
        f"<Peers>{peers}</Peers></Discovery>"
        # Fast DDS (vendor 1.15, rclpy's default RMW) sends XTypes type objects Cyclone rejects
        # as invalid, which leaves its endpoints unmatched; match those on the type name alone.
        "<Compatibility><IgnoreTypeInformation>1.15</IgnoreTypeInformation></Compatibility>"
        f"{tracing}</Domain></CycloneDDS>"
    )


def dds_qos(qos: QoSProfile) -> Any:
    from cyclonedds.qos import Policy, Qos
    from cyclonedds.util import duration

    policies = [
        Policy.Reliability.Reliable(duration(seconds=10))
        if qos.reliability is Reliability.RELIABLE else Policy.Reliability.BestEffort,
        Policy.Durability.TransientLocal
        if qos.durability is Durability.TRANSIENT_LOCAL else Policy.Durability.Volatile,
        Policy.History.KeepAll if qos.history is History.KEEP_ALL else Policy.History.KeepLast(qos.depth),
        # As rmw_cyclonedds: XCDR1 only, so ROS 2 peers on any DDS accept the samples.
        Policy.DataRepresentation(use_cdrv0_representation=True),
    ]
    return Qos(*policies)


def pad_payload(data: bytes) -> bytes:
    """XTypes padding to a multiple of 4 bytes, its count in the encapsulation options (7.6.3.1.2)."""
    pad = -len(data) % 4
    if not pad:
        return data
    return data[:3] + bytes([data[3] | pad]) + data[4:] + b"\0" * pad


def unpad_payload(data: bytes) -> bytes:
    """Inverse of :func:`pad_payload`: exactly the CDR bytes :func:`msgs.serialize` made."""
    pad = data[3] & 3
    if not pad:
        return data
    return data[:3] + bytes([data[3] & ~3]) + data[4 : len(data) - pad]


class Participant:
    """A Cyclone participant on the configured domain, with topic and endpoint helpers."""

    def __init__(self, settings: DdsSettings, role: str = "node") -> None:
        from cyclonedds.domain import Domain, DomainParticipant
        from cyclonedds.qos import Policy, Qos

        self.domain_id = settings.resolved_domain()
        self._domain = Domain(self.domain_id, cyclonedds_xml(settings))
        qos = None
        if settings.graph_token:  # which graph this participant belongs to (see _DomainWatch)
            qos = Qos(Policy.Userdata(f"{CLAIM_PREFIX}{role} {settings.graph_token}".encode()))
        self.dp = DomainParticipant(self.domain_id, qos=qos)
        self._topics: dict[str, Any] = {}

    def topic(self, topic: str, typename: str) -> Any:
        from cyclonedds.topic import Topic

        from flexwing_ros.transport.dds_types import dds_topic_name, idl_struct

        if topic not in self._topics:
            self._topics[topic] = Topic(self.dp, dds_topic_name(topic), idl_struct(typename))
        return self._topics[topic]

    def writer(self, topic: str, typename: str, qos: QoSProfile) -> Any:
        from cyclonedds.pub import DataWriter

        return DataWriter(self.dp, self.topic(topic, typename), dds_qos(qos))

    def reader(self, topic: str, typename: str, qos: QoSProfile) -> Any:
        from cyclonedds.sub import DataReader

        return DataReader(self.dp, self.topic(topic, typename), dds_qos(qos))


#: USER_DATA of a flexwing participant: ``flexwing-graph <token>`` (the launcher) or
#: ``flexwing-node <token>``; the token is ``<start ns>:<pid>:<random>`` and orders claims.
CLAIM_PREFIX = "flexwing-"
#: s the launcher listens on the domain (from its participant's creation, while the nodes
#: build) before it lets any node publish: discovery on loopback takes well under 0.1 s.
DISCOVERY_WINDOW = 1.0


class _WriterFilter:
    """Tells this graph's samples from those of writers outside it, by the writer's GUID (one C
    call per writer, then a dict look-up per sample). Only topics the graph publishes are
    checked: a topic only read by the graph is an input from outside (a ROS 2 node's)."""

    def __init__(self, ours: set[str], topics: set[str], log_foreign: bool) -> None:
        self.ours, self.topics, self.log_foreign = ours, topics, log_foreign
        self.known: dict[int, str | None] = {}  # publication handle -> GUID if foreign

    def foreign(self, topic: str, reader: Any, handle: int) -> bool:
        try:
            return self.known[handle] is not None
        except KeyError:
            pass
        key: str | None = None
        if topic in self.topics:
            try:
                guid = str(reader.get_matched_publication_data(handle).key)
            except Exception as exc:  # noqa: BLE001 - e.g. the writer is already gone
                # cannot tell: take it as ours, once (no C call per sample), and say so
                if self.log_foreign:
                    _log.warning("cannot identify the writer of a %s sample (%s); not checked", topic, exc)
            else:
                key = None if guid in self.ours else guid
        self.known[handle] = key
        if key is not None and self.log_foreign:
            _log.warning("another process publishes %s on this graph's DDS domain (writer %s): its samples "
                         "are ignored; give it a domain of its own", topic, key)
        return key is not None


def _take_all(ref: int, mask: int, topic: str, batch: int = 256) -> list:
    """Every sample a reader holds (in batches: a keep-all reader may hold a backlog)."""
    from cyclonedds._clayer import ddspy_take

    out: list = []
    while True:
        got = ddspy_take(ref, mask, batch)
        if isinstance(got, int):
            raise TransportError(f"DDS take on {topic} failed with code {got}")
        out.extend(got)
        if len(got) < batch:
            return out


def _take_mask() -> int:
    from cyclonedds.core import InstanceState, SampleState, ViewState

    return SampleState.Any | ViewState.Any | InstanceState.Any


# ---------------------------------------------------------------------------------------------
# child side: one node per process
# ---------------------------------------------------------------------------------------------


@dataclass
class _Endpoint:
    topic: str
    typename: str
    qos: QoSProfile


class DdsContext:
    """Context of a node process: one participant, one node, one spin loop."""

    def __init__(self, settings: DdsSettings, parameters: dict[str, dict[str, Any]],
                 end_ns: int | None) -> None:
        self.settings = settings
        self.parameters = parameters
        self.end_ns = end_ns
        self.part = Participant(settings)
        self.slot: rt.NodeSlot | None = None
        self.writers: dict[str, Any] = {}
        self.write_qos: dict[str, QoSProfile] = {}
        self.readers: dict[str, tuple[Any, str]] = {}
        self.read_qos: dict[str, QoSProfile] = {}
        self.types: dict[str, str] = {CLOCK_TOPIC: CLOCK_TYPE}
        self.pub_counts: dict[str, int] = {}
        self.recv_counts: dict[str, int] = {}
        self.started = False
        self.end_reached = False
        self.current = rt.Current()
        self.filter: _WriterFilter | None = None  # set at start: drops other graphs' samples

    # --- Context protocol ---
    def parameters_for(self, node_name: str) -> dict[str, Any]:
        return self.parameters.get(node_name, {})

    def create_backend(self, node: Node) -> DdsContext:
        if self.slot is not None:
            raise TransportError("the dds transport runs one node per process")
        self.slot = rt.NodeSlot(node)
        return self

    # --- Backend protocol ---
    def add_publisher(self, pub: Publisher) -> None:
        rt.check_not_started(self.started, pub.node, "publisher")
        rt.check_topic_type(self.types, pub.topic_name, pub.typename, pub.node.get_name())
        topic = pub.topic_name
        if topic not in self.writers:
            self.writers[topic] = self.part.writer(topic, pub.typename, pub.qos)
            self.write_qos[topic] = pub.qos
            self.pub_counts[topic] = 0
        self._bind(pub)

    def _bind(self, pub: Publisher) -> None:
        from cyclonedds._clayer import ddspy_write_ts

        ref = self.writers[pub.topic_name]._ref
        typename = pub.typename
        topic = pub.topic_name
        node = pub.node
        counts = self.pub_counts

        def send(msg: Any) -> None:
            if not self.started:
                raise TransportError(
                    f"node '{node.get_name()}' published on {topic} before the graph started; "
                    "publish from start() or from a callback"
                )
            if not rt.clock_gate(typename, msg, self.end_ns):
                self.end_reached = True
                return
            data = pad_payload(msgs.serialize(msg, typename))
            ret = ddspy_write_ts(ref, data, record_stamp_ns(node, typename, msg))
            if ret < 0:
                raise TransportError(f"DDS write on {topic} failed with code {ret}")
            counts[topic] += 1

        pub._send = send

    def add_subscription(self, sub: Subscription) -> None:
        rt.check_not_started(self.started, sub.node, "subscription")
        rt.check_topic_type(self.types, sub.topic_name, sub.typename, sub.node.get_name())
        assert self.slot is not None
        self.slot.add(sub)
        self._ensure_reader(sub.topic_name, sub.typename, sub.qos)

    def add_timer(self, timer: Timer) -> None:
        """Polled by the spin loop."""

    def _ensure_reader(self, topic: str, typename: str, qos: QoSProfile) -> None:
        if topic not in self.readers:
            self.readers[topic] = (self.part.reader(topic, typename, qos), typename)
            self.read_qos[topic] = qos
            self.recv_counts[topic] = 0

    # --- lifecycle ---
    def endpoints(self) -> dict[str, Any]:
        assert self.slot is not None
        if self.slot.node.get_clock().use_sim_time:
            self._ensure_reader(CLOCK_TOPIC, CLOCK_TYPE, LOCKSTEP)
        return {
            "publishes": [(t, self.types[t], q) for t, q in self.write_qos.items()],
            "subscribes": [(t, typename, self.read_qos[t]) for t, (_, typename) in self.readers.items()],
            # the launcher tells this graph's samples from another graph's on the same domain
            "writer_guids": [str(w.guid) for w in self.writers.values()],
        }

    def wait_matched(self, expected: dict[str, int], timeout: float) -> None:
        # The matched *status* count, not get_matched_subscriptions(): that one sizes its list
        # in one call and fills it in a second, and fails when a reader matches in between.
        deadline = time.monotonic() + timeout
        for topic, count in expected.items():
            writer = self.writers[topic]
            while writer.get_publication_matched_status().current_count < count:
                if time.monotonic() > deadline:
                    have = writer.get_publication_matched_status().current_count
                    raise TransportError(
                        f"node '{self.slot.node.get_name()}': {topic} matched {have} of {count} "
                        f"readers within {timeout:.0f} s"
                    )
                time.sleep(0.01)

    def spin(self, conn: mpc.Connection) -> None:
        """Execute until the launcher says stop (or disappears)."""
        from cyclonedds._clayer import ddspy_take
        from cyclonedds.core import ReadCondition, WaitSet

        assert self.slot is not None
        slot, current = self.slot, self.current
        mask = _take_mask()
        waitset = WaitSet(self.part.dp)
        conditions = []
        for reader, _ in self.readers.values():
            cond = ReadCondition(reader, mask)
            waitset.attach(cond)
            conditions.append(cond)
        readers = [(topic, reader._ref, typename, reader) for topic, (reader, typename) in self.readers.items()]
        filt = self.filter
        recv = self.recv_counts
        self.started = True
        rt.call(slot.node, current, slot.node.start)
        # Idle reports feed the launcher's quiescence test. They are sent once the process has
        # been idle for REPORT_AFTER, not after every batch: in a running lock-step graph each
        # node idles only briefly between messages, and a report per message would cost the
        # graph a pickle and a pipe write per hop.
        dirty = True
        heartbeat = min(1.0, self.settings.node_timeout / 4)  # s between "still working" notes
        said = time.monotonic()  # when the launcher last heard from this process
        while True:
            deadline = slot.next_wall_deadline()
            wait_ns = REPORT_AFTER_NS if dirty else 20_000_000
            if deadline is not None:
                wait_ns = max(0, min(wait_ns, deadline - time.time_ns()))
            waitset.wait(wait_ns)
            batch = []
            for topic, ref, typename, reader in readers:
                got = ddspy_take(ref, mask, 64)
                if isinstance(got, int):
                    raise TransportError(f"DDS take on {topic} failed with code {got}")
                for data, info in got:
                    if not info.valid_data:
                        continue
                    if filt is not None and filt.foreign(topic, reader, info.publication_handle):
                        continue  # another graph's sample (see _DomainWatch)
                    batch.append((info.source_timestamp, topic != CLOCK_TOPIC, topic, typename, data))
            worked = bool(batch)
            timer_due = deadline is not None and time.time_ns() >= deadline
            if (worked or timer_due) and (not dirty or time.monotonic() - said > heartbeat):
                # Leaving a reported idle: say so first, so that a callback running longer than
                # the launcher's stall timeout is not mistaken for a stalled graph. Working on
                # without an idle moment: say so now and then, so the launcher's node_timeout
                # measures one callback, not a run of them.
                conn.send(("busy",))
                said = time.monotonic()
            if batch:
                # Within one wake-up, deliver in publication sim-time order, /clock first on ties.
                batch.sort(key=lambda item: item[:2])
                for _, _, topic, typename, data in batch:
                    recv[topic] += 1
                    slot.deliver(topic, msgs.deserialize(unpad_payload(data), typename), current)
            if timer_due:
                slot.fire_wall_timers(time.time_ns(), current)
                worked = True
            if worked:
                dirty = True
            elif dirty:
                self._report(conn)
                said = time.monotonic()
                dirty = False
            if conn.poll():
                if conn.recv()[0] == "stop":
                    self._report(conn)  # final counts and clock for the launcher's result
                    return

    def _report(self, conn: mpc.Connection) -> None:
        """Tell the launcher this process is idle, with its counts and its node's clock."""
        assert self.slot is not None
        conn.send(("idle", dict(self.pub_counts), dict(self.recv_counts), self._timers_pending(),
                   self.end_reached, rt.node_time_ns(self.slot.node)))

    def _timers_pending(self) -> bool:
        assert self.slot is not None
        return self.slot.next_wall_deadline() is not None

    def close(self) -> None:
        if self.slot is not None:
            self.slot.node.destroy_node()


def _child_main(factory: NodeFactory, index: int, settings: DdsSettings,
                parameters: dict[str, dict[str, Any]], end_ns: int | None,
                conn: mpc.Connection) -> None:
    """Entry point of a node process."""
    # The launcher owns SIGINT and SIGTERM (a terminal's ^C and `timeout` signal the whole
    # process group): it stops every child in order and reports the sim time. A child whose
    # launcher is gone notices its closed pipe and exits.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    limit_blas_threads(settings.blas_threads)
    ctx: DdsContext | None = None
    try:
        ctx = DdsContext(settings, parameters, end_ns)
        node = factory(ctx)
        _name_process(node.get_name())
        conn.send(("hello", node.get_name(), ctx.endpoints()))
        message = conn.recv()
        if message[0] != "expect":
            return
        ctx.wait_matched(message[1], 0.8 * settings.start_timeout)
        conn.send(("ready",))
        message = conn.recv()
        if message[0] != "start":
            return
        ctx.filter = _WriterFilter(message[1], message[2], log_foreign=False)  # the launcher logs them
        ctx.spin(conn)
    except rt.NodeFailure as exc:
        _send_quietly(conn, ("error", str(exc)))
        os._exit(1)
    except (EOFError, BrokenPipeError):
        os._exit(1)  # the launcher is gone: nothing to report to
    except BaseException as exc:  # noqa: BLE001 - reported to the launcher, then exit non-zero
        name = ctx.slot.node.get_name() if ctx and ctx.slot else f"#{index}"
        detail = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        frame = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
        if frame is not None:
            detail += f" (at {Path(frame.filename).name}:{frame.lineno} in {frame.name})"
        _log.error("node %s process failed", name, exc_info=exc)
        _send_quietly(conn, ("error", f"node '{name}' process failed: {detail}"))
        os._exit(1)
    finally:
        if ctx is not None:
            try:
                ctx.close()
            except Exception:  # noqa: BLE001 - best effort on the way out
                pass


#: Prefix of a node process's name (``ps -o comm``, /proc/PID/comm), e.g. ``fw-aero``.
PROCESS_PREFIX = "fw-"


def _name_process(node_name: str) -> None:
    """Name this process after its node (Linux keeps 15 characters), so that `ps`, `top` and
    `kill` find it: every node process otherwise shows as the forkserver's python."""
    try:
        with open("/proc/self/comm", "w") as comm:
            comm.write((PROCESS_PREFIX + node_name)[:15])
    except OSError:
        pass  # not Linux: the name is a convenience


def _send_quietly(conn: mpc.Connection, item: Any) -> None:
    try:
        conn.send(item)
    except (OSError, EOFError):
        pass


# ---------------------------------------------------------------------------------------------
# launcher side
# ---------------------------------------------------------------------------------------------


@dataclass
class _Child:
    index: int
    proc: Any
    conn: mpc.Connection
    name: str = ""
    endpoints: dict[str, Any] | None = None
    # last ("idle", pub_counts, recv_counts, timers_pending, end_reached, clock_ns)
    status: tuple[Any, ...] | None = None
    busy: bool = False  # working since its last idle report (a ("busy",) came after it)
    heard: float = dataclasses.field(default_factory=time.monotonic)  # last report (monotonic s)
    owed_since: float | None = None  # since when it has had work to do (see _check_answering)
    hung: bool = False  # beyond node_timeout: killed at once on stop, not asked

    def reader_qos(self) -> dict[str, QoSProfile]:
        """The QoS of each of the child's readers, by topic (from its hello)."""
        if not self.endpoints:
            return {}
        return {t: q for t, _, q in self.endpoints["subscribes"]}

    def take(self, message: tuple[Any, ...]) -> None:
        """Keep a report from the child's pipe (not an error)."""
        self.heard = time.monotonic()
        if message[0] == "busy":
            self.busy = True
        elif message[0] == "idle":
            self.status, self.busy = message, False


def run_dds(node_factories: Sequence[NodeFactory], *, settings: DdsSettings | None = None,
            recorder: Recorder | None = None, until: StopPredicate | None = None,
            end_ns: int | None = None, parameters: dict[str, dict[str, Any]] | None = None,
            progress: Progress | None = None, timeout: float | None = None) -> GraphResult:
    """Run every node in its own process on Cyclone DDS (see ``run_graph``)."""
    settings = settings or DdsSettings()
    # Resolve once here: a pid-derived id must be the launcher's, not each child's.
    token = f"{time.time_ns()}:{os.getpid()}:{os.urandom(4).hex()}"
    settings = dataclasses.replace(settings, domain_id=settings.resolved_domain(), graph_token=token)
    parameters = parameters or {}
    spawn = _process_context(node_factories)
    children: list[_Child] = []
    part: Participant | None = None
    sim_ns = 0
    wall0 = time.perf_counter()
    try:
        # First on the domain: the launcher's participant and its discovery readers, so that the
        # window in which it looks for another graph overlaps the nodes' building.
        part = Participant(settings, role="graph")
        claim = _DomainWatch(part)
        for index, factory in enumerate(node_factories):
            parent_end, child_end = spawn.Pipe()
            proc = spawn.Process(
                target=_child_main,
                args=(factory, index, settings, parameters, end_ns, child_end),
                name=f"flexwing-node-{index}",
                daemon=True,
            )
            proc.start()
            child_end.close()
            children.append(_Child(index, proc, parent_end))

        _gather(children, "hello", settings)
        _log.debug("hello after %.3f s", time.perf_counter() - wall0)
        names = [c.name for c in children]
        if len(set(names)) != len(names):
            raise TransportError(f"node names must be unique, got {names}")
        readers_of: dict[str, int] = {}
        types: dict[str, str] = {}
        qos_of: dict[str, QoSProfile] = {}
        for child in children:
            assert child.endpoints is not None
            for topic, typename, _ in child.endpoints["subscribes"]:
                readers_of[topic] = readers_of.get(topic, 0) + 1
                rt.check_topic_type(types, topic, typename, child.name)
            for topic, typename, qos in child.endpoints["publishes"]:
                rt.check_topic_type(types, topic, typename, child.name)
                qos_of.setdefault(topic, qos)

        # Another graph on the domain, or another process publishing what this one publishes:
        # refused now, while no node has published anything.
        claim.check(settings, token, set(qos_of))
        # The launcher's own readers record every published topic (with the writer's QoS, so a
        # best-effort writer still matches) and count deliveries for the quiescence test. Their
        # history is keep-all whatever the writer's: a keep-last reader drops the samples it had
        # not taken yet (two /tunnel/condition updates inside one poll), and the bag must not.
        own = {t: part.reader(t, types[t], dataclasses.replace(qos_of[t], history=History.KEEP_ALL))
               for t in qos_of}
        external = dict(settings.external_readers)
        for child in children:
            expected = {t: readers_of.get(t, 0) + 1 + external.get(t, 0)
                        for t, _, _ in child.endpoints["publishes"]}
            child.conn.send(("expect", expected))
        _gather(children, "ready", settings)
        _log.debug("ready after %.3f s", time.perf_counter() - wall0)
        ours = {g for c in children for g in c.endpoints["writer_guids"]}
        wall0 = time.perf_counter()
        for child in children:
            child.conn.send(("start", ours, set(qos_of)))
            child.heard = time.monotonic()  # node_timeout counts from here

        mask = _take_mask()
        own_refs = [(t, r._ref, types[t], r) for t, r in own.items()]
        writers = _WriterFilter(ours, set(qos_of), log_foreign=True)

        own_counts = {t: 0 for t in own}
        meter = ProgressMeter(progress, wall0)
        reason = None
        by_conn = {c.conn: c for c in children}
        by_sentinel = {c.proc.sentinel: c for c in children}
        def drain() -> str | None:
            """Take what the launcher's readers hold: record it, count it, track /clock."""
            nonlocal sim_ns
            stop = None
            for topic, ref, typename, reader in own_refs:
                got = _take_all(ref, mask, topic)
                for data, info in got:
                    if not info.valid_data or writers.foreign(topic, reader, info.publication_handle):
                        continue  # another graph's sample: never recorded, never counted
                    own_counts[topic] += 1
                    payload = unpad_payload(data)
                    stamp = info.source_timestamp
                    if typename == CLOCK_TYPE:
                        sim_ns = max(sim_ns, stamp)
                    if recorder is not None:
                        recorder(topic, typename, stamp, payload)
                    if until is not None and until(topic, typename, stamp, payload):
                        stop = "until"
            return stop

        give_up = None if timeout is None else wall0 + timeout
        watch = _StallWatch()
        while reason is None:
            ready = mpc.wait(list(by_conn) + list(by_sentinel), timeout=settings.poll)
            reason = drain()
            if give_up is not None and time.perf_counter() > give_up:
                raise rt.timed_out(timeout, sim_ns)
            for item in ready:
                if item in by_conn:
                    child = by_conn[item]
                    try:
                        while child.conn.poll():  # every report waiting, so none lags a round
                            message = child.conn.recv()
                            if message[0] == "error":
                                raise TransportError(message[1])
                            child.take(message)
                    except EOFError:
                        continue  # its sentinel reports the exit
                else:
                    child = by_sentinel[item]
                    child.proc.join(0.1)
                    _drain_errors(child)
                    # The sim time it died at: what the graph had reached. Let samples in
                    # flight land (they are recorded too), and take the others' final reports.
                    time.sleep(settings.poll)
                    drain()
                    _stop(children, settings)
                    died_ns = max([sim_ns] + [c.status[5] for c in children if c.status])
                    raise TransportError(
                        f"node '{child.name}' died (exit code {child.proc.exitcode}) at sim time "
                        f"{died_ns * 1e-9:.6f} s"
                    )
            meter.update(sim_ns)
            _check_answering(children, qos_of, settings, sim_ns)
            if reason is None:
                idle_for = watch.idle_for(children, own_counts)
                # after OVERWRITE_SETTLE s of calm, a shortfall a best-effort or keep-last pair
                # may leave is settled
                if _quiescent(children, own_counts, qos_of) or (
                        idle_for > OVERWRITE_SETTLE and _quiescent(children, own_counts, qos_of, overwrites=True)):
                    reason = "duration" if any(c.status[4] for c in children) else "quiescent"
                elif idle_for > settings.stall_timeout:
                    raise TransportError(_stall_report(children, own_counts, qos_of, settings, sim_ns))
        wall = time.perf_counter() - wall0
        # Stop the children now, collecting their final reports, and take what is still in the
        # launcher's readers, so the result's counts and sim time are final.
        _stop(children, settings)
        if reason == "until":
            drain()
        sim_ns = max([sim_ns] + [c.status[5] for c in children if c.status])
        meter.update(sim_ns, force=True)
        published = _published(children)
        delivered = sum(sum(c.status[2].values()) for c in children if c.status)
        return GraphResult(
            transport="dds", reason=reason, sim_time=sim_ns * 1e-9, wall_time=wall,
            published=published, delivered=delivered, nodes=tuple(c.name for c in children),
        )
    except KeyboardInterrupt as exc:
        _stop(children, settings)
        sim_ns = max([sim_ns] + [c.status[5] for c in children if c.status])
        raise TransportError(f"interrupted ({rt.signal_name(exc)}) at sim time {sim_ns * 1e-9:.6f} s") from None
    finally:
        _stop(children, settings)
        if part is not None:
            del part


_FORKSERVER_STARTED = False
#: s of calm after which a best-effort or keep-last shortfall is taken as dropped: far longer
#: than a sample spends in flight on loopback (well under 10 ms even on a loaded host).
OVERWRITE_SETTLE = 1.0


class _DomainWatch:
    """What the launcher hears on its domain: other participants (with their USER_DATA claims)
    and their writers, from the moment its participant exists."""

    def __init__(self, part: Participant) -> None:
        from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsParticipant, BuiltinTopicDcpsPublication

        self.since = time.monotonic()
        self.participants = BuiltinDataReader(part.dp, BuiltinTopicDcpsParticipant)
        self.publications = BuiltinDataReader(part.dp, BuiltinTopicDcpsPublication)

    def _alive(self, reader: Any) -> list:
        from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState

        cond = ReadCondition(reader, SampleState.Any | ViewState.Any | InstanceState.Alive)
        return list(reader.read(N=100_000, condition=cond))

    def check(self, settings: DdsSettings, token: str, topics: set[str]) -> None:
        """Refuse the run (DomainInUseError) when an older flexwing graph is on the domain, or
        another process publishes a topic of ``topics`` there; a newer graph refuses itself."""
        from cyclonedds.qos import Policy

        from flexwing_ros.errors import DomainInUseError
        from flexwing_ros.transport.dds_types import dds_topic_name

        wait = DISCOVERY_WINDOW - (time.monotonic() - self.since)
        if wait > 0:
            time.sleep(wait)
        mine = _claim_order(token)
        graph_of: dict[str, str] = {}  # participant key -> its graph's token (flexwing ones)
        for sample in self._alive(self.participants):
            data = sample.qos[Policy.Userdata].data if Policy.Userdata in sample.qos else b""
            text = bytes(data).decode("utf-8", "replace")
            if text.startswith(CLAIM_PREFIX) and " " in text:
                graph_of[str(sample.key)] = text.split(" ", 1)[1]
        domain = settings.domain_id
        choose = (f"so this run stops before publishing anything; give it a domain of its own "
                  f"(run.dds.domain_id in the config, or ${DOMAIN_ENV}), e.g. {_another_domain(domain)}")
        older = sorted({t for t in graph_of.values() if t != token and _claim_order(t) < mine}, key=_claim_order)
        if older:
            pid = older[0].split(":")[1] if older[0].count(":") >= 2 else "?"
            raise DomainInUseError(f"DDS domain {domain} is in use by another flexwing graph (launcher pid {pid}), "
                                   f"{choose}")
        names = {dds_topic_name(t): t for t in topics}
        for pub in self._alive(self.publications):
            topic = names.get(pub.topic_name)
            if topic is None:
                continue
            owner = graph_of.get(str(pub.participant_key))
            if owner is not None and (owner == token or _claim_order(owner) > mine):
                continue  # ours, or a newer graph's (which refuses itself)
            raise DomainInUseError(f"another process publishes {topic} on DDS domain {domain} (writer {pub.key}): "
                                   f"two graphs on one domain take each other's messages, {choose}")


def _claim_order(token: str) -> tuple[int, str]:
    """Older claims first: by the launcher's start time, then the token."""
    head = token.split(":", 1)[0]
    return (int(head) if head.isdigit() else 0, token)


def _another_domain(domain: int | None) -> int:
    """A domain to suggest instead of ``domain`` (the pid-derived default's rule, 1..200)."""
    other = 1 + os.getpid() % 200
    return other if other != domain else 1 + (other % 200)


def _process_context(node_factories: Sequence[NodeFactory]) -> Any:
    """Node processes fork from a forkserver that has imported the transport, numpy, the
    typestore and the factories' modules once; each node then starts in milliseconds instead of
    re-importing everything (spawn semantics: factories must pickle; no DDS state is inherited,
    since the server never creates a participant)."""
    global _FORKSERVER_STARTED
    ctx = mp.get_context("forkserver")
    if not _FORKSERVER_STARTED:
        modules = {"flexwing_ros.transport.dds", "flexwing_ros.transport.dds_types"}
        for factory in node_factories:
            module = getattr(factory, "__module__", None) or getattr(getattr(factory, "func", None), "__module__", None)
            if module and module != "__main__":
                modules.add(module)
        ctx.set_forkserver_preload(sorted(modules))
        _FORKSERVER_STARTED = True
    return ctx


def _gather(children: list[_Child], kind: str, settings: DdsSettings) -> None:
    deadline = time.monotonic() + settings.start_timeout
    pending = {c.conn: c for c in children}
    while pending:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            late = ", ".join(c.name or f"#{c.index}" for c in pending.values())
            raise TransportError(f"node(s) {late} did not report '{kind}' within {settings.start_timeout:.0f} s")
        sentinels = {c.proc.sentinel: c for c in pending.values()}
        for item in mpc.wait(list(pending) + list(sentinels), timeout=min(remaining, 0.5)):
            if item in sentinels:
                child = sentinels[item]
                child.proc.join(0.5)
                _drain_errors(child)
                raise TransportError(
                    f"node '{child.name or '#%d' % child.index}' died during start-up "
                    f"(exit code {child.proc.exitcode})"
                )
            child = pending[item]
            try:
                message = child.conn.recv()
            except EOFError:
                continue
            if message[0] == "error":
                raise TransportError(message[1])
            if message[0] == kind:
                if kind == "hello":
                    child.name, child.endpoints = message[1], message[2]
                del pending[item]


def _drain_errors(child: _Child) -> None:
    """A child that died after reporting its error: raise that error rather than 'died'.

    Status reports still in the pipe are consumed too, so the caller sees the latest clock.
    """
    try:
        while child.conn.poll():
            message = child.conn.recv()
            if message[0] == "error":
                raise TransportError(message[1])
            child.take(message)
    except (EOFError, OSError):
        pass


def _published(children: list[_Child]) -> dict[str, int]:
    """Samples published per topic by the whole graph, from the children's last reports."""
    published: dict[str, int] = {}
    for child in children:
        for topic, n in child.status[1].items() if child.status else ():
            published[topic] = published.get(topic, 0) + n
    return published


def _may_drop(writer: QoSProfile | None, reader: QoSProfile | None) -> bool:
    """Whether a pair may lose samples for good: best effort, or a keep-last history. Such a
    shortfall is accepted only once calm (``_quiescent(overwrites=True)``): before that the
    sample may merely be in flight, and stopping then would cut the end of the run."""
    pair = [q for q in (writer, reader) if q is not None]
    return any(q.reliability is Reliability.BEST_EFFORT or q.history is History.KEEP_LAST for q in pair)


def _owes_work(child: _Child, published: dict[str, int], qos_of: dict[str, QoSProfile]) -> bool:
    """Whether the child has work it has not reported done: it said it was busy, it has not
    reported since it started, or a topic it reads has samples (that cannot be dropped) beyond
    the count it last reported."""
    if child.busy or child.status is None:
        return True
    reader_qos = child.reader_qos()
    return any(published.get(topic, 0) > n and not _may_drop(qos_of.get(topic), reader_qos.get(topic))
               for topic, n in child.status[2].items())


def _check_answering(children: list[_Child], qos_of: dict[str, QoSProfile], settings: DdsSettings,
                     sim_ns: int, now: float | None = None) -> None:
    """Fail the run when a node has had work for longer than ``node_timeout`` without a word:
    one callback that long, or a process that was stopped (SIGSTOP) or hangs. The time counts
    from its last report, or from when the work reached it if that is later."""
    now = time.monotonic() if now is None else now
    published = _published(children)
    for child in children:
        if not _owes_work(child, published, qos_of):
            child.owed_since = None
            continue
        if child.owed_since is None:
            child.owed_since = now
        # busy (or not yet idle since the start): its last word said so; otherwise the work
        # reached it after its last word, when the launcher learnt of it
        since = child.heard if child.busy or child.status is None else max(child.heard, child.owed_since)
        silent = now - since
        if silent > settings.node_timeout:
            child.hung = True
            raise TransportError(
                f"node '{child.name}' has not answered for {silent:.1f} s at sim time {sim_ns * 1e-9:.6f} s "
                f"(run.dds.node_timeout is {settings.node_timeout:g} s): it is stuck in one callback or its "
                f"process (pid {child.proc.pid}) is stopped; the run is abandoned")


def _quiescent(children: list[_Child], own_counts: dict[str, int],
               qos_of: dict[str, QoSProfile], overwrites: bool = False) -> bool:
    """Every child idle without wall timers, and every published sample taken by every reader.

    Every count must match; with ``overwrites`` (after a calm), a pair that may drop by design
    (best effort, keep-last) may fall short, never get more.
    """
    if any(c.status is None or c.status[3] or c.busy for c in children):
        return False
    published = _published(children)

    may_drop = _may_drop

    def settled(got: int, sent: int, drops: bool) -> bool:
        return got == sent or (overwrites and drops and got < sent)

    # the launcher's recording readers are keep-all: only the writer's QoS can drop for them
    for topic, n in published.items():
        if not settled(own_counts.get(topic, 0), n, may_drop(qos_of.get(topic), None)):
            return False
    for child in children:
        reader_qos = child.reader_qos()
        for topic, n in child.status[2].items():
            if not settled(n, published.get(topic, 0), may_drop(qos_of.get(topic), reader_qos.get(topic))):
                return False
    return True


class _StallWatch:
    """Notices a graph that has gone idle without settling.

    Every node process idle with no wall timer, and nothing it reports or the launcher records
    changing for ``timeout`` s, yet the counts of ``_quiescent`` disagree: no sample can still
    be in flight, so the graph would wait for ever. That happens when another graph shares the
    DDS domain (its samples arrive here too), or when a node stopped answering without failing.
    (A best-effort or keep-last pair may legitimately fall short: the sample was dropped, or a
    reader's history overwrote it. After OVERWRITE_SETTLE s of such calm that counts as quiescent.)
    """

    def __init__(self) -> None:
        self.snapshot: tuple[Any, ...] | None = None
        self.since = time.monotonic()

    def idle_for(self, children: list[_Child], own_counts: dict[str, int]) -> float:
        """s for which every node has been idle, with no wall timer, and nothing has changed."""
        now = time.monotonic()
        snapshot = (tuple(own_counts.values()), tuple((c.status, c.busy) for c in children))
        if snapshot != self.snapshot:
            self.snapshot, self.since = snapshot, now
            return 0.0
        idle = all(c.status is not None and not c.status[3] and not c.busy for c in children)
        return now - self.since if idle else 0.0


def _stall_report(children: list[_Child], own_counts: dict[str, int],
                  qos_of: dict[str, QoSProfile], settings: DdsSettings, sim_ns: int) -> str:
    """What disagrees, topic by topic, and the likely cause."""
    published = _published(children)
    lines = []
    foreign = False
    for topic in sorted(published):
        if qos_of.get(topic) is not None and qos_of[topic].reliability is Reliability.BEST_EFFORT:
            continue
        readers = [f"{c.name} {c.status[2][topic]}" for c in children if topic in c.status[2]]
        seen = [own_counts.get(topic, 0)] + [c.status[2][topic] for c in children if topic in c.status[2]]
        foreign |= any(n > published[topic] for n in seen)
        if any(n != published[topic] for n in seen):
            lines.append(f"{topic}: published {published[topic]}, recorded {own_counts.get(topic, 0)}"
                         + "".join(f", {r}" for r in readers))
    for child in children:
        for topic, n in child.status[2].items():
            if topic not in published and n:
                foreign = True
                lines.append(f"{topic}: published 0 by this graph, yet {child.name} received {n}")
    cause = (f"another process is publishing on DDS domain {settings.domain_id}; give this run a "
             f"domain of its own (run.dds.domain_id in the config, or ${DOMAIN_ENV})" if foreign else
             "samples lost in transport, or a node that stopped answering without failing")
    return (f"the graph stalled at sim time {sim_ns * 1e-9:.6f} s: every node idle for "
            f"{settings.stall_timeout:.0f} s but the message counts disagree ("
            + "; ".join(lines or ["no topic differs"]) + f"): {cause}")


def _stop(children: list[_Child], settings: DdsSettings) -> None:
    """Ask every child to stop, keep its final report, then make sure it is gone (idempotent)."""
    live = [c for c in children if not c.conn.closed]
    for child in live:
        if child.hung:  # it would not answer: do not wait stop_timeout for it
            child.proc.kill()
        _send_quietly(child.conn, ("stop",))
    deadline = time.monotonic() + settings.stop_timeout
    for child in live:
        try:
            while child.conn.poll(max(0.0, deadline - time.monotonic())):
                child.take(child.conn.recv())
        except (EOFError, OSError):
            pass  # it exited: its end of the pipe is closed
        child.proc.join(max(0.0, deadline - time.monotonic()))
    for child in live:
        if child.proc.is_alive():  # it ignores SIGTERM (the launcher owns it): kill it
            child.proc.kill()
            child.proc.join(1.0)
        child.conn.close()
