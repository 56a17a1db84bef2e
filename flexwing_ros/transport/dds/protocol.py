"""The messages between the launcher and its node processes, over one pipe per child.

A child's life, in messages::

    child -> launcher   Hello(name, endpoints, nodes)  its node(s) built
    launcher -> child   Expect(readers)            readers each of its topics must match
    child -> launcher   Ready()                    its writers have matched them
    launcher -> child   Start(ours, topics)        start the node and spin
    child -> launcher   Busy() / Idle(...)         while it runs (see DdsContext.spin)
    launcher -> child   Stop()                     answered by a last Idle, then it exits
    child -> launcher   Error(text)                at any time: the node failed

Every message is a NamedTuple (they pickle small and fast, and the launcher reads them by
field name); dispatch is by type.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Union


class Hello(NamedTuple):
    """The child built its node(s): its name (the node's, or theirs joined by "+"), its endpoints
    (``publishes`` and ``subscribes``: lists of (topic, typename, QoSProfile), one entry per
    topic for the whole process; ``writer_guids``: its writers' GUIDs), and its nodes' names."""

    name: str
    endpoints: dict[str, Any]
    nodes: tuple[str, ...] = ()


class Expect(NamedTuple):
    """How many readers each topic the child publishes must match before it says Ready."""

    readers: dict[str, int]


class Ready(NamedTuple):
    """The child's writers have matched every expected reader."""


class Start(NamedTuple):
    """Start the node. ``ours``: the GUIDs of this graph's writers; ``topics``: the topics the
    graph publishes (samples of those from other writers are dropped); ``nice``: how much to
    lower the process's CPU priority (0: not; a node off the lock-step loop, see
    :func:`~flexwing_ros.transport.dds.accounting.off_loop`)."""

    ours: set[str]
    topics: set[str]
    nice: int = 0


class Busy(NamedTuple):
    """The child has work: it leaves a reported idle, or has worked on for a while without one."""


class Idle(NamedTuple):
    """The child has been idle for ``REPORT_AFTER_NS`` (also its answer to Stop).

    Attributes:
        published: samples it has written, by topic.
        received: samples it has taken (and delivered to its node), by topic.
        timers: whether a wall timer is pending.
        ended: whether it held back a sample past the run's end (``end_ns``).
        clock_ns: its node's clock, ns.
        pacing: its node's pacer report (overruns, worst lag) when it paces the run, else None.
    """

    published: dict[str, int]
    received: dict[str, int]
    timers: bool
    ended: bool
    clock_ns: int
    pacing: dict[str, Any] | None = None


class Stop(NamedTuple):
    """Stop spinning: answer with a last Idle and exit."""


class Error(NamedTuple):
    """The node or its process failed; the text is the run's one-line error."""

    text: str


#: What a child sends.
ChildMessage = Union[Hello, Ready, Busy, Idle, Error]
#: What the launcher sends.
LauncherMessage = Union[Expect, Start, Stop]

__all__ = ["Busy", "ChildMessage", "Error", "Expect", "Hello", "Idle", "LauncherMessage", "Ready", "Start", "Stop"]
