"""The set-up's heap is frozen out of the garbage collector while a graph runs, and released after.

A full collection over the set-up's objects costs tens of ms on the tunnel graph, which a paced
run would see as a late step; freezing them keeps collections to what the steps allocate."""

from __future__ import annotations

import gc

import pytest

from flexwing_ros import msgs
from flexwing_ros.errors import TransportError
from flexwing_ros.transport import Node, run_graph
from flexwing_ros.transport._runtime import FrozenHeap

CLOCK = "rosgraph_msgs/msg/Clock"


class Probe(Node):
    """Publishes three clocks, each seen by its own callback; records the freeze count there."""

    def __init__(self, context, seen: list, fail: bool = False) -> None:
        super().__init__("probe", context)
        self.seen, self.fail = seen, fail
        self.pub = self.create_publisher(CLOCK, "/clock")
        self.create_subscription(CLOCK, "/clock", self.on_clock)

    def start(self) -> None:
        self.seen.append(("start", gc.get_freeze_count()))
        self.pub.publish(msgs.make(CLOCK, clock=msgs.time_msg(0.0)))

    def on_clock(self, msg) -> None:
        self.seen.append(("step", gc.get_freeze_count()))
        if self.fail:
            raise RuntimeError("boom")
        ns = msgs.time_to_ns(msg.clock)
        if ns < 2_000_000:
            self.pub.publish(msgs.make(CLOCK, clock=msgs.time_msg((ns + 1_000_000) * 1e-9)))


def test_the_steps_run_with_the_set_up_frozen_and_the_heap_is_released_after():
    assert gc.get_freeze_count() == 0
    seen: list = []
    run_graph([lambda ctx: Probe(ctx, seen)], "inproc")
    assert [k for k, _ in seen] == ["start", "step", "step", "step"]
    assert seen[0][1] == 0  # node start-up is still the set-up
    assert all(n > 1000 for k, n in seen[1:])  # every live object of the set-up (the imports alone are 1e4+)
    assert gc.get_freeze_count() == 0


def test_a_failing_node_still_releases_the_heap():
    seen: list = []
    with pytest.raises(TransportError, match="boom"):
        run_graph([lambda ctx: Probe(ctx, seen, fail=True)], "inproc")
    assert seen[-1][1] > 1000 and gc.get_freeze_count() == 0


def test_freezing_is_skipped_when_the_collector_is_off_and_release_is_idempotent():
    heap = FrozenHeap()
    gc.disable()
    try:
        heap.freeze()
        assert not heap.frozen and gc.get_freeze_count() == 0
    finally:
        gc.enable()
    heap.freeze()
    assert heap.frozen and gc.get_freeze_count() > 0
    heap.release()
    heap.release()
    assert gc.get_freeze_count() == 0
