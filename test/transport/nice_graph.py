"""A node for the dds priority test: it reports its own process's CPU niceness (a module of its
own so that dds can pickle it by name)."""

from __future__ import annotations

import os

from flexwing_ros import msgs
from flexwing_ros.transport.api import LOCKSTEP, Context, Node
from flexwing_ros.transport.toy import STATE, TIP


class NiceProbe(Node):
    """Observes /toy/state (off the lock-step loop): publishes its niceness on /probe/nice."""

    def __init__(self, context: Context) -> None:
        super().__init__("nice_probe", context)
        self.pub = self.create_publisher(TIP, "/probe/nice", LOCKSTEP)
        self.create_subscription(STATE, "/toy/state", self.on_state, LOCKSTEP)

    def on_state(self, msg: object) -> None:
        nice = os.getpriority(os.PRIO_PROCESS, 0)
        self.pub.publish(msgs.make(TIP, header=msg.header, point=msgs.make("geometry_msgs/msg/Point", x=nice)))  # type: ignore[attr-defined]
