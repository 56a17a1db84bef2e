"""The launcher's books on its node processes: what each last reported, and from those the
tests that end a run (quiescence), fail it (a stall, a node past ``node_timeout``) or explain it
(the stall report). Pure functions of the reports: no DDS, no processes."""

from __future__ import annotations

import dataclasses
import multiprocessing.connection as mpc
import time
from dataclasses import dataclass
from typing import Any

from flexwing_ros.errors import TransportError
from flexwing_ros.transport.api import QoSProfile, Reliability
from flexwing_ros.transport.dds.protocol import Busy, ChildMessage, Idle
from flexwing_ros.transport.dds.settings import DOMAIN_ENV, DdsSettings

#: s of calm after which a best-effort or keep-last shortfall is taken as dropped: far longer
#: than a sample spends in flight on loopback (well under 10 ms even on a loaded host).
OVERWRITE_SETTLE = 1.0


@dataclass
class _Child:
    index: int
    proc: Any
    conn: mpc.Connection
    name: str = ""  # its node's name, or its nodes' joined by "+"
    endpoints: dict[str, Any] | None = None
    nodes: tuple[str, ...] = ()  # the nodes it runs (several when composed)
    status: Idle | None = None  # its last idle report
    busy: bool = False  # working since its last idle report (a Busy came after it)
    heard: float = dataclasses.field(default_factory=time.monotonic)  # last report (monotonic s)
    owed_since: float | None = None  # since when it has had work to do (see _check_answering)
    hung: bool = False  # beyond node_timeout: killed at once on stop, not asked

    def label(self) -> str:
        """How errors name it: ``node 'aero'``, or ``nodes 'a', 'b' (one process)``."""
        if len(self.nodes) > 1:
            return "nodes " + ", ".join(f"'{n}'" for n in self.nodes) + " (one process)"
        return f"node '{self.name or '#%d' % self.index}'"

    def verb(self, one: str, many: str) -> str:
        return many if len(self.nodes) > 1 else one

    def reader_qos(self) -> dict[str, QoSProfile]:
        """The QoS of each of the child's readers, by topic (from its hello)."""
        if not self.endpoints:
            return {}
        return {t: q for t, _, q in self.endpoints["subscribes"]}

    def take(self, message: ChildMessage) -> None:
        """Keep a report from the child's pipe (not an error)."""
        self.heard = time.monotonic()
        if isinstance(message, Busy):
            self.busy = True
        elif isinstance(message, Idle):
            self.status, self.busy = message, False


def _published(children: list[_Child]) -> dict[str, int]:
    """Samples published per topic by the whole graph, from the children's last reports."""
    published: dict[str, int] = {}
    for child in children:
        for topic, n in child.status.published.items() if child.status else ():
            published[topic] = published.get(topic, 0) + n
    return published


def _may_drop(writer: QoSProfile | None, reader: QoSProfile | None) -> bool:
    """Whether a pair may lose samples for good: best effort, or a keep-last history. Such a
    shortfall is accepted only once calm (``_quiescent(overwrites=True)``): before that the
    sample may merely be in flight, and stopping then would cut the end of the run."""
    return any(not q.lossless for q in (writer, reader) if q is not None)


def _owes_work(child: _Child, published: dict[str, int], qos_of: dict[str, QoSProfile]) -> bool:
    """Whether the child has work it has not reported done: it said it was busy, it has not
    reported since it started, or a topic it reads has samples (that cannot be dropped) beyond
    the count it last reported."""
    if child.busy or child.status is None:
        return True
    reader_qos = child.reader_qos()
    return any(published.get(topic, 0) > n and not _may_drop(qos_of.get(topic), reader_qos.get(topic))
               for topic, n in child.status.received.items())


def _check_answering(children: list[_Child], qos_of: dict[str, QoSProfile], settings: DdsSettings,
                     sim_ns: int, now: float | None = None) -> None:
    """Fail the run when a node has had work for longer than ``node_timeout`` without a word:
    one callback that long, or a process that was stopped (SIGSTOP) or hangs. The time counts
    from its last report, or from when the work reached it if that is later."""
    now = time.monotonic() if now is None else now
    published = _published(children)
    late: list[tuple[float, _Child]] = []
    for child in children:
        if not _owes_work(child, published, qos_of):
            child.owed_since = None
            continue
        if child.owed_since is None:
            child.owed_since = now
        # busy (or not yet idle since the start): its last word said so; otherwise the work
        # reached it after its last word, when the launcher learnt of it
        since = child.heard if child.busy or child.status is None else max(child.heard, child.owed_since)
        if now - since > settings.node_timeout:
            late.append((now - since, child))
    if late:
        # the one silent longest is the cause: a node writing to a stopped one blocks (reliable
        # DDS) once the samples the stopped reader has not acknowledged fill the writer's
        # history, and falls silent after it
        silent, child = max(late, key=lambda pair: pair[0])
        child.hung = True
        raise TransportError(
            f"{child.label()} {child.verb('has', 'have')} not answered for {silent:.1f} s at sim time {sim_ns * 1e-9:.6f} s "
            f"(run.dds.node_timeout is {settings.node_timeout:g} s): it is stuck in one callback or its "
            f"process (pid {child.proc.pid}) is stopped; the run is abandoned")


def _quiescent(children: list[_Child], own_counts: dict[str, int],
               qos_of: dict[str, QoSProfile], overwrites: bool = False) -> bool:
    """Every child idle without wall timers, and every published sample taken by every reader.

    Every count must match; with ``overwrites`` (after a calm), a pair that may drop by design
    (best effort, keep-last) may fall short, never get more.
    """
    if any(c.status is None or c.status.timers or c.busy for c in children):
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
        for topic, n in child.status.received.items():
            if not settled(n, published.get(topic, 0), may_drop(qos_of.get(topic), reader_qos.get(topic))):
                return False
    return True


def off_loop(endpoints: dict[str, dict[str, Any]]) -> set[str]:
    """The nodes off the lock-step loop: those whose output never reaches a /clock publisher.

    ``endpoints``: each node's Hello endpoints, by name. The loop is every node that a /clock
    publisher's samples reach and whose own samples reach a /clock publisher again (the
    tunnel, gust, aero and structure of the tunnel graph); the others (the rig's FBG, SDT and
    ADXL345) only observe it. Nothing is off the loop in a graph without a /clock publisher.
    """
    from flexwing_ros.transport.api import CLOCK_TOPIC

    pubs = {n: {t for t, _, _ in e["publishes"]} for n, e in endpoints.items()}
    subs = {n: {t for t, _, _ in e["subscribes"]} for n, e in endpoints.items()}
    clocks = {n for n, topics in pubs.items() if CLOCK_TOPIC in topics}
    if not clocks:
        return set()

    def closure(start: set[str], step: Any) -> set[str]:
        seen, todo = set(start), list(start)
        while todo:
            for m in step(todo.pop()):
                if m not in seen:
                    seen.add(m)
                    todo.append(m)
        return seen

    def downstream(n: str) -> list[str]:
        return [m for m in subs if pubs[n] & subs[m]]

    def upstream(n: str) -> list[str]:
        return [m for m in pubs if pubs[m] & subs[n]]

    loop = closure(clocks, downstream) & closure(clocks, upstream)
    return set(endpoints) - loop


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
        idle = all(c.status is not None and not c.status.timers and not c.busy for c in children)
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
        readers = [f"{c.name} {c.status.received[topic]}" for c in children if topic in c.status.received]
        seen = [own_counts.get(topic, 0)] + [c.status.received[topic] for c in children if topic in c.status.received]
        foreign |= any(n > published[topic] for n in seen)
        if any(n != published[topic] for n in seen):
            lines.append(f"{topic}: published {published[topic]}, recorded {own_counts.get(topic, 0)}"
                         + "".join(f", {r}" for r in readers))
    for child in children:
        for topic, n in child.status.received.items():
            if topic not in published and n:
                foreign = True
                lines.append(f"{topic}: published 0 by this graph, yet {child.name} received {n}")
    cause = (f"another process is publishing on DDS domain {settings.domain_id}; give this run a "
             f"domain of its own (run.dds.domain_id in the config, or ${DOMAIN_ENV})" if foreign else
             "samples lost in transport, or a node that stopped answering without failing")
    return (f"the graph stalled at sim time {sim_ns * 1e-9:.6f} s: every node idle for "
            f"{settings.stall_timeout:.0f} s but the message counts disagree ("
            + "; ".join(lines or ["no topic differs"]) + f"): {cause}")
