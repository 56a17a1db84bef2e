"""The inproc transport: every node in this process on one deterministic single-threaded executor.

Delivery is FIFO over the whole graph: a publish appends one delivery per matching subscription
(nodes in factory order, subscriptions in creation order) to a single queue, and the executor
pops deliveries one at a time. Nothing is ever dropped and nothing runs concurrently, so the
same graph and inputs give the same sequence of callbacks, bit for bit.

Messages are passed by reference (no copy, no serialization unless a recorder or a stop
predicate asks for the bytes): a publisher must not mutate a message after publishing it, and
a subscriber must treat what it receives as read-only.

With ``threads=2`` the graph's sink nodes (those on sim time whose messages only other sink nodes
read, never /clock: the tunnel's instruments) run on a second thread, beside the rest, and the
result is the same as on one thread, record for record. The executor still pops the one FIFO
queue in order; a delivery to a sink node is collected instead of run, and the run of such
deliveries is handed to the worker as one batch just before the next delivery to a node of the
main thread. The batch is the serial executor's own order: its records take their place in the
record stream at the hand-off (records the main thread makes meanwhile wait in a buffer), and the
deliveries its callbacks cause go where the serial executor would have queued them, the queue's
tail at the hand-off (a marker holds that place). So the bag, the callbacks each node sees and
their order, and every failure message are those of the one-thread run. A callback raising on the
worker ends the run as on one thread: the records the serial order puts before the failure are
written, those after it are dropped.
"""

from __future__ import annotations

import collections
import functools
import sys
import threading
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
                 end_ns: int | None = None, threads: int = 1) -> None:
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
        self.threads = threads
        self.lane: _Lane | None = None
        # the record stream while the worker runs: records and batches (whose records go in their
        # place) not yet handed to the recorder; empty on one thread
        self.stream: collections.deque[Any] = collections.deque()

    def _attach(self, node: Node) -> _Backend:
        return _Backend(self, rt.attach_slot(self.slots, node, self._route, CLOCK_TOPIC))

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
            lane = graph.lane
            if lane is not None and lane.on_worker():
                lane.send(topic, typename, pub, rule, serialize, routes, msg)
                return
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
                if graph.stream:  # the worker's batches before this record are not all written yet
                    graph.stream.append((topic, typename, stamp, data))
                    for slot in routes:
                        queue_append((slot, topic, msg))
                    return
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
        lane: _Lane | None = None
        interval = sys.getswitchinterval()
        heap = rt.FrozenHeap()
        try:
            self.started = True
            for slot in self.slots:
                rt.call(slot.node, current, slot.node.start)
            heap.freeze()  # the set-up is done: full collections need not walk its heap again
            sinks = self._worker_slots() if self.threads > 1 and self.until is None else frozenset()
            if sinks:
                lane = self.lane = _Lane(self, sinks)
                # the main thread waits for the GIL at most this long when its compiled kernels
                # return while the worker runs Python (the default 5 ms would be whole steps)
                sys.setswitchinterval(SWITCH_INTERVAL)
            while True:
                if self.stop_requested:
                    reason = "until"
                    break
                if queue:
                    item = queue.popleft()
                    slot = item[0]
                    if slot.worker:  # a sink node's delivery, or a batch's marker
                        lane.collect(item)  # type: ignore[union-attr]
                        continue
                    if lane is not None and lane.pending:
                        lane.hand_off()
                    slot.deliver(item[1], item[2], current)
                    delivered += 1
                    if not delivered & 0xFF:
                        meter.update(self.sim_ns)
                        if give_up is not None and time.perf_counter() > give_up:
                            raise rt.timed_out(timeout, self.sim_ns)
                    continue
                if lane is not None and lane.busy():
                    lane.drain()  # may queue the deliveries the worker's callbacks caused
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
            if lane is not None:
                lane.finish()
        except rt.NodeFailure as exc:
            exc = lane.settle(exc) if lane is not None else exc
            if isinstance(exc, rt.HookFailure):
                raise exc.exc from None
            raise rt.graph_error(exc) from exc.exc
        except rt.HookFailure as exc:
            if lane is not None:
                lane.stop()
            raise exc.exc from None
        except KeyboardInterrupt as exc:
            who = f"in node '{current.node}' " if current.node else ""
            if lane is not None:
                lane.stop(write=True)
            raise TransportError(
                f"interrupted ({rt.signal_name(exc)}) {who}at sim time {self.sim_ns * 1e-9:.6f} s"
            ) from None
        finally:
            heap.release()
            if lane is not None:
                lane.stop()
                sys.setswitchinterval(interval)
                delivered += lane.delivered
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
            threads=2 if lane is not None else 1,
        )

    def _worker_slots(self) -> list[rt.NodeSlot]:
        """The sink nodes, which may run on the worker: on sim time, publishing no /clock, and read
        only by each other (the largest such set, grown from the nodes nobody reads). Empty when
        nothing would be left on the main thread."""
        sinks: dict[int, rt.NodeSlot] = {}
        grew = True
        while grew:
            grew = False
            for slot in self.slots:
                node = slot.node
                if id(slot) in sinks or not node.get_clock().use_sim_time:
                    continue
                topics = {p.topic_name for p in node.publishers}
                if CLOCK_TOPIC in topics:
                    continue
                if all(id(s) in sinks for t in topics for s in self.routes.get(t, ())):
                    sinks[id(slot)] = slot
                    grew = True
        return list(sinks.values()) if len(sinks) < len(self.slots) else []


#: s, the interpreter's GIL switch interval while a worker thread runs (restored afterwards)
SWITCH_INTERVAL = 5e-5
#: batches the worker may hold unfinished before the main thread waits for it (about two steps of
#: the tunnel graph: a failure on the worker stops the main thread soon after)
MAX_BATCHES = 6


class _Batch:
    """A run of deliveries to sink nodes, as the serial executor would have run them in a row.

    ``items`` are deliveries ``(slot, topic, msg)`` or earlier batches (marker: "the deliveries
    that batch's callbacks caused, here"); the worker fills ``records`` (what the recorder gets,
    in order), ``children`` (the deliveries its callbacks caused) and ``failure``.
    """

    __slots__ = ("items", "records", "children", "counts", "failure", "done")
    worker = True  # the executor's test for "not for the main thread", shared with NodeSlot

    def __init__(self, items: list[Any]) -> None:
        self.items = items
        self.records: collections.deque[tuple[str, str, int, bytes]] = collections.deque()
        self.children: list[tuple[rt.NodeSlot, str, Any]] = []
        self.counts: dict[str, int] = {}
        self.failure: BaseException | None = None
        self.done = threading.Event()


class _Lane:
    """The worker thread of a two-thread inproc run and the bookkeeping that keeps it serial."""

    def __init__(self, graph: InprocGraph, sinks: list[rt.NodeSlot]) -> None:
        self.graph = graph
        self.sinks = sinks
        for slot in sinks:
            slot.worker = True
        self.pending: list[Any] = []
        self.open: collections.deque[_Batch] = collections.deque()  # handed off, not yet settled
        self.delivered = 0
        self.current = rt.Current()
        self._batch: _Batch | None = None  # the batch the worker runs
        self._inbox: collections.deque[_Batch | None] = collections.deque()
        self._wake = threading.Condition()
        self._cancel = False
        self._thread = threading.Thread(target=self._work, name="flexwing-inproc-worker", daemon=True)
        self._ident = -1
        self._thread.start()
        self._ident = self._thread.ident or -1

    # --- main thread ---------------------------------------------------------------------
    def on_worker(self) -> bool:
        return threading.get_ident() == self._ident

    def collect(self, item: tuple[Any, str | None, Any]) -> None:
        """A popped delivery to a sink node, or a batch's marker, joins the next batch."""
        batch = item[0]
        if batch.__class__ is _Batch:
            if batch.done.is_set():
                self.pending.extend(batch.children)  # resolved already: the same thing, sooner
            else:
                self.pending.append(batch)
            return
        self.pending.append(item)

    def hand_off(self) -> None:
        """Give the pending deliveries to the worker as one batch; its callbacks' deliveries will
        take their serial place, the queue's tail now."""
        batch = _Batch(self._resolved(self.pending))
        self.pending = []
        if not batch.items:
            return
        graph = self.graph
        graph.stream.append(batch)
        graph.queue.append((batch, None, None))
        self.open.append(batch)
        with self._wake:
            self._inbox.append(batch)
            self._wake.notify()
        self.write()
        open_ = self.open
        while open_ and open_[0].done.is_set() and open_[0].failure is None:
            open_.popleft()  # finished and written (write() stops at the first unfinished batch)
        while len(open_) > MAX_BATCHES:
            self._settle_first()

    def busy(self) -> bool:
        return bool(self.pending or self.open or self.graph.stream)

    def drain(self) -> None:
        """The main thread has nothing else to do: wait for the worker, then hand off what is left."""
        while self.open:
            self._settle_first()
        self.write()  # every batch is finished: the whole stream goes to the recorder
        if self.pending:
            self.hand_off()  # every marker in it is resolved now: only real deliveries are left

    @staticmethod
    def _resolved(items: list[Any]) -> list[Any]:
        """``items`` with each finished batch's marker replaced by the deliveries it stands for."""
        if not any(i.__class__ is _Batch and i.done.is_set() for i in items):
            return items
        out: list[Any] = []
        for item in items:
            if item.__class__ is _Batch and item.done.is_set():
                out.extend(item.children)
            else:
                out.append(item)
        return out

    def finish(self) -> None:
        while self.busy():
            self.drain()

    def _settle_first(self) -> None:
        batch = self.open[0]
        batch.done.wait()
        self.write()
        if batch.failure is not None:
            raise batch.failure
        self.open.popleft()

    def write(self) -> None:
        """Hand the recorder every record up to the first batch the worker has not finished."""
        graph = self.graph
        stream, recorder, counts = graph.stream, graph.recorder, graph.pub_counts
        while stream:
            entry = stream[0]
            if entry.__class__ is _Batch:
                if not entry.done.is_set():
                    return
                for topic, n in entry.counts.items():
                    counts[topic] += n
                entry.counts = {}
                records = entry.records
                while records:  # taken before it is written: a signal between two leaves no repeat
                    record = records.popleft()
                    if recorder is not None:
                        rt.run_hook(recorder, *record)
                if entry.failure is not None:
                    # the serial order stops here: nothing after it is recorded (the batch stays
                    # at the head, so the main thread's later records keep waiting behind it)
                    raise entry.failure
                stream.popleft()
            else:
                stream.popleft()
                if recorder is not None:
                    rt.run_hook(recorder, *entry)

    def settle(self, failure: rt.NodeFailure) -> BaseException:
        """The main thread failed: the worker's batches before it come first (one of them may
        have failed earlier in the serial order); write what the serial order recorded."""
        try:
            while self.open:
                self._settle_first()
            self.write()
        except (rt.NodeFailure, rt.HookFailure) as earlier:
            return earlier
        return failure

    def stop(self, write: bool = False) -> None:
        """End the worker after its current delivery; ``write``: record what is complete first."""
        self._cancel = True
        with self._wake:
            self._inbox.append(None)
            self._wake.notify()
        self._thread.join()
        if write:
            try:
                self.write()
            except (rt.NodeFailure, rt.HookFailure, _Cancelled):
                pass
        self.graph.stream.clear()
        self.graph.lane = None
        for slot in self.sinks:
            slot.worker = False

    # --- worker thread -------------------------------------------------------------------
    def send(self, topic: str, typename: str, pub: Publisher, rule: Any, serialize: Any,
             routes: list[rt.NodeSlot], msg: Any) -> None:
        """A publication by a sink node's callback (on the worker)."""
        batch = self._batch
        assert batch is not None
        batch.counts[topic] = batch.counts.get(topic, 0) + 1
        if self.graph.recorder is not None:
            stamp = rule(msg) if rule is not None else pub.node.get_clock().now().nanoseconds
            batch.records.append((topic, typename, stamp, serialize(msg)))
        for slot in routes:
            batch.children.append((slot, topic, msg))

    def _work(self) -> None:
        while True:
            with self._wake:
                while not self._inbox:
                    self._wake.wait()
                batch = self._inbox.popleft()
            if batch is None:
                return
            self._batch = batch
            try:
                if not self._run(batch):
                    batch.failure = _Cancelled()
            except BaseException as exc:  # a NodeFailure; anything else is kept for the main thread
                batch.failure = exc if isinstance(exc, (rt.NodeFailure, rt.HookFailure)) else rt.HookFailure(exc)
            finally:
                self._batch = None
                batch.done.set()
            if batch.failure is not None:
                self._cancel = True
            if self._cancel:
                self._drop()
                return

    def _run(self, batch: _Batch) -> bool:
        """Run the batch's deliveries in order; False if the run was cancelled part way."""
        current = self.current
        try:
            for item in batch.items:
                if item.__class__ is _Batch:
                    for slot, topic, msg in item.children:
                        if self._cancel:
                            return False
                        slot.deliver(topic, msg, current)
                        self.delivered += 1
                else:
                    if self._cancel:
                        return False
                    item[0].deliver(item[1], item[2], current)
                    self.delivered += 1
        finally:
            batch.items = []
        return True

    def _drop(self) -> None:
        """Mark whatever is still queued for the worker as done (unrun) so nobody waits on it."""
        with self._wake:
            rest, self._inbox = list(self._inbox), collections.deque()
        for batch in rest:
            if batch is not None:
                batch.failure = batch.failure or _Cancelled()
                batch.done.set()


class _Cancelled(Exception):
    """A batch the worker did not run to its end (the run was stopping)."""


def run_inproc(node_factories: Sequence[NodeFactory], *, recorder: Recorder | None = None,
               until: StopPredicate | None = None, end_ns: int | None = None,
               parameters: dict[str, dict[str, Any]] | None = None,
               progress: Progress | None = None, timeout: float | None = None,
               threads: int = 1) -> GraphResult:
    """Build every node from its factory on one inproc graph and run it (see ``run_graph``)."""
    graph = InprocGraph(recorder=recorder, until=until, end_ns=end_ns, threads=threads)
    context = InprocContext(graph, parameters or {})
    try:
        for factory in node_factories:
            factory(context)
    except FlexwingError:
        raise  # a node's own ConfigError etc. keeps its type (and the CLI its exit status)
    except Exception as exc:
        raise TransportError(f"building the graph failed: {type(exc).__name__}: {exc}") from exc
    return graph.run(progress, timeout)
