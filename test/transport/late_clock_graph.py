"""Nodes for the dds test of a /clock that comes after the last sample waking a clock-only node
(a module of its own so that dds can pickle them by name)."""

from __future__ import annotations

from flexwing_ros import msgs
from flexwing_ros.transport.api import LOCKSTEP, Context, Node
from flexwing_ros.transport.toy import CLOCK, STATE


class LateClock(Node):
    """On wall time: publishes one /toy/state at start, then /clock t = 1 ms 0.2 s later."""

    def __init__(self, context: Context) -> None:
        super().__init__("late_clock", context)
        self.clock_pub = self.create_publisher(CLOCK, "/clock", LOCKSTEP)
        self.state_pub = self.create_publisher(STATE, "/toy/state", LOCKSTEP)
        self.timer = None

    def start(self) -> None:
        self.state_pub.publish(msgs.make(STATE, header=msgs.header(0.0)))
        self.timer = self.create_timer(0.2, self.on_timer)

    def on_timer(self) -> None:
        self.clock_pub.publish(msgs.make(CLOCK, clock=msgs.time_msg(0.001)))
        self.timer.cancel()


class ClockOnly(Node):
    """On sim time, reads /toy/state only: /clock is its clock, never its work."""

    def __init__(self, context: Context) -> None:
        super().__init__("clock_only", context)
        self.create_subscription(STATE, "/toy/state", lambda msg: None, LOCKSTEP)
