"""The dds lock step waits only for what it needs: which nodes are off the loop (and run at a
lower priority), and which topics wake a node process."""

from __future__ import annotations

import os

import pytest

from flexwing_ros import msgs
from flexwing_ros.transport.api import LOCKSTEP
from flexwing_ros.transport.dds.accounting import off_loop


def _ends(publishes: list[str], subscribes: list[str]) -> dict:
    return {"publishes": [(t, "x", LOCKSTEP) for t in publishes],
            "subscribes": [(t, "x", LOCKSTEP) for t in subscribes], "writer_guids": []}


def tunnel_graph_endpoints() -> dict:
    """The tunnel graph's endpoints as its nodes report them (every sim-time node reads /clock)."""
    return {
        "tunnel": _ends(["/clock", "/tunnel/condition"], ["/wing/state", "/clock"]),
        "gust_generator": _ends(["/gust/servo", "/gust/field"], ["/clock"]),
        "aero": _ends(["/aero/loads"], ["/wing/state", "/gust/field", "/clock"]),
        "structure": _ends(["/wing/state"], ["/aero/loads", "/clock"]),
        "fbg_interrogator": _ends(["/sensors/fbg"], ["/wing/state", "/clock"]),
        "sdt": _ends(["/sdt/shape", "/sdt/tip"], ["/sensors/fbg", "/clock"]),
        "adxl345": _ends(["/sensors/adxl345/raw", "/sensors/adxl345/imu"], ["/wing/state", "/clock"]),
    }


def test_the_rig_is_off_the_lock_step_loop() -> None:
    assert off_loop(tunnel_graph_endpoints()) == {"fbg_interrogator", "sdt", "adxl345"}


def test_a_structural_only_graph_keeps_the_structure_on_the_loop() -> None:
    ends = tunnel_graph_endpoints()
    for name in ("gust_generator", "aero"):
        del ends[name]
    ends["structure"] = _ends(["/wing/state"], ["/clock"])
    assert off_loop(ends) == {"fbg_interrogator", "sdt", "adxl345"}


def test_an_observer_that_feeds_back_is_on_the_loop() -> None:
    """A node whose output reaches the clock publisher, even through another node, gates the
    loop: it keeps its priority."""
    ends = tunnel_graph_endpoints()
    ends["tunnel"]["subscribes"].append(("/sdt/tip", "x", LOCKSTEP))
    assert off_loop(ends) == {"adxl345"}


def test_no_clock_publisher_no_loop() -> None:
    assert off_loop({"a": _ends(["/a"], ["/b"]), "b": _ends(["/b"], ["/a"])}) == set()


class _Timers:
    def __init__(self, timers: list) -> None:
        self.timers = timers


class _Slot:
    def __init__(self, by_topic: dict, timers: list) -> None:
        self.by_topic, self.node = by_topic, _Timers(timers)


def test_clock_wakes_only_nodes_that_read_it_or_have_timers() -> None:
    from flexwing_ros.transport.dds.node import DdsContext

    ctx = DdsContext.__new__(DdsContext)
    ctx.readers = {"/clock": None, "/wing/state": None}
    ctx.slots = [_Slot({"/wing/state": []}, [])]
    assert ctx._wakers() == {"/wing/state"}  # an instrument: its clock comes with its samples
    ctx.slots = [_Slot({"/wing/state": [], "/clock": []}, [])]
    assert ctx._wakers() == {"/wing/state", "/clock"}  # it subscribed /clock itself
    ctx.slots = [_Slot({"/wing/state": []}, ["a sim-time timer"])]
    assert ctx._wakers() == {"/wing/state", "/clock"}  # its timers fire on /clock
    # nodes composed in one process: /clock wakes it when any of them needs it
    ctx.slots = [_Slot({"/wing/state": []}, []), _Slot({"/wing/state": []}, [])]
    assert ctx._wakers() == {"/wing/state"}
    ctx.slots = [_Slot({"/wing/state": []}, []), _Slot({}, ["a sim-time timer"])]
    assert ctx._wakers() == {"/wing/state", "/clock"}


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "getpriority") or not os.path.isdir("/proc/self/task"),
                    reason="per-thread niceness is Linux's")
@pytest.mark.parametrize("nice", [5, 0])
def test_observer_processes_run_at_a_lower_priority(nice: int) -> None:
    """The probe only observes the toy loop: it runs ``observer_nice`` lower, and its clock is
    still the graph's (it takes /clock with its samples, not on a wake-up of its own)."""
    from flexwing_ros.transport.dds import DdsSettings
    from flexwing_ros.transport.runner import run_graph
    from flexwing_ros.transport.toy import ToyClock, ToySolver, toy_parameters

    from nice_graph import NiceProbe

    rows: list = []
    base = os.getpriority(os.PRIO_PROCESS, 0)
    result = run_graph((ToyClock, ToySolver, NiceProbe), "dds", recorder=lambda *r: rows.append(r),
                       parameters=toy_parameters(steps=20), dds_settings=DdsSettings(observer_nice=nice),
                       timeout=60)
    assert result.reason == "quiescent"
    probes = [msgs.deserialize(d, t) for topic, t, _, d in rows if topic == "/probe/nice"]
    assert len(probes) == 21
    assert {p.point.x for p in probes} == {float(min(19, base + nice))}
    assert result.sim_time == pytest.approx(0.2, abs=1e-12)



@pytest.mark.parametrize("t", [0.0, 0.002, 1.5, 123.456789, 2.0**31 - 1.0])
def test_the_clock_read_from_its_cdr_bytes_is_the_message_time(t: float) -> None:
    """A clock-only node sets its clock from the sample's bytes, not a deserialized message:
    the same ns, on either byte order."""
    import struct

    from flexwing_ros.transport.dds.node import clock_ns
    from flexwing_ros.transport.dds.settings import pad_payload

    clock_type = "rosgraph_msgs/msg/Clock"
    msg = msgs.make(clock_type, clock=msgs.time_msg(t))
    data = pad_payload(msgs.serialize(msg, clock_type))
    assert clock_ns(data) == msgs.time_to_ns(msg.clock)
    big_endian = b"\x00\x00\x00\x00" + struct.pack(">iI", msg.clock.sec, msg.clock.nanosec)
    assert clock_ns(big_endian) == msgs.time_to_ns(msg.clock)


@pytest.mark.slow
def test_a_clock_after_the_last_waking_sample_is_still_taken() -> None:
    """A clock-only node is not woken by /clock while it works, but is once idle: with the gust
    published a step ahead, the run's last /clock can come after the last sample that wakes
    such a node (the structure, the rig), and the graph must still settle (not stall on a count
    it never takes)."""
    from flexwing_ros.transport.dds import DdsSettings
    from flexwing_ros.transport.runner import run_graph

    from late_clock_graph import ClockOnly, LateClock

    result = run_graph((LateClock, ClockOnly), "dds", recorder=lambda *r: None,
                       parameters={"late_clock": {"use_sim_time": False}},
                       dds_settings=DdsSettings(node_timeout=5.0, stall_timeout=5.0), timeout=30)
    assert result.reason == "quiescent"
    assert result.delivered == 2  # /toy/state, then the late /clock
