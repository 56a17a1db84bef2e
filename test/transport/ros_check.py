"""Run in .venv-ros: the standard-types toy graph on the ros transport and on inproc.

Prints one JSON line: per-topic recordings' equality, counts, and the custom-type refusal.
"""

import json
import sys

from flexwing_ros.errors import TransportError
from flexwing_ros.transport.runner import run_graph
from flexwing_ros.transport.toy import STD_GRAPH, TOY_GRAPH


def record(transport: str, steps: int) -> tuple[dict, object]:
    rows: dict = {}
    result = run_graph(STD_GRAPH, transport, parameters={"std_clock": {"steps": steps}},
                       recorder=lambda t, n, s, d: rows.setdefault(t, []).append([s, d.hex()]))
    return rows, result


def main() -> int:
    steps = int(sys.argv[1])
    ros, ros_result = record("ros", steps)
    inproc, _ = record("inproc", steps)
    try:
        run_graph(TOY_GRAPH, "ros")
        refusal = None
    except TransportError as exc:
        refusal = str(exc)
    # ROS parameters (--ros-args -p) override the graph's parameters under the ros transport.
    import rclpy  # noqa: F401  (rclpy reads --ros-args from the process arguments by default)
    from flexwing_ros.transport.ros import run_ros
    sys.argv += ["--ros-args", "-p", "steps:=3"]
    override = run_ros(STD_GRAPH, parameters={"std_clock": {"steps": 50}})
    print(json.dumps({
        "override_clock_count": override.published["/clock"],
        "equal": {t: ros.get(t) == rows for t, rows in inproc.items()},
        "counts": {t: len(rows) for t, rows in ros.items()},
        "reason": ros_result.reason, "sim_time": ros_result.sim_time,
        "custom_refusal": refusal,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
