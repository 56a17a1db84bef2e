"""Each instrument node's fast path (compiled kernels, prebuilt messages, IndexedRng) publishes what
its reference path (numpy, msgs.make, a fresh default_rng per sample) publishes.

Inputs are the messages of the reference bag (test/data/reference_small_bag: test/nodes/small.yaml,
seed 3), fed to two copies of each node, one switched to its reference with ``use_reference()``.
The quantized instruments (FBG wavelengths to 1 pm, ADXL345 counts) must agree byte for byte; the
float outputs (SDT shape, gust servo and field) to round-off: a few ulps of O(1e2) operations.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flexwing_ros import msgs
from flexwing_ros.bag import read_messages
from flexwing_ros.config import load_config
from flexwing_ros.transport.inproc import InprocContext, InprocGraph

HERE = Path(__file__).resolve().parents[1]
BAG = HERE / "data" / "reference_small_bag"
SMALL = HERE / "nodes" / "small.yaml"


@pytest.fixture(scope="module")
def inputs() -> dict[str, list[object]]:
    out: dict[str, list[object]] = {}
    for m in read_messages(BAG):
        out.setdefault(m.topic, []).append(msgs.deserialize(m.data, m.typename))
    return out


def _outputs(cls: type, method: str, seq: list[object], reference: bool, cfg: object = None) -> list[tuple[str, bytes]]:
    graph = InprocGraph()
    node = cls(InprocContext(graph, {}), cfg=cfg or load_config(SMALL))
    if reference:
        node.use_reference()
    got: list[tuple[str, bytes]] = []
    for name, pub in vars(node).items():
        if name.endswith("pub") and hasattr(pub, "_send"):
            pub._send = lambda msg, pub=pub: got.append((pub.topic_name, msgs.serialize(msg, pub.typename)))
    graph.started = True
    for msg in seq:
        getattr(node, method)(msg)
    return got


def _node(name: str) -> tuple[type, str, str]:
    from flexwing_ros.nodes.adxl345 import Adxl345Node
    from flexwing_ros.nodes.fbg_interrogator import FbgInterrogatorNode
    from flexwing_ros.nodes.gust_generator import GustGeneratorNode
    from flexwing_ros.nodes.sdt import SdtNode
    from flexwing_ros.nodes.tunnel import TunnelNode

    return {
        "fbg": (FbgInterrogatorNode, "on_state", "/wing/state"),
        "adxl345": (Adxl345Node, "on_state", "/wing/state"),
        "sdt": (SdtNode, "on_scan", "/sensors/fbg"),
        "gust": (GustGeneratorNode, "on_clock", "/clock"),
        "tunnel": (TunnelNode, "on_state", "/wing/state"),
    }[name]


@pytest.mark.parametrize("name", ["fbg", "adxl345"])
def test_quantized_instruments_publish_the_same_bytes(inputs, name: str) -> None:
    cls, method, topic = _node(name)
    fast = _outputs(cls, method, inputs[topic], reference=False)
    ref = _outputs(cls, method, inputs[topic], reference=True)
    assert len(fast) == len(ref) > 10
    assert fast == ref


def _leaves(msg: object, prefix: str = "") -> list[tuple[str, object]]:
    fields = getattr(msg, "__dataclass_fields__", None)
    if fields is None:
        return [(prefix, msg)]
    out: list[tuple[str, object]] = []
    for name in fields:
        if name == "__msgtype__":
            continue
        out.extend(_leaves(getattr(msg, name), f"{prefix}.{name}"))
    return out


TYPES = {"/sdt/shape": msgs.T_SHAPE, "/sdt/tip": msgs.T_POINT, "/gust/servo": msgs.T_SERVO,
         "/gust/field": msgs.T_FIELD, "/clock": msgs.T_CLOCK, "/tunnel/condition": msgs.T_CONDITION}


@pytest.mark.parametrize("name", ["sdt", "gust", "tunnel"])
def test_float_outputs_equal_the_reference_to_round_off(inputs, name: str) -> None:
    cls, method, topic = _node(name)
    fast = _outputs(cls, method, inputs[topic], reference=False)
    ref = _outputs(cls, method, inputs[topic], reference=True)
    assert len(fast) == len(ref) > 10
    for (ta, da), (tb, db) in zip(fast, ref):
        assert ta == tb
        a, b = _leaves(msgs.deserialize(da, TYPES[ta])), _leaves(msgs.deserialize(db, TYPES[tb]))
        assert [k for k, _ in a] == [k for k, _ in b]
        for (key, x), (_, y) in zip(a, b):
            if isinstance(y, np.ndarray) and y.dtype.kind == "f":
                # round-off of the kernels' reordered sums (a few ulps of O(1e2) operations)
                np.testing.assert_allclose(x, y, rtol=0, atol=1e-12 * max(1.0, float(np.abs(y).max(initial=0.0))), err_msg=key)
            elif isinstance(y, float):
                assert abs(x - y) <= 1e-12 * max(1.0, abs(y)), key
            elif isinstance(y, np.ndarray):
                np.testing.assert_array_equal(x, y, err_msg=key)
            else:
                assert x == y, key


def test_adxl345_one_call_stream_publishes_what_the_step_path_publishes(inputs) -> None:
    """The node's one-call stream (Adxl345Stream) against its step path (StationForce, then
    Adxl345.step per ODR instant) on states at irregular times: steps shorter than the ODR
    period, several periods long, and repeated stamps; counts and their bytes are exact."""
    from flexwing_ros.nodes.adxl345 import Adxl345Node

    seq = inputs["/wing/state"]
    rng = np.random.default_rng(8)
    times = np.cumsum(rng.choice([0.0, 0.0004, 0.0025, 0.0031, 0.011], size=len(seq)))
    feed = []
    for msg, t in zip(seq, times):
        ns = int(round(t * 1e9))
        feed.append(type(msg)(**{**{k: getattr(msg, k) for k in msg.__dataclass_fields__ if k != "__msgtype__"},
                                 "header": msgs.header(ns / 1e9, "wing")}))

    def run(stream: bool) -> list[tuple[str, bytes]]:
        graph = InprocGraph()
        node = Adxl345Node(InprocContext(graph, {}), cfg=load_config(SMALL))
        if not stream:
            node._leave_stream()
        elif node.stream is None:
            pytest.skip("no numba: the node takes the step path")
        got: list[tuple[str, bytes]] = []
        for pub in (node.raw_pub, node.imu_pub):
            pub._send = lambda msg, pub=pub: got.append((pub.topic_name, msgs.serialize(msg, pub.typename)))
        graph.started = True
        for msg in feed:
            node.on_state(msg)
        return got

    fast, steps = run(True), run(False)
    assert len(fast) == len(steps) > 2 * len(seq)
    assert fast == steps


def test_gust_one_call_stream_publishes_what_the_step_path_publishes() -> None:
    """The gust node's GustStream against GustGenerator.step + field_at, byte for byte, on clocks
    through the gust's start and ramp, at irregular intervals and with a repeated clock (which
    the step path takes, the stream continuing after it)."""
    from dataclasses import replace

    from flexwing_ros.nodes.gust_generator import GustGeneratorNode

    cfg = load_config(SMALL)
    cfg = replace(cfg, gust=replace(cfg.gust, kind="sinusoidal", frequency_hz=5.0, blade_amplitude_deg=6.0,
                                    coefficient=0.3, ramp_cycles=1.0))  # the start: tunnel.settle_time
    rng = np.random.default_rng(5)
    times = np.concatenate([[0.0], np.cumsum(rng.choice([0.0, 0.001, 0.002, 0.0037], size=600))])
    clocks = [msgs.make(msgs.T_CLOCK, clock=msgs.time_msg(float(t))) for t in times]

    def run(stream: bool) -> list[tuple[str, bytes]]:
        graph = InprocGraph()
        node = GustGeneratorNode(InprocContext(graph, {}), cfg=cfg)
        if not stream:
            node._leave_stream()
        elif node.stream is None:
            pytest.skip("no numba: the node takes the step path")
        got: list[tuple[str, bytes]] = []
        for pub in (node.servo_pub, node.field_pub):
            pub._send = lambda msg, pub=pub: got.append((pub.topic_name, msgs.serialize(msg, pub.typename)))
        graph.started = True
        for msg in clocks:
            node.on_clock(msg)
        return got

    fast, steps = run(True), run(False)
    assert len(fast) == len(steps) == 2 * len(clocks)
    assert fast == steps
