"""``run_graph``: build a node graph from factories and run it on a chosen transport."""

from __future__ import annotations

from typing import Any, Sequence

from flexwing_ros.names import TRANSPORTS
from flexwing_ros.transport.api import NodeFactory, Recorder, StopPredicate
from flexwing_ros.transport.result import GraphResult, Progress



def run_graph(
    node_factories: Sequence[NodeFactory],
    transport: str = "inproc",
    *,
    recorder: Recorder | None = None,
    until: float | StopPredicate | None = None,
    parameters: dict[str, dict[str, Any]] | None = None,
    progress: Progress | None = None,
    dds_settings: Any = None,
    timeout: float | None = None,
    threads: int = 1,
) -> GraphResult:
    """Run a graph of nodes until it is quiescent, reaches ``until`` or fails.

    Args:
        node_factories: callables ``factory(context) -> Node``, one per node, in start order
            (a Node subclass itself is such a callable). On dds each runs in its own process,
            so factories must pickle: module-level classes/functions or functools.partial.
        transport: "inproc" (default, deterministic single-threaded), "dds" (a process per
            node on Cyclone DDS) or "ros" (rclpy, where importable).
        recorder: ``recorder(topic, typename, timestamp_ns, cdr_bytes)`` gets every message
            published on the graph. timestamp_ns is the publisher's sim time (a /clock message:
            the time it carries). Per topic the order is the publication order; across topics
            it is the publication order on inproc and the arrival order on dds.
        until: a float is a duration in simulated seconds: no /clock later than it is
            published, and the run ends once the graph has drained (reason "duration"). A
            callable ``until(topic, typename, timestamp_ns, cdr_bytes) -> bool`` stops the graph
            as soon as it returns True (reason "until"). None: run until quiescent.
        parameters: per node name, parameter overrides read by ``declare_parameter``.
        progress: ``progress(sim_time_s, wall_time_s)`` about twice a second and at the end.
        dds_settings: a :class:`flexwing_ros.transport.dds.DdsSettings` (domain, peers).
        timeout: s of wall time after start() before the run is abandoned with a
            TransportError (a guard for graphs waiting on something outside them).
        threads: inproc only: 2 runs the sink nodes (on sim time, read by no node outside
            them: the instruments) on a second thread beside the rest, with the same records,
            order and failures as 1 (docs/transports.md); ignored with a stop predicate.

    Returns:
        GraphResult (reason, sim_time, wall_time, realtime_factor, counts).

    Raises:
        TransportError: a node raised (the message names the node and its sim time), a node
            process died, SIGINT, or the middleware failed. ValueError for bad arguments.
    """
    end_ns: int | None = None
    predicate: StopPredicate | None = None
    if until is not None:
        if callable(until):
            predicate = until
        else:
            duration = float(until)
            if not 0.0 <= duration < 9.2e9:  # stamps are int64 ns
                raise ValueError(f"`until` must be a duration in [0, 9.2e9) s or a predicate, got {until!r}")
            end_ns = round(duration * 1e9)
    if timeout is not None and not timeout > 0:
        raise ValueError(f"`timeout` must be > 0 s, got {timeout!r}")
    kwargs = dict(recorder=recorder, until=predicate, end_ns=end_ns, parameters=parameters,
                  progress=progress, timeout=timeout)
    if threads not in (1, 2):
        raise ValueError(f"`threads` must be 1 or 2, got {threads!r}")
    if transport == "inproc":
        from flexwing_ros.transport.inproc import run_inproc

        return run_inproc(node_factories, threads=threads, **kwargs)
    if transport == "dds":
        from flexwing_ros.transport.dds import run_dds

        return run_dds(node_factories, settings=dds_settings, **kwargs)
    if transport == "ros":
        from flexwing_ros.transport.ros import run_ros

        return run_ros(node_factories, **kwargs)
    raise ValueError(f"`transport` must be one of {TRANSPORTS}, got {transport!r}")


__all__: list[str] = ["TRANSPORTS", "run_graph"]
