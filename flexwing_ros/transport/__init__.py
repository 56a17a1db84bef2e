"""Transports: the rclpy-like Node API and its inproc, dds and ros backends.

Write a node against :class:`Node` (rclpy's method names), then run a graph of node factories
with :func:`run_graph` on ``"inproc"`` (default), ``"dds"`` or ``"ros"``. See docs/transports.md.
"""

from flexwing_ros.transport.api import (
    LATCHED,
    LOCKSTEP,
    SENSOR_DATA,
    Clock,
    Durability,
    History,
    Node,
    NodeFactory,
    Parameter,
    Publisher,
    QoSProfile,
    Recorder,
    Reliability,
    StopPredicate,
    Subscription,
    Time,
    Timer,
)
from flexwing_ros.transport.runner import TRANSPORTS, run_graph
from flexwing_ros.transport.pacing import RealtimePacer
from flexwing_ros.transport.result import GraphResult
from flexwing_ros.transport.sync import ExactTimeSynchronizer

__all__ = [
    "LATCHED",
    "LOCKSTEP",
    "SENSOR_DATA",
    "TRANSPORTS",
    "Clock",
    "Durability",
    "ExactTimeSynchronizer",
    "GraphResult",
    "History",
    "Node",
    "NodeFactory",
    "Parameter",
    "Publisher",
    "QoSProfile",
    "RealtimePacer",
    "Recorder",
    "Reliability",
    "StopPredicate",
    "Subscription",
    "Time",
    "Timer",
    "run_graph",
]
