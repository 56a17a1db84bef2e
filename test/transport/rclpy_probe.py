"""A real rclpy node (run in .venv-ros) that listens to a flexwing graph running on dds.

It subscribes to /clock (rosgraph_msgs/Clock) and an Imu topic (sensor_msgs/Imu), prints
``READY`` once its subscriptions exist, collects until it has ``--count`` messages of each (or
times out), then prints one JSON line: the values received and the ROS graph's topic list
(``get_topic_names_and_types``). Standalone: imports rclpy and the standard messages only.
"""

import argparse
import json
import sys
import time

import rclpy
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--imu-topic", default="/toy/imu")
    parser.add_argument("--count", type=int, required=True, help="/clock messages to await")
    parser.add_argument("--count-imu", type=int, default=None, help="Imu messages (default --count)")
    parser.add_argument("--timeout", type=float, default=60.0)
    parser.add_argument("--wait-topic", action="append", default=[],
                        help="also wait until the graph lists this topic")
    parser.add_argument("--publish", type=int, default=0,
                        help="instead: publish this many PointStamped on /probe/point and exit")
    args = parser.parse_args()
    if args.publish:
        return publish(args.publish, args.timeout)

    rclpy.init()
    node = rclpy.create_node("flexwing_interop_probe")
    qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10000)
    clocks, imus = [], []
    node.create_subscription(
        Clock, "/clock", lambda m: clocks.append(m.clock.sec * 1_000_000_000 + m.clock.nanosec), qos)
    node.create_subscription(
        Imu, args.imu_topic,
        lambda m: imus.append([m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec,
                               m.header.frame_id, m.linear_acceleration.x, m.linear_acceleration.y,
                               m.linear_acceleration.z, list(m.linear_acceleration_covariance)]),
        qos)
    print("READY", flush=True)
    deadline = time.monotonic() + args.timeout
    topics = {}
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
        topics = dict(node.get_topic_names_and_types())
        count_imu = args.count if args.count_imu is None else args.count_imu
        if (len(clocks) >= args.count and len(imus) >= count_imu
                and all(t in topics for t in args.wait_topic)):
            break
    print(json.dumps({"clock": clocks, "imu": imus, "topics": topics}), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


def publish(count: int, timeout: float) -> int:
    """Publish `count` PointStamped (x = 0.5 i, stamp i ms, frame_id "probe") once the graph's
    reader has matched: after a ping has come back from the graph's echo."""
    from geometry_msgs.msg import PointStamped

    rclpy.init()
    node = rclpy.create_node("flexwing_interop_talker")
    qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10000)
    pub = node.create_publisher(PointStamped, "/probe/point", qos)
    deadline = time.monotonic() + timeout
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    print("MATCHED" if pub.get_subscription_count() else "UNMATCHED", flush=True)
    # Our writer's match is not yet the reader's: a volatile reader that matches the writer later
    # gets none of what was sent before (all of it, when the data go out at once). So ping
    # (frame_id "ping") until a ping comes back on /probe/echo: the graph's reader has it then.
    echoed: list = []
    node.create_subscription(PointStamped, "/probe/echo", lambda m: echoed.append(m.header.frame_id), qos)
    while "ping" not in echoed and time.monotonic() < deadline:
        ping = PointStamped()
        ping.header.frame_id = "ping"
        pub.publish(ping)
        wait = time.monotonic() + 0.1
        while "ping" not in echoed and time.monotonic() < wait:
            rclpy.spin_once(node, timeout_sec=0.02)
    print("ECHOED" if "ping" in echoed else "NO ECHO", flush=True)
    for i in range(count):
        msg = PointStamped()
        msg.header.stamp.nanosec = i * 1_000_000
        msg.header.frame_id = "probe"
        msg.point.x, msg.point.y, msg.point.z = 0.5 * i, -1.0 / (i + 1), 1e-300 * i
        pub.publish(msg)
    end = time.monotonic() + 2.0  # let reliable delivery finish before the node goes away
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
