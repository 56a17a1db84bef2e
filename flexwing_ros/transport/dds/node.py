"""A node process of the dds transport: one participant, its nodes (one, or several composed in
one process, as a ROS 2 component container), one spin loop (:func:`_child_main` is its entry
point; the launcher is :mod:`flexwing_ros.transport.dds.launcher`).

Nodes composed in one process still talk over DDS topics: every sample is written to DDS (the
launcher's recorder and the other processes read it there), and the process's own subscribers
get the published message itself from an in-process FIFO queue, in inproc's order (one delivery
per subscribing node, in build order). The process's DDS readers ignore its own writers
(``IgnoreLocal.Process``), as rclcpp's intra-process delivery does, so nothing arrives twice."""

from __future__ import annotations

import collections
import logging
import multiprocessing.connection as mpc
import os
import signal
import struct
import time
import traceback
from pathlib import Path
from typing import Any

from flexwing_ros import msgs
from flexwing_ros.blas import limit_blas_threads
from flexwing_ros.errors import TransportError
from flexwing_ros.transport import _runtime as rt
from flexwing_ros.transport.api import (
    CLOCK_TOPIC,
    CLOCK_TYPE,
    LOCKSTEP,
    Node,
    NodeFactory,
    Publisher,
    QoSProfile,
    Subscription,
    Timer,
    record_stamp_ns,
)
from flexwing_ros.transport.dds import cyclone_adapter as cyclone
from flexwing_ros.transport.dds.decode import decoder
from flexwing_ros.transport.dds.domain import _WriterFilter
from flexwing_ros.transport.dds.protocol import Busy, Error, Expect, Hello, Idle, Ready, Start, Stop
from flexwing_ros.transport.dds.settings import DdsSettings, Participant, pad_payload

# The transport's one logger name (the package's), whichever of its modules logs.
_log = logging.getLogger("flexwing_ros.transport.dds")

#: A node process reports "idle" to the launcher after this long without work (ns). Longer than
#: a lock step's gap between two messages to one node (a node of a running graph then reports
#: nothing: no pickle, pipe write or launcher wake-up per step), short beside a run's length (a
#: run's end is noticed this much later).
REPORT_AFTER_NS = 10_000_000


#: s between two looks at the launcher's pipe while a node works without an idle moment.
PIPE_CHECK_S = 0.005


def clock_ns(data: bytes) -> int:
    """The time a rosgraph_msgs/Clock CDR sample carries, ns (its only field: a Time, int32 sec
    and uint32 nanosec after the 4-byte encapsulation header, in the byte order it names)."""
    sec, nanosec = struct.unpack_from("<iI" if data[1] & 1 else ">iI", data, 4)
    return sec * 1_000_000_000 + nanosec


class DdsContext:
    """Context of a node process: one participant, its nodes, one spin loop."""

    def __init__(self, settings: DdsSettings, parameters: dict[str, dict[str, Any]],
                 end_ns: int | None) -> None:
        self.settings = settings
        self.parameters = parameters
        self.end_ns = end_ns
        self.part = Participant(settings)
        self.slots: list[rt.NodeSlot] = []
        self.writers: dict[str, Any] = {}
        self.write_qos: dict[str, QoSProfile] = {}
        self.readers: dict[str, tuple[Any, str]] = {}
        self.read_qos: dict[str, QoSProfile] = {}
        self.types: dict[str, str] = {CLOCK_TOPIC: CLOCK_TYPE}
        self.pub_counts: dict[str, int] = {}
        self.recv_counts: dict[str, int] = {}
        # topic -> the nodes of this process that read it (as inproc routes: build order; every
        # node on sim time reads /clock); what this process publishes there is delivered locally
        self.routes: dict[str, list[rt.NodeSlot]] = {}
        # the in-process deliveries: (node, topic, message, clock ns or None), FIFO
        self.queue: collections.deque[tuple[rt.NodeSlot, str, Any, int | None]] = collections.deque()
        self.started = False
        self.end_reached = False
        self.current = rt.Current()
        self.filter: _WriterFilter | None = None  # set at start: drops other graphs' samples

    @property
    def slot(self) -> rt.NodeSlot | None:
        """The process's first node (the only one unless nodes are composed)."""
        return self.slots[0] if self.slots else None

    def names(self) -> list[str]:
        return [s.node.get_name() for s in self.slots]

    # --- Context protocol ---
    def parameters_for(self, node_name: str) -> dict[str, Any]:
        return self.parameters.get(node_name, {})

    def create_backend(self, node: Node) -> DdsContext:
        rt.attach_slot(self.slots, node, self._route, CLOCK_TOPIC)
        return self

    def _route(self, topic: str, slot: rt.NodeSlot) -> None:
        targets = self.routes.setdefault(topic, [])
        if slot not in targets:
            targets.append(slot)

    def _slot_of(self, node: Node) -> rt.NodeSlot:
        return next(s for s in self.slots if s.node is node)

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
        write = cyclone.raw_write(self.writers[pub.topic_name])
        typename = pub.typename
        topic = pub.topic_name
        node = pub.node
        counts, recv = self.pub_counts, self.recv_counts
        routes = self.routes.setdefault(topic, [])  # filled in as subscriptions are made; same list
        queue_append = self.queue.append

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
            ret = write(data, record_stamp_ns(node, typename, msg))
            if ret < 0:
                raise TransportError(f"DDS write on {topic} failed with code {ret}")
            counts[topic] += 1
            if routes:  # read in this process: the message itself, no DDS round trip
                recv[topic] += 1
                for slot in routes:
                    queue_append((slot, topic, msg, None))

        pub._send = send

    def add_subscription(self, sub: Subscription) -> None:
        rt.check_not_started(self.started, sub.node, "subscription")
        rt.check_topic_type(self.types, sub.topic_name, sub.typename, sub.node.get_name())
        slot = self._slot_of(sub.node)
        slot.add(sub)
        self._route(sub.topic_name, slot)
        self._ensure_reader(sub.topic_name, sub.typename, sub.qos)

    def add_timer(self, timer: Timer) -> None:
        """Polled by the spin loop."""

    def _ensure_reader(self, topic: str, typename: str, qos: QoSProfile) -> None:
        if topic not in self.readers:
            # ignore_local: this process's own samples come through its queue (see the module)
            self.readers[topic] = (self.part.reader(topic, typename, qos, ignore_local=True), typename)
            decoder(typename)  # its deserializer now, not at the first sample
            self.read_qos[topic] = qos
            self.recv_counts[topic] = 0

    # --- lifecycle ---
    def endpoints(self) -> dict[str, Any]:
        if any(s.node.get_clock().use_sim_time for s in self.slots):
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
                        f"node '{'+'.join(self.names())}': {topic} matched {have} of {count} "
                        f"readers within {timeout:.0f} s"
                    )
                time.sleep(0.01)

    def _next_wall_deadline(self) -> int | None:
        deadlines = [d for d in (s.next_wall_deadline() for s in self.slots) if d is not None]
        return min(deadlines) if deadlines else None

    def spin(self, conn: mpc.Connection) -> None:
        """Execute until the launcher says stop (or disappears)."""
        from cyclonedds.core import ReadCondition, WaitSet

        slots, current, queue = self.slots, self.current, self.queue
        mask = cyclone.any_sample_mask()
        waitset = WaitSet(self.part.dp)
        conditions = []
        wakers = self._wakers()
        for topic, (reader, _) in self.readers.items():
            if topic not in wakers:
                continue
            cond = ReadCondition(reader, mask)
            waitset.attach(cond)
            conditions.append(cond)
        readers = [(topic, cyclone.raw_take(reader), decoder(typename), reader, self.routes.get(topic, []))
                   for topic, (reader, typename) in self.readers.items()]
        filt = self.filter
        recv = self.recv_counts
        # Nodes that need /clock only for their clock (no subscription to it, no sim timers)
        # have it set from the sample's two fields: no message built per step.
        clock_only = CLOCK_TOPIC in self.readers and CLOCK_TOPIC not in wakers
        self.started = True
        for slot in slots:  # in build order, as inproc; their publications queue up
            rt.call(slot.node, current, slot.node.start)
        # Idle reports feed the launcher's quiescence test. They are sent once the process has
        # been idle for REPORT_AFTER, not after every batch: in a running lock-step graph each
        # node idles only briefly between messages, and a report per message would cost the
        # graph a pickle and a pipe write per hop.
        dirty = True
        heartbeat = min(1.0, self.settings.node_timeout / 4)  # s between "still working" notes
        said = time.monotonic()  # when the launcher last heard from this process
        checked = said  # when the pipe was last looked at
        monotonic = time.monotonic
        popleft = queue.popleft
        # Samples taken from DDS wait here and enter the queue one at a time, each once the
        # queue is empty: what a sample causes inside this process (a composed node's
        # publication) is delivered before the next sample, as inproc orders it. Queued all at
        # once, a batch of states would reach a synchronizer ahead of the readings they cause,
        # and a lagging process would overflow its queue of pending stamps.
        inbox: collections.deque = collections.deque()
        while True:
            deadline = self._next_wall_deadline()
            if not queue and not inbox:
                wait_ns = REPORT_AFTER_NS if dirty else 20_000_000
                if deadline is not None:
                    wait_ns = max(0, min(wait_ns, deadline - time.time_ns()))
                waitset.wait(wait_ns)
            batch = []
            for topic, take, decode, reader, routes in readers:
                got = take(mask, 64)
                if isinstance(got, int):
                    raise TransportError(f"DDS take on {topic} failed with code {got}")
                for data, info in got:
                    if not info.valid_data:
                        continue
                    if filt is not None and filt.foreign(topic, reader, info.publication_handle):
                        continue  # another graph's sample (see _DomainWatch)
                    batch.append((info.source_timestamp, topic != CLOCK_TOPIC, topic, decode, data, routes))
            worked = bool(batch) or bool(queue) or bool(inbox)
            timer_due = deadline is not None and time.time_ns() >= deadline
            if (worked or timer_due) and (not dirty or monotonic() - said > heartbeat):
                # Leaving a reported idle: say so first, so that a callback running longer than
                # the launcher's stall timeout is not mistaken for a stalled graph. Working on
                # without an idle moment: say so now and then, so the launcher's node_timeout
                # measures one callback, not a run of them.
                conn.send(Busy())
                said = monotonic()
            if batch:
                # Within one wake-up, deliver in publication sim-time order, /clock first on ties;
                # after what this process has queued itself (FIFO).
                batch.sort(key=lambda item: item[:2])
                for _, _, topic, decode, data, routes in batch:
                    recv[topic] += 1
                    inbox.append((topic, decode, data, routes))
            # Run the queue, the deliveries it causes included, for at most PIPE_CHECK_S at a
            # time: composed nodes of a lock-step loop keep it full for the whole run, and the
            # heartbeat, the pipe and the DDS readers must still be looked at.
            if queue or inbox:
                until = monotonic() + PIPE_CHECK_S
                while queue or inbox:
                    if not queue:
                        topic, decode, data, routes = inbox.popleft()
                        if clock_only and topic == CLOCK_TOPIC:
                            now = clock_ns(data)
                            for slot in routes:
                                queue.append((slot, topic, None, now))
                        else:
                            msg = decode(data)
                            for slot in routes:
                                queue.append((slot, topic, msg, None))
                        continue
                    slot, topic, msg, now = popleft()
                    if now is None:
                        slot.deliver(topic, msg, current)
                    else:
                        clock = slot.node.get_clock()
                        if now > clock.now().nanoseconds:
                            clock._set(now)
                    if monotonic() > until:
                        break
            if timer_due:
                wall_now = time.time_ns()
                for slot in slots:
                    slot.fire_wall_timers(wall_now, current)
                worked = True
            if worked or queue or inbox:
                dirty = True
            elif dirty:
                self._report(conn)
                said = monotonic()
                dirty = False
            # The pipe (Stop, or a launcher gone) is looked at when idle, or every
            # PIPE_CHECK_S while working: a poll per wake-up cost as much as the take.
            if not worked or monotonic() - checked > PIPE_CHECK_S:
                checked = monotonic()
                if conn.poll() and isinstance(conn.recv(), Stop):
                    self._report(conn)  # final counts and clock for the launcher's result
                    return

    def _wakers(self) -> set[str]:
        """The topics whose samples wake this process. /clock only when one of its nodes reads it
        itself or has timers: a node that needs /clock only for its clock (every sim-time
        node) takes it when another sample wakes it, and before it reports idle. Every /clock
        waking every node process (seven on the tunnel graph) cost a wake-up each per step.
        /clock t_n still reaches the node before the samples stamped after it: a wake-up takes
        every reader and delivers in stamp order, /clock first on ties."""
        topics = set(self.readers)
        if not any(CLOCK_TOPIC in s.by_topic or s.node.timers for s in self.slots):
            topics.discard(CLOCK_TOPIC)
        return topics

    def _report(self, conn: mpc.Connection) -> None:
        """Tell the launcher this process is idle, with its counts and its nodes' clock."""
        nodes = [s.node for s in self.slots]
        conn.send(Idle(published=dict(self.pub_counts), received=dict(self.recv_counts),
                       timers=self._timers_pending(), ended=self.end_reached,
                       clock_ns=max((rt.node_time_ns(n) for n in nodes), default=0),
                       pacing=rt.pacing_report(nodes)))

    def _timers_pending(self) -> bool:
        return self._next_wall_deadline() is not None

    def close(self) -> None:
        try:
            for slot in self.slots:
                slot.node.destroy_node()
        finally:
            self.readers.clear()
            self.writers.clear()
            self.part.close()  # the process ends with os._exit: delete the DDS entities first


def _child_main(factories: list[NodeFactory], index: int, settings: DdsSettings,
                parameters: dict[str, dict[str, Any]], end_ns: int | None,
                conn: mpc.Connection) -> None:
    """Entry point of a node process: builds its nodes (one per factory, in order) and spins.
    ``index``: the graph position of its first factory (names a node that failed to build)."""
    # The launcher owns SIGINT and SIGTERM (a terminal's ^C and `timeout` signal the whole
    # process group): it stops every child in order and reports the sim time. A child whose
    # launcher is gone notices its closed pipe and exits.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    limit_blas_threads(settings.blas_threads)
    ctx: DdsContext | None = None
    try:
        ctx = DdsContext(settings, parameters, end_ns)
        for factory in factories:
            factory(ctx)
        # The set-up's heap (models, kernels, modules) lives until the process exits: moved out
        # of the collector's sight (during the set-up, not the run), a full collection while
        # the graph runs walks only what the steps allocate (over the whole heap one cost tens
        # of ms: a late step).
        rt.FrozenHeap().freeze()  # never released: the process ends with the run
        names = ctx.names()
        _name_process(names)
        conn.send(Hello(names[0] if len(names) == 1 else "+".join(names), ctx.endpoints(), tuple(names)))
        expect = conn.recv()
        if not isinstance(expect, Expect):
            return
        ctx.wait_matched(expect.readers, 0.8 * settings.start_timeout)
        conn.send(Ready())
        start = conn.recv()
        if not isinstance(start, Start):
            return
        ctx.filter = _WriterFilter(start.ours, start.topics, log_foreign=False)  # the launcher logs them
        if start.nice:
            _lower_priority(start.nice)
        ctx.spin(conn)
    except rt.NodeFailure as exc:
        _send_quietly(conn, Error(str(exc)))
        os._exit(1)
    except (EOFError, BrokenPipeError):
        os._exit(1)  # the launcher is gone: nothing to report to
    except BaseException as exc:  # noqa: BLE001 - reported to the launcher, then exit non-zero
        name = ctx.names()[-1] if ctx and ctx.slots else f"#{index}"
        detail = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        frame = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
        if frame is not None:
            detail += f" (at {Path(frame.filename).name}:{frame.lineno} in {frame.name})"
        _log.error("node %s process failed", name, exc_info=exc)
        _send_quietly(conn, Error(f"node '{name}' process failed: {detail}"))
        os._exit(1)
    finally:
        if ctx is not None:
            try:
                ctx.close()
            except Exception:  # noqa: BLE001 - best effort on the way out
                pass


#: Prefix of a node process's name (``ps -o comm``, /proc/PID/comm), e.g. ``fw-aero``.
PROCESS_PREFIX = "fw-"


def process_name(node_names: list[str]) -> str:
    """A node process's name: ``fw-<node>``, or ``fw-<first node>+<how many more>`` for nodes
    composed in one process (Linux keeps 15 characters)."""
    more = f"+{len(node_names) - 1}" if len(node_names) > 1 else ""
    return (PROCESS_PREFIX + node_names[0])[:15 - len(more)] + more


def _name_process(node_names: list[str]) -> None:
    """Name this process after its node(s), so that `ps`, `top` and `kill` find it: every node
    process otherwise shows as the forkserver's python."""
    try:
        with open("/proc/self/comm", "w") as comm:
            comm.write(process_name(node_names))
    except OSError:
        pass  # not Linux: the name is a convenience


def _lower_priority(nice: int) -> None:
    """Lower this process's CPU priority by ``nice``: every thread's, Cyclone's receive threads
    included (Linux keeps a niceness per thread, and they were started with the participant)."""
    try:
        tids = [int(t) for t in os.listdir("/proc/self/task")]
    except OSError:
        tids = [0]  # not Linux: the calling thread (the process, where niceness is per process)
    for tid in tids:
        try:
            os.setpriority(os.PRIO_PROCESS, tid, min(19, os.getpriority(os.PRIO_PROCESS, tid) + nice))
        except OSError:
            pass  # a thread that has exited, or no permission: a priority is a preference


def _send_quietly(conn: mpc.Connection, item: Any) -> None:
    try:
        conn.send(item)
    except (OSError, EOFError):
        pass
