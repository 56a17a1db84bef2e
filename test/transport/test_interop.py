"""Real ROS 2 interop (``make test-interop``; ``make test`` runs it too), loopback only.

1. Our toy graph on dds, and the real tunnel graph (config/meng2021.yaml, 0.05 s), publish /clock, /toy/imu (sensor_msgs/Imu) and custom-typed topics; a
   real rclpy node (the unofficial PyPI wheels, Fast DDS, in .venv-ros) subscribes to /clock and
   /toy/imu and must receive exactly the values we recorded, and its graph must list our custom
   topics under their ROS type names (flexwing_msgs/msg/...).
2. A real rclpy publisher's PointStamped samples are decoded exactly by our dds node.
3. The ros transport (our node classes as rclpy nodes) runs the standard-types toy graph and
   records byte-identical payloads to inproc. flexwing_msgs has no rclpy type support from the
   wheels (building it needs colcon and the rosidl CMake pipeline), so the custom-typed graph is
   refused with a TransportError, which is checked too.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from flexwing_ros import msgs
from flexwing_ros.transport.dds import DdsSettings
from flexwing_ros.transport.runner import run_graph
from flexwing_ros.transport.toy import TOY_GRAPH, toy_parameters

pytestmark = [pytest.mark.interop, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[2]
ROS_PY = ROOT / ".venv-ros" / "bin" / "python"


def test_real_rclpy_reads_our_dds_graph(ros_python: Path, dds_domain: int, ros_environment, line_reader) -> None:
    domain = dds_domain
    steps = 30
    probe = subprocess.Popen(
        [str(ros_python), str(ROOT / "test/transport/rclpy_probe.py"), "--count", str(steps + 1),
         "--wait-topic", "/toy/state", "--wait-topic", "/toy/condition", "--timeout", "60"],
        env=ros_environment(domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert line_reader(probe, 120).strip() == "READY"
        rows: list = []
        result = run_graph(
            TOY_GRAPH, "dds", recorder=lambda *r: rows.append(r),
            parameters=toy_parameters(steps=steps, seed=3),
            dds_settings=DdsSettings(domain_id=domain, start_timeout=60,
                                     external_readers=(("/clock", 1), ("/toy/imu", 1))),
        )
        out, err = probe.communicate(timeout=90)
    finally:
        if probe.poll() is None:
            probe.kill()
    assert result.reason == "quiescent"
    got = json.loads(out.strip().splitlines()[-1])

    sent_clock = [stamp for topic, _, stamp, _ in rows if topic == "/clock"]
    assert got["clock"] == sent_clock and len(sent_clock) == steps + 1
    sent_imu = []
    for topic, typename, _, data in rows:
        if topic == "/toy/imu":
            m = msgs.deserialize(data, typename)
            a = m.linear_acceleration
            sent_imu.append([msgs.time_to_ns(m.header.stamp), m.header.frame_id, a.x, a.y, a.z,
                             m.linear_acceleration_covariance.tolist()])
    # Exact equality: doubles cross the wire bit for bit (JSON round-trips float64 exactly).
    assert got["imu"] == sent_imu

    topics = got["topics"]
    assert topics["/toy/state"] == ["flexwing_msgs/msg/BeamState"]
    assert topics["/toy/condition"] == ["flexwing_msgs/msg/TunnelCondition"]
    assert topics["/toy/imu"] == ["sensor_msgs/msg/Imu"]
    assert topics["/clock"] == ["rosgraph_msgs/msg/Clock"]


def test_real_rclpy_reads_the_tunnel_graph(ros_python: Path, dds_domain: int, ros_environment, line_reader) -> None:
    """The real graph (config/meng2021.yaml, 0.05 s) on dds: /clock and /sensors/adxl345/imu as
    a real rclpy node receives them equal what we record, and the custom topics are listed."""
    from flexwing_ros.config import load_config
    from flexwing_ros.tunnel_graph import node_factories

    cfg = load_config(ROOT / "config" / "meng2021.yaml")
    imu_topic = "/sensors/adxl345/imu"

    def recording(transport: str, **kwargs) -> list:
        rows: list = []
        run_graph(node_factories(cfg), transport, recorder=lambda *r: rows.append(r), until=0.05, **kwargs)
        return rows

    # inproc first: the run is deterministic, so it says how many messages the probe must await.
    expected = recording("inproc")
    n_clock = sum(1 for r in expected if r[0] == "/clock")
    n_imu = sum(1 for r in expected if r[0] == imu_topic)
    assert n_clock > 10 and n_imu > 5
    domain = dds_domain
    probe = subprocess.Popen(
        [str(ros_python), str(ROOT / "test/transport/rclpy_probe.py"), "--imu-topic", imu_topic,
         "--count", str(n_clock), "--count-imu", str(n_imu), "--wait-topic", "/wing/state",
         "--timeout", "90"],
        env=ros_environment(domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert line_reader(probe, 120).strip() == "READY"
        rows = recording("dds", dds_settings=DdsSettings(
            domain_id=domain, start_timeout=90, external_readers=(("/clock", 1), (imu_topic, 1))))
        out, err = probe.communicate(timeout=120)
    finally:
        if probe.poll() is None:
            probe.kill()
    got = json.loads(out.strip().splitlines()[-1])
    assert got["clock"] == [stamp for topic, _, stamp, _ in rows if topic == "/clock"]
    imu = []
    for topic, typename, _, data in rows:
        if topic == imu_topic:
            m = msgs.deserialize(data, typename)
            a = m.linear_acceleration
            imu.append([msgs.time_to_ns(m.header.stamp), m.header.frame_id, a.x, a.y, a.z,
                        m.linear_acceleration_covariance.tolist()])
    assert got["imu"] == imu and len(imu) == n_imu
    # and the dds run recorded what inproc did: the same messages at the same stamps. Ordered by
    # the whole row, as test_tunnel_graph's dds test does: the viz node publishes /wing/markers
    # from /wing/state and from /aero/lattice, two messages at one stamp, and on dds which of the
    # two inputs reaches it first is arrival order (docs/transports.md), so a sort on the stamp
    # alone kept that order and compared a timing.
    assert sorted(rows) == sorted(expected)
    assert got["topics"]["/wing/state"] == ["flexwing_msgs/msg/BeamState"]
    assert got["topics"]["/aero/loads"] == ["flexwing_msgs/msg/AeroLoads"]
    assert got["topics"][imu_topic] == ["sensor_msgs/msg/Imu"]


def test_ros_transport_on_real_rclpy(ros_python: Path, dds_domain: int, ros_environment) -> None:
    domain = dds_domain
    done = subprocess.run([str(ros_python), str(ROOT / "test/transport/ros_check.py"), "40"],
                          env=ros_environment(domain), capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr[-2000:]
    got = json.loads(done.stdout.strip().splitlines()[-1])
    assert got["equal"] == {"/clock": True, "/std/imu": True, "/std/tip": True, "/std/slow": True}
    assert got["counts"] == {"/clock": 41, "/std/imu": 41, "/std/tip": 41, "/std/slow": 10}
    assert got["reason"] == "quiescent"
    assert "no type support for flexwing_msgs/msg/" in got["custom_refusal"]
    # `--ros-args -p steps:=3` overrode the graph's steps=50: ticks 0..3.
    assert got["override_clock_count"] == 4



def test_our_dds_node_reads_what_real_rclpy_publishes(ros_python: Path, dds_domain: int, ros_environment) -> None:
    from flexwing_ros.transport.toy import ToyEcho

    domain = dds_domain
    count = 25
    talker = subprocess.Popen(
        [str(ros_python), str(ROOT / "test/transport/rclpy_probe.py"), "--count", "0",
         "--publish", str(count), "--timeout", "60"],
        env=ros_environment(domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    echoes: list = []

    def until(topic, typename, stamp, data):
        echo = msgs.deserialize(data, typename)
        if echo.header.frame_id != "ping":  # the talker pings until one comes back, then sends
            echoes.append(echo)
        return len(echoes) == count

    try:
        result = run_graph([ToyEcho], "dds", until=until, parameters={"echo": {"use_sim_time": False}},
                           dds_settings=DdsSettings(domain_id=domain, start_timeout=60),
                           timeout=60)  # a lost sample must fail, not hang
        out, err = talker.communicate(timeout=60)
    finally:
        if talker.poll() is None:
            talker.kill()
    assert "MATCHED" in out and "ECHOED" in out, err[-2000:]
    assert result.reason == "until"
    assert [e.point.x for e in echoes] == [0.5 * i for i in range(count)]
    assert [e.point.y for e in echoes] == [-1.0 / (i + 1) for i in range(count)]
    assert [e.point.z for e in echoes] == [1e-300 * i for i in range(count)]
    assert [msgs.time_to_ns(e.header.stamp) for e in echoes] == [i * 1_000_000 for i in range(count)]
    assert all(e.header.frame_id == "probe" for e in echoes)


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
