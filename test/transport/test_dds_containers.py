"""Nodes composed in one dds process (DdsSettings.containers): the same payloads as inproc, the
same fault reports, each node still a node."""

from __future__ import annotations

import functools

import pytest

from flexwing_ros.errors import TransportError
from flexwing_ros.transport.dds import DdsSettings
from flexwing_ros.transport.dds.launcher import compose, factory_node_name
from flexwing_ros.transport.dds.node import process_name
from flexwing_ros.transport.runner import run_graph
from flexwing_ros.transport.toy import TOY_GRAPH, toy_parameters

#: the node name of each TOY_GRAPH class, in its order
TOY_NAMES = ("clock", "solver", "sensor", "fusion")


def named(factories: list, names: tuple[str, ...]) -> list:
    out = []
    for factory, name in zip(factories, names):
        p = functools.partial(factory)
        p.node_name = name
        out.append(p)
    return out


def per_topic(rows: list) -> dict:
    out: dict = {}
    for topic, typename, stamp, data in rows:
        out.setdefault(topic, []).append((typename, stamp, data))
    return out


def test_compose_groups_factories_by_their_declared_names() -> None:
    f = named(TOY_GRAPH, TOY_NAMES)
    assert [factory_node_name(x) for x in f] == list(TOY_NAMES)
    assert factory_node_name(TOY_GRAPH[0]) is None  # a bare class declares nothing
    assert compose(f, ()) == [[0], [1], [2], [3]]
    assert compose(f, (("solver", "clock"),)) == [[0, 1], [2], [3]]  # graph order inside a process
    assert compose(f, (("clock", "fusion"), ("solver",))) == [[0, 3], [1], [2]]
    assert compose(f, (("clock", "nobody"),)) == [[0], [1], [2], [3]]  # names the graph lacks: ignored
    assert compose(list(TOY_GRAPH), (("clock", "solver"),)) == [[0], [1], [2], [3]]  # undeclared: alone
    with pytest.raises(TransportError, match="node 'clock' is in two dds containers"):
        compose(f, (("clock",), ("clock", "solver")))
    assert process_name(["aero"]) == "fw-aero"
    assert process_name(["tunnel", "gust_generator", "aero", "structure"]) == "fw-tunnel+3"
    assert process_name(["fbg_interrogator", "sdt"]) == "fw-fbg_interr+1"  # Linux keeps 15 characters


@pytest.mark.slow
@pytest.mark.parametrize("containers", [
    (("clock", "solver"), ("sensor", "fusion")),  # the lock step in one process, its observers in another
    (TOY_NAMES,),  # everything in one process
])
def test_composed_toy_graph_is_byte_identical_to_inproc(containers) -> None:
    """Every topic carries the same payloads, stamps and order as on inproc, and the counts the
    launcher's quiescence test uses agree (the run ends quiescent, not stalled)."""
    params = toy_parameters(steps=200, seed=7)
    a: list = []
    b: list = []
    ra = run_graph(TOY_GRAPH, "inproc", recorder=lambda *r: a.append(r), parameters=params)
    rb = run_graph(named(TOY_GRAPH, TOY_NAMES), "dds", recorder=lambda *r: b.append(r), parameters=params,
                   dds_settings=DdsSettings(containers=containers))
    assert ra.reason == rb.reason == "quiescent"
    assert ra.published == rb.published
    assert rb.nodes == TOY_NAMES
    assert per_topic(a) == per_topic(b)


@pytest.mark.slow
def test_a_composed_node_failing_is_named_and_a_dead_container_names_its_nodes() -> None:
    f = named(TOY_GRAPH, TOY_NAMES)
    settings = DdsSettings(containers=(("clock", "solver"),))
    with pytest.raises(TransportError,
                       match=r"node 'solver' failed at sim time 0\.050000 s: RuntimeError: toy solver diverged"):
        run_graph(f, "dds", parameters=toy_parameters(steps=100, fail_at_step=5), dds_settings=settings)
    with pytest.raises(TransportError,
                       match=r"nodes 'clock', 'solver' \(one process\) died \(exit code 3\) at sim time 0\.0[45]0000 s"):
        run_graph(f, "dds", parameters=toy_parameters(steps=100, exit_at_step=5), dds_settings=settings)
