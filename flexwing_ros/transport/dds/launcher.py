"""The dds launcher: runs in the calling process, one node process per factory.

:class:`Launcher` starts the processes, matches every writer with its readers (the barrier),
claims the domain, starts the graph, records it through its own readers and watches it until it
is quiescent, the stop predicate fires, a node fails, stalls or stops answering, or a signal
comes (the module docstring of :mod:`flexwing_ros.transport.dds` tells the whole story).
:func:`run_dds` is its public face.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import multiprocessing as mp
import multiprocessing.connection as mpc
import os
import time
from typing import Any, Sequence

from flexwing_ros.errors import TransportError
from flexwing_ros.transport import _runtime as rt
from flexwing_ros.transport.api import CLOCK_TYPE, History, NodeFactory, QoSProfile, Recorder, StopPredicate
from flexwing_ros.transport.dds import cyclone_adapter as cyclone
from flexwing_ros.transport.dds.accounting import (
    OVERWRITE_SETTLE,
    _check_answering,
    _Child,
    _published,
    _quiescent,
    _stall_report,
    _StallWatch,
    off_loop,
)
from flexwing_ros.transport.dds.domain import _DomainWatch, _WriterFilter
from flexwing_ros.transport.dds.node import _child_main, _send_quietly
from flexwing_ros.transport.dds.protocol import Error, Expect, Hello, Ready, Start, Stop
from flexwing_ros.transport.dds.settings import DdsSettings, Participant, unpad_payload
from flexwing_ros.transport.result import GraphResult, Progress, ProgressMeter

# The transport's one logger name (the package's), whichever of its modules logs.
_log = logging.getLogger("flexwing_ros.transport.dds")


def run_dds(node_factories: Sequence[NodeFactory], *, settings: DdsSettings | None = None,
            recorder: Recorder | None = None, until: StopPredicate | None = None,
            end_ns: int | None = None, parameters: dict[str, dict[str, Any]] | None = None,
            progress: Progress | None = None, timeout: float | None = None) -> GraphResult:
    """Run every node in its own process on Cyclone DDS (see ``run_graph``)."""
    return Launcher(node_factories, settings=settings, recorder=recorder, until=until, end_ns=end_ns,
                    parameters=parameters, progress=progress, timeout=timeout).run()


class Launcher:
    """One run of a graph on dds: :meth:`run` once."""

    def __init__(self, node_factories: Sequence[NodeFactory], *, settings: DdsSettings | None = None,
                 recorder: Recorder | None = None, until: StopPredicate | None = None,
                 end_ns: int | None = None, parameters: dict[str, dict[str, Any]] | None = None,
                 progress: Progress | None = None, timeout: float | None = None) -> None:
        settings = settings or DdsSettings()
        # Resolve once here: a pid-derived id must be the launcher's, not each child's.
        self.token = f"{time.time_ns()}:{os.getpid()}:{os.urandom(4).hex()}"
        self.settings = dataclasses.replace(settings, domain_id=settings.resolved_domain(),
                                            graph_token=self.token)
        self.factories = list(node_factories)
        self.recorder, self.until, self.end_ns = recorder, until, end_ns
        self.parameters = parameters or {}
        self.progress, self.timeout = progress, timeout
        self.children: list[_Child] = []
        self.groups: list[list[int]] = []  # factory indices of each node process
        self.part: Participant | None = None
        self.claim: _DomainWatch | None = None
        self.sim_ns = 0  # the graph's sim time: the newest /clock recorded, or a child's clock
        self.wall0 = time.perf_counter()
        # filled by _introduce: the graph's topics, their types and writer QoS, its writer GUIDs
        self.types: dict[str, str] = {}
        self.qos_of: dict[str, QoSProfile] = {}
        self.ours: set[str] = set()
        # the launcher's recording readers: (topic, raw take, typename, reader), and their counts
        self.own: list[tuple[str, cyclone.RawTake, str, Any]] = []
        self.own_counts: dict[str, int] = {}
        self.mask = 0
        self.writers: _WriterFilter | None = None
        self.meter: ProgressMeter | None = None

    # --- the run ---

    def run(self) -> GraphResult:
        settings = self.settings
        try:
            # First on the domain: the launcher's participant and its discovery readers, so that
            # the window in which it looks for another graph overlaps the nodes' building.
            self.part = Participant(settings, role="graph")
            self.claim = _DomainWatch(self.part)
            self._spawn()
            readers_of = self._hello()
            # Another graph on the domain, or another process publishing what this one
            # publishes: refused now, while no node has published anything.
            self.claim.check(settings, self.token, set(self.qos_of))
            self._open_recorders()
            self._barrier(readers_of)
            self._start()
            reason = self._watch()
            wall = time.perf_counter() - self.wall0
            # Stop the children now, collecting their final reports, and take what is still in
            # the launcher's readers, so the result's counts and sim time are final.
            _stop(self.children, settings)
            if reason == "until":
                self._drain()
            return self._result(reason, wall)
        except KeyboardInterrupt as exc:
            _stop(self.children, settings)
            raise TransportError(f"interrupted ({rt.signal_name(exc)}) at sim time "
                                 f"{self._children_sim_ns() * 1e-9:.6f} s") from None
        finally:
            _stop(self.children, settings)
            if self.part is not None:  # its readers leave the domain now, not when it is collected
                self.part.close()
            self.own, self.writers, self.claim, self.part = [], None, None, None

    def _spawn(self) -> None:
        """One process per factory, or per group of ``settings.containers``, forked from the
        forkserver."""
        spawn = _process_context(self.factories)
        self.groups = compose(self.factories, self.settings.containers)
        for group in self.groups:
            parent_end, child_end = spawn.Pipe()
            proc = spawn.Process(
                target=_child_main,
                args=([self.factories[i] for i in group], group[0], self.settings, self.parameters, self.end_ns,
                      child_end),
                name=f"flexwing-node-{group[0]}",
                daemon=True,
            )
            proc.start()
            child_end.close()
            self.children.append(_Child(group[0], proc, parent_end))

    def _hello(self) -> dict[str, int]:
        """Every child's Hello: unique names, one type per topic, each topic's writer QoS; the
        number of node readers of each topic."""
        children = self.children
        _gather(children, Hello, self.settings)
        _log.debug("hello after %.3f s", time.perf_counter() - self.wall0)
        names = [n for c in children for n in (c.nodes or (c.name,))]
        if len(set(names)) != len(names):
            raise TransportError(f"node names must be unique, got {names}")
        for child, group in zip(children, self.groups):
            for index, name in zip(group, child.nodes):
                declared = factory_node_name(self.factories[index])
                if declared is not None and declared != name:
                    raise TransportError(f"the factory of node '{name}' declares node_name '{declared}'")
        grouped = {n for g in self.settings.containers for n in g}
        lone = [c.name for c in children if len(c.nodes) == 1 and c.name in grouped
                and factory_node_name(self.factories[c.index]) is None]
        if lone:
            raise TransportError(f"node(s) {', '.join(lone)} named in the dds containers run alone: their "
                                 "factories declare no node_name")
        readers_of: dict[str, int] = {}
        types, qos_of = self.types, self.qos_of
        for child in children:
            assert child.endpoints is not None
            for topic, typename, _ in child.endpoints["subscribes"]:
                readers_of[topic] = readers_of.get(topic, 0) + 1
                rt.check_topic_type(types, topic, typename, child.name)
            for topic, typename, qos in child.endpoints["publishes"]:
                rt.check_topic_type(types, topic, typename, child.name)
                qos_of.setdefault(topic, qos)
        return readers_of

    def _open_recorders(self) -> None:
        assert self.part is not None
        types, qos_of = self.types, self.qos_of
        # The launcher's own readers record every published topic (with the writer's QoS, so a
        # best-effort writer still matches) and count deliveries for the quiescence test. Their
        # history is keep-all whatever the writer's: a keep-last reader drops the samples it had
        # not taken yet (two /tunnel/condition updates inside one poll), and the bag must not.
        own = {t: self.part.reader(t, types[t], dataclasses.replace(qos_of[t], history=History.KEEP_ALL))
               for t in qos_of}
        self.own = [(t, cyclone.raw_take(r), types[t], r) for t, r in own.items()]
        self.mask = cyclone.any_sample_mask()
        self.own_counts = {t: 0 for t in own}

    def _barrier(self, readers_of: dict[str, int]) -> None:
        """The matching barrier: every writer matches its readers (the nodes', the launcher's
        and the external ones) before any node starts."""
        settings, children = self.settings, self.children
        external = dict(settings.external_readers)
        for child in children:
            assert child.endpoints is not None
            # the child's own reader of a topic it publishes ignores its writers (its nodes get
            # those samples in the process), so it is not counted; the launcher's reader is
            own = {t for t, _, _ in child.endpoints["subscribes"]}
            expected = {t: readers_of.get(t, 0) - (t in own) + 1 + external.get(t, 0)
                        for t, _, _ in child.endpoints["publishes"]}
            child.conn.send(Expect(expected))
        _gather(children, Ready, settings)
        _log.debug("ready after %.3f s", time.perf_counter() - self.wall0)
        self.ours = {g for c in children for g in c.endpoints["writer_guids"]}

    def _start(self) -> None:
        observers = off_loop({c.name: c.endpoints for c in self.children if c.endpoints is not None})
        if observers:
            _log.debug("off the lock-step loop (nice %d): %s", self.settings.observer_nice, sorted(observers))
        self.wall0 = time.perf_counter()
        for child in self.children:
            nice = self.settings.observer_nice if child.name in observers else 0
            child.conn.send(Start(self.ours, set(self.qos_of), max(0, nice)))
            child.heard = time.monotonic()  # node_timeout counts from here
        self.writers = _WriterFilter(self.ours, set(self.qos_of), log_foreign=True)
        self.meter = ProgressMeter(self.progress, self.wall0)

    def _watch(self) -> str:
        """Watch the running graph until it ends; the reason it ended."""
        settings, children = self.settings, self.children
        meter = self.meter
        assert meter is not None
        by_conn = {c.conn: c for c in children}
        by_sentinel = {c.proc.sentinel: c for c in children}
        give_up = None if self.timeout is None else self.wall0 + self.timeout
        watch = _StallWatch()
        reason = None
        while reason is None:
            ready = mpc.wait(list(by_conn) + list(by_sentinel), timeout=settings.poll)
            reason = self._drain()
            if give_up is not None and time.perf_counter() > give_up:
                raise rt.timed_out(self.timeout, self.sim_ns)
            for item in ready:
                if item in by_conn:
                    _read_reports(by_conn[item])
                else:
                    self._died(by_sentinel[item])
            meter.update(self.sim_ns)
            _check_answering(children, self.qos_of, settings, self.sim_ns)
            if reason is None:
                reason = self._settled(watch)
        return reason

    def _drain(self) -> str | None:
        """Take what the launcher's readers hold: record it, count it, track /clock. "until"
        when the stop predicate fired on a sample."""
        assert self.writers is not None
        writers, recorder, until, own_counts = self.writers, self.recorder, self.until, self.own_counts
        mask = self.mask
        stop = None
        for topic, take, typename, reader in self.own:
            for data, info in _take_all(take, mask, topic):
                if not info.valid_data or writers.foreign(topic, reader, info.publication_handle):
                    continue  # another graph's sample: never recorded, never counted
                own_counts[topic] += 1
                payload = unpad_payload(data)
                stamp = info.source_timestamp
                if typename == CLOCK_TYPE:
                    self.sim_ns = max(self.sim_ns, stamp)
                if recorder is not None:
                    recorder(topic, typename, stamp, payload)
                if until is not None and until(topic, typename, stamp, payload):
                    stop = "until"
        return stop

    def _died(self, child: _Child) -> None:
        """A node process exited while the graph ran: fail the run with the sim time it reached."""
        child.proc.join(0.1)
        _read_reports(child)
        # The sim time it died at: what the graph had reached. Let samples in flight land (they
        # are recorded too), and take the others' final reports.
        time.sleep(self.settings.poll)
        self._drain()
        _stop(self.children, self.settings)
        raise TransportError(
            f"{child.label()} died (exit code {child.proc.exitcode}) at sim time "
            f"{self._children_sim_ns() * 1e-9:.6f} s"
        )

    def _settled(self, watch: _StallWatch) -> str | None:
        """"quiescent" or "duration" once the graph is settled; raises on a stall."""
        children, own_counts, qos_of = self.children, self.own_counts, self.qos_of
        idle_for = watch.idle_for(children, own_counts)
        # after OVERWRITE_SETTLE s of calm, a shortfall a best-effort or keep-last pair may leave
        # is settled
        if _quiescent(children, own_counts, qos_of) or (
                idle_for > OVERWRITE_SETTLE and _quiescent(children, own_counts, qos_of, overwrites=True)):
            return "duration" if any(c.status.ended for c in children) else "quiescent"
        if idle_for > self.settings.stall_timeout:
            raise TransportError(_stall_report(children, own_counts, qos_of, self.settings, self.sim_ns))
        return None

    def _children_sim_ns(self) -> int:
        """The sim time reached: the newest /clock recorded or any child's last clock."""
        return max([self.sim_ns] + [c.status.clock_ns for c in self.children if c.status])

    def _result(self, reason: str, wall: float) -> GraphResult:
        self.sim_ns = self._children_sim_ns()
        assert self.meter is not None
        self.meter.update(self.sim_ns, force=True)
        published = _published(self.children)
        delivered = sum(sum(c.status.received.values()) for c in self.children if c.status)
        # the pacing node's last report (its final Idle, the answer to Stop, came before this)
        pacing = next((c.status.pacing for c in self.children if c.status and c.status.pacing), None)
        return GraphResult(
            transport="dds", reason=reason, sim_time=self.sim_ns * 1e-9, wall_time=wall,
            published=published, delivered=delivered, nodes=tuple(n for c in self.children for n in c.nodes),
            pacing=pacing,
        )


def _take_all(take: cyclone.RawTake, mask: int, topic: str, batch: int = 256) -> list:
    """Every sample a reader holds (in batches: a keep-all reader may hold a backlog)."""
    out: list = []
    while True:
        got = take(mask, batch)
        if isinstance(got, int):
            raise TransportError(f"DDS take on {topic} failed with code {got}")
        out.extend(got)
        if len(got) < batch:
            return out


def factory_node_name(factory: NodeFactory) -> str | None:
    """The node name a factory declares (``node_name`` on it, or on the class a
    ``functools.partial`` wraps), or None."""
    name = getattr(factory, "node_name", None)
    if name is None and isinstance(factory, functools.partial):
        name = getattr(factory.func, "node_name", None)
    return name if isinstance(name, str) else None


def compose(factories: Sequence[NodeFactory], containers: Sequence[Sequence[str]]) -> list[list[int]]:
    """The node processes: lists of factory indices, one list per process, in graph order (a
    container where its first node is). Each group of ``containers`` is one process of the
    factories declaring those names (in graph order); every other factory runs alone."""
    where: dict[str, int] = {}
    for g, group in enumerate(containers):
        for name in group:
            if name in where:
                raise TransportError(f"node '{name}' is in two dds containers")
            where[name] = g
    groups: dict[Any, list[int]] = {}
    for index, factory in enumerate(factories):
        name = factory_node_name(factory)
        key = ("container", where[name]) if name in where else ("alone", index)
        groups.setdefault(key, []).append(index)
    return sorted(groups.values())


_FORKSERVER_STARTED = False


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


def _gather(children: list[_Child], kind: type[Hello] | type[Ready], settings: DdsSettings) -> None:
    """Wait for a message of type ``kind`` from every child (a Hello keeps its name and endpoints)."""
    label = kind.__name__.lower()
    deadline = time.monotonic() + settings.start_timeout
    pending = {c.conn: c for c in children}
    while pending:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            late = ", ".join(c.name or f"#{c.index}" for c in pending.values())
            raise TransportError(f"node(s) {late} did not report '{label}' within {settings.start_timeout:.0f} s")
        sentinels = {c.proc.sentinel: c for c in pending.values()}
        for item in mpc.wait(list(pending) + list(sentinels), timeout=min(remaining, 0.5)):
            if item in sentinels:
                child = sentinels[item]
                child.proc.join(0.5)
                _read_reports(child)
                raise TransportError(f"{child.label()} died during start-up (exit code {child.proc.exitcode})")
            child = pending[item]
            try:
                message = child.conn.recv()
            except EOFError:
                continue
            if isinstance(message, Error):
                raise TransportError(message.text)
            if isinstance(message, kind):
                if isinstance(message, Hello):
                    child.name, child.endpoints = message.name, message.endpoints
                    child.nodes = message.nodes or (message.name,)
                del pending[item]


def _read_reports(child: _Child) -> None:
    """Take every report waiting in the child's pipe, so none lags a round and the caller sees
    the latest clock; a reported error fails the run (also for a child that died after reporting
    it: that error rather than 'died'). A closed pipe ends the reading: the sentinel reports the exit."""
    try:
        while child.conn.poll():
            message = child.conn.recv()
            if isinstance(message, Error):
                raise TransportError(message.text)
            child.take(message)
    except (EOFError, OSError):
        pass

def _stop(children: list[_Child], settings: DdsSettings) -> None:
    """Ask every child to stop, keep its final report, then make sure it is gone (idempotent)."""
    live = [c for c in children if not c.conn.closed]
    for child in live:
        if child.hung:  # it would not answer: do not wait stop_timeout for it
            child.proc.kill()
        _send_quietly(child.conn, Stop())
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
