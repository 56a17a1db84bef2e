"""The replay node: a recorded bag published again, on its recorded timing or scaled.

It publishes every recorded message (``exclude`` topics left out, e.g. the SDT outputs when the
SDT node is run again on the recorded FBG scans) in the bag's timestamp order, /clock included,
so downstream nodes see the run as it happened. ``rate`` scales the timing (2 = twice as fast);
0 publishes as fast as the subscribers take it.
"""

from __future__ import annotations

import time
from pathlib import Path

from flexwing_ros.bag import read_messages
from flexwing_ros.nodes.common import COUPLING_QOS
from flexwing_ros.transport.api import Context, Node


class ReplayNode(Node):
    """Publishes the messages of a bag (use with parameter use_sim_time False: it runs on wall time)."""

    def __init__(self, context: Context, bag: str | Path = "", rate: float = 0.0, exclude: tuple[str, ...] = ()) -> None:
        super().__init__("replay", context)
        self.bag = str(self.declare_parameter("bag", str(bag)).value)
        self.rate = float(self.declare_parameter("rate", rate).value)
        skip = set(exclude)
        self.queue = [m for m in read_messages(self.bag) if m.topic not in skip]
        self.publishers_by_topic = {}
        for m in self.queue:
            if m.topic not in self.publishers_by_topic:
                self.publishers_by_topic[m.topic] = self.create_publisher(m.typename, m.topic, COUPLING_QOS)
        self.index = 0
        self.t0_ns = self.queue[0].timestamp_ns if self.queue else 0
        self.wall0 = 0.0
        self.timer = None

    def recorded_time_ns(self) -> int:
        """Where the replay is, in the bag's time from its start (what its errors report)."""
        if not self.queue:
            return 0
        return self.queue[min(self.index, len(self.queue) - 1)].timestamp_ns - self.t0_ns

    def start(self) -> None:
        if self.rate <= 0.0:
            self._publish_until(None)
            return
        self.wall0 = time.perf_counter()
        self.timer = self.create_timer(0.001, self.tick)
        self.tick()

    def _publish_until(self, limit_ns: int | None) -> None:
        while self.index < len(self.queue):
            m = self.queue[self.index]
            if limit_ns is not None and m.timestamp_ns - self.t0_ns > limit_ns:
                return
            self.publishers_by_topic[m.topic].publish(m.decode())
            self.index += 1
        if self.timer is not None:
            self.timer.cancel()

    def tick(self) -> None:
        elapsed = (time.perf_counter() - self.wall0) * self.rate
        self._publish_until(round(elapsed * 1e9))
