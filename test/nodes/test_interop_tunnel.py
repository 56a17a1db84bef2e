"""The tunnel graph on dds read by a real rclpy node (the ros-rclpy wheels, Fast DDS, .venv-ros).

The rclpy node subscribes to /clock and /sensors/adxl345/imu of our tunnel graph and must get
exactly the values our bag recorded; the ROS graph must list our custom topics under their ROS
type names. Loopback only (ROS_LOCALHOST_ONLY, and our Cyclone configuration).
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from flexwing_ros import msgs
from flexwing_ros.bag import read_messages

pytestmark = [pytest.mark.interop, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[2]


def test_real_rclpy_reads_the_tunnel_graph(ros_python, small_cfg, tmp_path, dds_domain, ros_environment, line_reader):
    from flexwing_ros.tunnel_graph import run_tunnel
    from flexwing_ros.transport.dds import DdsSettings

    domain = dds_domain
    env = ros_environment(domain)
    steps = round(small_cfg.run.duration / small_cfg.run.dt)
    imu_count = 17  # 400 Hz over 0.04 s of 2 ms states (as recorded; checked below)
    probe = subprocess.Popen(
        [str(ros_python), str(ROOT / "test/transport/rclpy_probe.py"), "--count", str(imu_count),
         "--imu-topic", "/sensors/adxl345/imu", "--wait-topic", "/wing/state", "--wait-topic", "/sensors/fbg",
         "--timeout", "90"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert line_reader(probe, 120).strip() == "READY"
        bag = tmp_path / "dds"
        run_tunnel(small_cfg, bag, transport="dds", dds_settings=DdsSettings(
            domain_id=domain, start_timeout=90, external_readers=(("/clock", 1), ("/sensors/adxl345/imu", 1))))
        out, err = probe.communicate(timeout=120)
    finally:
        if probe.poll() is None:
            probe.kill()
    got = json.loads(out.strip().splitlines()[-1])
    recorded = list(read_messages(bag, ["/clock", "/sensors/adxl345/imu"]))
    clocks = [m.timestamp_ns for m in recorded if m.topic == "/clock"]
    # the probe stops once it has imu_count of each, so it may hold fewer /clock than were sent
    assert len(clocks) == steps and imu_count <= len(got["clock"]) <= steps
    assert got["clock"] == clocks[: len(got["clock"])]
    imu = []
    for m in recorded:
        if m.topic == "/sensors/adxl345/imu":
            d = m.decode()
            a = d.linear_acceleration
            imu.append([msgs.time_to_ns(d.header.stamp), d.header.frame_id, a.x, a.y, a.z,
                        d.linear_acceleration_covariance.tolist()])
    assert len(imu) == imu_count
    assert got["imu"] == imu  # bit for bit (JSON round-trips float64 exactly)
    topics = got["topics"]
    assert topics["/wing/state"] == ["flexwing_msgs/msg/BeamState"]
    assert topics["/sensors/fbg"] == ["flexwing_msgs/msg/FbgScan"]
    assert topics["/sensors/adxl345/imu"] == ["sensor_msgs/msg/Imu"]
