"""What every flexwing node shares: topic names, QoS, and reading the config.

A node gets its :class:`~flexwing_ros.config.Config` either directly (the graph builder passes it,
pickled to each process on dds) or from its ``config`` parameter (a YAML path, as with
``ros2 run flexwing_ros <node> --ros-args -p config:=config/meng2021.yaml``).
"""

from __future__ import annotations

from flexwing_ros.blas import limit_blas_threads
from flexwing_ros.config import Config, load_config
from flexwing_ros.errors import ConfigError
from flexwing_ros.msgs import (  # the message types, defined with the messages
    T_ADXL,
    T_CLOCK,
    T_CONDITION,
    T_FBG,
    T_FIELD,
    T_IMU,
    T_LATTICE,
    T_LOADS,
    T_MARKERS,
    T_POINT,
    T_SERVO,
    T_SHAPE,
    T_STATE,
    T_TF,
)
from flexwing_ros.transport.api import LATCHED, LOCKSTEP, Node, QoSProfile

# Topics (docs/architecture.md, the node graph).
CLOCK = "/clock"
CONDITION = "/tunnel/condition"
GUST_SERVO = "/gust/servo"
GUST_FIELD = "/gust/field"
AERO_LOADS = "/aero/loads"
AERO_LATTICE = "/aero/lattice"
WING_STATE = "/wing/state"
FBG = "/sensors/fbg"
ADXL_RAW = "/sensors/adxl345/raw"
ADXL_IMU = "/sensors/adxl345/imu"
SDT_SHAPE = "/sdt/shape"
SDT_TIP = "/sdt/tip"
TF = "/tf"
TF_STATIC = "/tf_static"
MARKERS = "/wing/markers"

#: Coupling and sensor topics are all reliable and lossless: the recorded bag must hold every
#: sample, and the determinism test compares payloads byte for byte.
COUPLING_QOS: QoSProfile = LOCKSTEP
SENSOR_QOS: QoSProfile = LOCKSTEP
CONDITION_QOS: QoSProfile = LATCHED
#: /tf_static is latched, as tf2's static broadcaster offers it: a viewer joining late gets it.
TF_STATIC_QOS: QoSProfile = LATCHED


def node_config(node: Node, cfg: Config | None) -> Config:
    """The config handed to the node, or the one its ``config`` parameter names."""
    path = node.declare_parameter("config", "").value
    if cfg is not None:
        return cfg
    if not path:
        raise ConfigError(f"node {node.get_name()} needs a config: set its 'config' parameter to a YAML file")
    cfg = load_config(path)
    limit_blas_threads(cfg.run.blas_threads)  # a node started on its own (ros2 run): its own process
    return cfg


def stamp_ns(msg: object) -> int:
    """Header stamp of a message in nanoseconds."""
    head = msg.header.stamp  # type: ignore[attr-defined]
    return int(head.sec) * 1_000_000_000 + int(head.nanosec)


def ros_parameters(argv: list[str]) -> dict[str, object]:
    """``-p name:=value`` pairs of a ``--ros-args`` command line (values parsed as YAML scalars)."""
    import yaml

    params: dict[str, object] = {}
    args = list(argv)
    for i, arg in enumerate(args):
        if arg in ("-p", "--param") and i + 1 < len(args) and ":=" in args[i + 1]:
            name, value = args[i + 1].split(":=", 1)
            params[name] = yaml.safe_load(value) if value else ""
    return params


def console_main(node_class: type, argv: list[str] | None = None) -> int:
    """Body of a node's console script (``ros2 run flexwing_ros flexwing_<node>``): spin the node
    under rclpy with the parameters of the command line (``config`` names the YAML config)."""
    import sys

    from flexwing_ros.transport.ros import node_main, rclpy_available

    args = sys.argv[1:] if argv is None else argv
    if not rclpy_available():
        print(
            f"{node_class.__name__}: this console script runs one node under ROS 2 (rclpy not importable). "
            "Source a ROS 2 install, or run the whole graph without ROS: flexwing run CONFIG --transport dds",
            file=sys.stderr,
        )
        return 2
    return node_main(node_class, ros_parameters(args))
