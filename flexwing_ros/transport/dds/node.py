"""A node process of the dds transport: one participant, one node, one spin loop
(:func:`_child_main` is its entry point; the launcher is :mod:`flexwing_ros.transport.dds.launcher`)."""

from __future__ import annotations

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
        write = cyclone.raw_write(self.writers[pub.topic_name])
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
            ret = write(data, record_stamp_ns(node, typename, msg))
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
        from cyclonedds.core import ReadCondition, WaitSet

        assert self.slot is not None
        slot, current = self.slot, self.current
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
        readers = [(topic, cyclone.raw_take(reader), decoder(typename), reader)
                   for topic, (reader, typename) in self.readers.items()]
        filt = self.filter
        recv = self.recv_counts
        # A node that needs /clock only for its clock (no subscription of its own, no sim
        # timers) has it set from the sample's two fields: no message built per step.
        clock_only = CLOCK_TOPIC in self.readers and CLOCK_TOPIC not in wakers
        clock = slot.node.get_clock()
        self.started = True
        rt.call(slot.node, current, slot.node.start)
        # Idle reports feed the launcher's quiescence test. They are sent once the process has
        # been idle for REPORT_AFTER, not after every batch: in a running lock-step graph each
        # node idles only briefly between messages, and a report per message would cost the
        # graph a pickle and a pipe write per hop.
        dirty = True
        heartbeat = min(1.0, self.settings.node_timeout / 4)  # s between "still working" notes
        said = time.monotonic()  # when the launcher last heard from this process
        checked = said  # when the pipe was last looked at
        while True:
            deadline = slot.next_wall_deadline()
            wait_ns = REPORT_AFTER_NS if dirty else 20_000_000
            if deadline is not None:
                wait_ns = max(0, min(wait_ns, deadline - time.time_ns()))
            waitset.wait(wait_ns)
            batch = []
            for topic, take, decode, reader in readers:
                got = take(mask, 64)
                if isinstance(got, int):
                    raise TransportError(f"DDS take on {topic} failed with code {got}")
                for data, info in got:
                    if not info.valid_data:
                        continue
                    if filt is not None and filt.foreign(topic, reader, info.publication_handle):
                        continue  # another graph's sample (see _DomainWatch)
                    batch.append((info.source_timestamp, topic != CLOCK_TOPIC, topic, decode, data))
            worked = bool(batch)
            timer_due = deadline is not None and time.time_ns() >= deadline
            if (worked or timer_due) and (not dirty or time.monotonic() - said > heartbeat):
                # Leaving a reported idle: say so first, so that a callback running longer than
                # the launcher's stall timeout is not mistaken for a stalled graph. Working on
                # without an idle moment: say so now and then, so the launcher's node_timeout
                # measures one callback, not a run of them.
                conn.send(Busy())
                said = time.monotonic()
            if batch:
                # Within one wake-up, deliver in publication sim-time order, /clock first on ties.
                batch.sort(key=lambda item: item[:2])
                for _, _, topic, decode, data in batch:
                    recv[topic] += 1
                    if clock_only and topic == CLOCK_TOPIC:
                        now = clock_ns(data)
                        if now > clock.now().nanoseconds:
                            clock._set(now)
                        continue
                    slot.deliver(topic, decode(data), current)
            if timer_due:
                slot.fire_wall_timers(time.time_ns(), current)
                worked = True
            if worked:
                dirty = True
            elif dirty:
                self._report(conn)
                said = time.monotonic()
                dirty = False
            # The pipe (Stop, or a launcher gone) is looked at when idle, or every
            # PIPE_CHECK_S while working: a poll per wake-up cost as much as the take.
            if not worked or time.monotonic() - checked > PIPE_CHECK_S:
                checked = time.monotonic()
                if conn.poll() and isinstance(conn.recv(), Stop):
                    self._report(conn)  # final counts and clock for the launcher's result
                    return

    def _wakers(self) -> set[str]:
        """The topics whose samples wake this process. /clock only when the node reads it itself
        or has sim-time timers: a node that needs /clock only for its clock (every sim-time
        node) takes it when another sample wakes it, and before it reports idle. Every /clock
        waking every node process (seven on the tunnel graph) cost a wake-up each per step.
        /clock t_n still reaches the node before the samples stamped after it: a wake-up takes
        every reader and delivers in stamp order, /clock first on ties."""
        assert self.slot is not None
        node = self.slot.node
        topics = set(self.readers)
        if CLOCK_TOPIC not in self.slot.by_topic and not node.timers:
            topics.discard(CLOCK_TOPIC)
        return topics

    def _report(self, conn: mpc.Connection) -> None:
        """Tell the launcher this process is idle, with its counts and its node's clock."""
        assert self.slot is not None
        conn.send(Idle(published=dict(self.pub_counts), received=dict(self.recv_counts),
                       timers=self._timers_pending(), ended=self.end_reached,
                       clock_ns=rt.node_time_ns(self.slot.node), pacing=rt.pacing_report([self.slot.node])))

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
        conn.send(Hello(node.get_name(), ctx.endpoints()))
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
        name = ctx.slot.node.get_name() if ctx and ctx.slot else f"#{index}"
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


def _name_process(node_name: str) -> None:
    """Name this process after its node (Linux keeps 15 characters), so that `ps`, `top` and
    `kill` find it: every node process otherwise shows as the forkserver's python."""
    try:
        with open("/proc/self/comm", "w") as comm:
            comm.write((PROCESS_PREFIX + node_name)[:15])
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
