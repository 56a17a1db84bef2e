"""What a graph run returns, and the progress callback it reports to."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

#: progress(sim_time_s, wall_time_s), called about twice a second and once at the end.
Progress = Callable[[float, float], None]


@dataclass(frozen=True)
class GraphResult:
    """Outcome of ``run_graph``.

    Attributes:
        transport: "inproc", "dds" or "ros".
        reason: why it stopped: "quiescent" (no message left to deliver), "duration" (the /clock
            reached the requested end and the graph drained), "until" (the predicate said stop).
        sim_time: s, the latest /clock published.
        wall_time: s, from start() of the first node to the stop.
        published: messages published per topic.
        delivered: callbacks' deliveries executed (inproc) or messages taken (dds, all nodes).
        nodes: node names in factory order.
        pacing: the report of the node that paced the run against the wall clock (a
            ``RealtimePacer``'s ``report()``: overruns, worst_lag_s, paced_steps, tolerance_s,
            factor), None when nothing was paced or the transport cannot see it (dds: the pacer
            lives in the tunnel's own process).
        threads: the threads the inproc executor ran the nodes on (1, or 2 with the sink nodes
            on a worker); 1 on the other transports.
    """

    transport: str
    reason: str
    sim_time: float
    wall_time: float
    published: dict[str, int] = field(default_factory=dict)
    delivered: int = 0
    nodes: tuple[str, ...] = ()
    pacing: dict[str, Any] | None = None
    threads: int = 1

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall second (> 1 is faster than real time)."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else float("inf")


class ProgressMeter:
    """Rate-limits progress reports to one per ``interval`` wall seconds."""

    def __init__(self, progress: Progress | None, wall0: float, interval: float = 0.5) -> None:
        import time

        self._time = time.perf_counter
        self.progress = progress
        self.wall0 = wall0
        self.interval = interval
        self.last = wall0

    def update(self, sim_ns: int, force: bool = False) -> None:
        if self.progress is None:
            return
        now = self._time()
        if force or now - self.last >= self.interval:
            self.last = now
            self.progress(sim_ns * 1e-9, now - self.wall0)
