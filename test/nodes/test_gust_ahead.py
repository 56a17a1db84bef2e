"""The gust generator publishes the field of step n+1 with /clock t_n (the gust depends on sim
time alone): the aero node then has it before /wing/state n+1 arrives, and the lock step's
critical path on dds is structure -> aero -> structure. What it publishes is what it published
at each /clock: the same messages, byte for byte, in the same order, and none past the run's end.
"""

from __future__ import annotations

from pathlib import Path

from flexwing_ros import msgs
from flexwing_ros.bag import read_messages
from flexwing_ros.config import load_config
from flexwing_ros.nodes.gust_generator import GustGeneratorNode
from flexwing_ros.transport.inproc import InprocContext, InprocGraph

HERE = Path(__file__).resolve().parents[1]
BAG = HERE / "data" / "reference_small_bag"
SMALL = HERE / "nodes" / "small.yaml"


def _clocks() -> list[object]:
    return [msgs.deserialize(m.data, m.typename) for m in read_messages(BAG) if m.topic == "/clock"]


def _node() -> tuple[GustGeneratorNode, list[tuple[str, int, bytes]]]:
    graph = InprocGraph()
    node = GustGeneratorNode(InprocContext(graph, {}), cfg=load_config(SMALL))
    got: list[tuple[str, int, bytes]] = []
    for pub in (node.servo_pub, node.field_pub):
        pub._send = lambda msg, pub=pub: got.append(
            (pub.topic_name, msgs.time_to_ns(msg.header.stamp), msgs.serialize(msg, pub.typename)))
    graph.started = True
    return node, got


def test_the_field_of_the_next_step_goes_out_with_the_clock() -> None:
    clocks = _clocks()
    ahead, got = _node()
    ahead.on_tick(clocks[0])
    # t_0 and t_1 after the first tick
    assert [(t, s) for t, s, _ in got] == [("/gust/servo", 0), ("/gust/field", 0),
                                           ("/gust/servo", ahead._dt_ns), ("/gust/field", ahead._dt_ns)]
    ahead.on_tick(clocks[1])
    assert [s for t, s, _ in got if t == "/gust/field"] == [0, ahead._dt_ns, 2 * ahead._dt_ns]


def test_ahead_publishes_what_each_clock_did_and_nothing_past_the_end() -> None:
    clocks = _clocks()
    assert len(clocks) > 10
    ahead, got_ahead = _node()
    for clock in clocks:
        ahead.on_tick(clock)
    each, got_each = _node()
    for clock in clocks:
        each.on_clock(clock)
    # the tunnel's last /clock is the run's last step: nothing is published beyond it
    assert got_ahead == got_each


def test_a_clock_off_the_step_grid_is_answered_at_its_own_time() -> None:
    """A /clock the tunnel did not send (a replayed or foreign clock) is published at its time,
    with nothing ahead of it."""
    node, got = _node()
    node.on_tick(node._clock_msg(node._dt_ns // 2))
    assert [s for t, s, _ in got if t == "/gust/field"] == [node._dt_ns // 2]
