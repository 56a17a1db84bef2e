"""Build the tunnel's node graph from a config and run it on a transport, recording a bag.

``run_tunnel(cfg, out=..., transport=...)`` is what ``flexwing run`` and ``make run`` call: the
nodes of docs/architecture.md, each built from the same config, run in lock step on the chosen
transport while every published message goes into a rosbag2 (MCAP) bag. Whatever happens (a node
raising, a solver diverging, SIGINT) the bag is closed and valid, holding everything up to the stop.
"""

from __future__ import annotations

import functools
import logging
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from flexwing_ros.bag import BagRecorder
from flexwing_ros.blas import blas_threads
from flexwing_ros.config import CONFIG_KEY, Config, config_from_dict, dump_yaml, to_dict
from flexwing_ros.errors import FlexwingError, TransportError, UsageError
from flexwing_ros.names import TRANSPORTS
from flexwing_ros.stopping import shield

log = logging.getLogger(__name__)


def node_classes(cfg: Config) -> list[type]:
    """The node classes of the tunnel graph for this config, in start order."""
    from flexwing_ros.nodes.adxl345 import Adxl345Node
    from flexwing_ros.nodes.aero import AeroNode
    from flexwing_ros.nodes.fbg_interrogator import FbgInterrogatorNode
    from flexwing_ros.nodes.gust_generator import GustGeneratorNode
    from flexwing_ros.nodes.sdt import SdtNode
    from flexwing_ros.nodes.structure import StructureNode
    from flexwing_ros.nodes.tunnel import TunnelNode
    from flexwing_ros.nodes.viz import VizNode

    classes: list[type] = [TunnelNode]
    if cfg.aero is not None:  # the gust generator only matters to the air; a structural-only case has neither
        classes += [GustGeneratorNode, AeroNode]
    classes.append(StructureNode)
    if cfg.sensors is not None and cfg.sensors.fbg is not None:
        classes.append(FbgInterrogatorNode)
        classes.append(SdtNode)
    if cfg.sensors is not None and cfg.sensors.adxl345 is not None:
        classes.append(Adxl345Node)
    if cfg.viz.enabled:
        classes.append(VizNode)
    return classes


def node_factories(cfg: Config) -> list[Callable[[Any], Any]]:
    """Picklable factories ``factory(context) -> Node`` (dds runs each in its own process, or
    composes them as ``run.dds.containers`` says: each declares its node's name for that)."""
    factories = []
    for cls, name in zip(node_classes(cfg), _node_names(cfg)):
        factory = functools.partial(cls, cfg=cfg)
        factory.node_name = name  # type: ignore[attr-defined]
        factories.append(factory)
    return factories


def _node_names(cfg: Config) -> list[str]:
    """The names of ``node_classes(cfg)``, in the same order (the dds launcher checks them)."""
    names = ["tunnel"] + (["gust_generator", "aero"] if cfg.aero is not None else []) + ["structure"]
    if cfg.sensors is not None and cfg.sensors.fbg is not None:
        names += ["fbg_interrogator", "sdt"]
    if cfg.sensors is not None and cfg.sensors.adxl345 is not None:
        names.append("adxl345")
    if cfg.viz.enabled:
        names.append("viz")
    return names


def check_transport(transport: str) -> None:
    """A user error (exit 2) for a transport that does not exist or cannot run here."""
    if transport not in TRANSPORTS:
        raise UsageError(f"unknown transport {transport!r}; expected one of {', '.join(TRANSPORTS)}")
    if transport == "ros":
        from flexwing_ros.transport.ros import rclpy_available

        if not rclpy_available():
            raise UsageError("--transport ros needs rclpy (source a ROS 2 install); without ROS use --transport dds")


def preflight(cfg: Config) -> None:
    """Build what the nodes will build, so a config the core rejects fails before a bag is opened."""
    from flexwing_ros import assembly
    from flexwing_ros.errors import ConfigError

    if not cfg.wing.rigid:
        for i, row in enumerate(cfg.wing.section):
            if row.inertia <= 0.0:
                where = "wing.section.inertia" if len(cfg.wing.section) == 1 else f"wing.section[{i}].inertia"
                raise ConfigError("expected a positive torsional inertia for a time-domain run (with none, the "
                                  "twist degree of freedom has no mass and the step cannot be solved)", where)
    if cfg.aero is not None:
        assembly.build_model(cfg)  # builds the structure too (the same build_structure of cfg.wing)
        assembly.gust_generator(cfg)
    else:
        assembly.structural_model(cfg)
    if cfg.sensors is not None and cfg.sensors.fbg is not None:
        assembly.shape_sensing(cfg)
    if cfg.sensors is not None and cfg.sensors.adxl345 is not None:
        assembly.adxl345(cfg)


def offered_qos(topic: str) -> Any:
    """The rosbag2 offered QoS of a tunnel topic: its publishers' (docs/graph.md)."""
    from flexwing_ros.bag import qos_profile
    from flexwing_ros.nodes.common import CONDITION, CONDITION_QOS, COUPLING_QOS, TF_STATIC, TF_STATIC_QOS
    from flexwing_ros.transport.api import Durability, History, Reliability

    qos = {CONDITION: CONDITION_QOS, TF_STATIC: TF_STATIC_QOS}.get(topic, COUPLING_QOS)
    return qos_profile(reliable=qos.reliability == Reliability.RELIABLE,
                       transient_local=qos.durability == Durability.TRANSIENT_LOCAL, depth=qos.depth,
                       keep_all=qos.history == History.KEEP_ALL)


def with_duration(cfg: Config, duration: float) -> Config:
    """``cfg`` with another ``run.duration``, through the schema so the override meets the same
    checks as the file (finite, longer than dt, a whole number of steps)."""
    data = to_dict(cfg)
    data["run"]["duration"] = float(duration)
    return config_from_dict(data, source="--duration")


#: The unit of each number in ``flexwing run --json`` (counts and names have none).
RUN_UNITS = {"sim_time": "s", "wall_time": "s", "setup_time": "s", "realtime_factor": "1 (simulated s per wall s)",
             "steps": "count", "messages": "count", "topics": "count (messages per topic)", "overruns": "count",
             "worst_lag_s": "s", "stall_overruns": "count", "worst_stall_s": "s", "slow_steps": "count",
             "worst_step_cpu_s": "s (CPU)", "dds_domain_id": "id (ROS_DOMAIN_ID)",
             "live_sent": "messages", "live_dropped": "messages"}


@dataclass(frozen=True)
class RunSummary:
    """What ``flexwing run`` reports (its --json keys: bag, sim_time, wall_time, realtime_factor, steps, ...).

    ``overruns`` and ``worst_lag_s`` are those of a paced run (``run.realtime_factor`` > 0): the
    steps whose /clock went out later than one step's wall period after it was due, and the
    largest lateness of any step (s). ``stall_overruns`` are the overruns that the tunnel's
    thread being off the processor (preempted, hypervisor steal) accounts for, and
    ``worst_stall_s`` the longest such time in one step. ``slow_steps`` are the steps whose own
    computation on the tunnel's thread took more CPU time than one step's wall period, and
    ``worst_step_cpu_s`` the longest (RealtimePacer). None when the run was not paced.
    """

    bag: str | None  # None when the run failed before anything was recorded (no bag is left), or recorded none
    sim_time: float
    wall_time: float
    realtime_factor: float
    steps: int
    transport: str
    messages: int
    topics: dict[str, int]
    stopped_by: str
    error: str | None = None
    setup_time: float = 0.0
    overruns: int | None = None
    worst_lag_s: float | None = None
    stall_overruns: int | None = None
    worst_stall_s: float | None = None
    slow_steps: int | None = None
    worst_step_cpu_s: float | None = None
    dds_domain_id: int | None = None  # the DDS domain (ROS_DOMAIN_ID) of a dds or ros run; None on inproc
    live_sent: int | None = None  # messages handed to the live view (--live), None without one
    live_dropped: int | None = None  # messages the live view dropped because it fell behind

    def as_json(self) -> dict[str, Any]:
        return {
            "bag": self.bag, "sim_time": self.sim_time, "wall_time": self.wall_time,
            "realtime_factor": self.realtime_factor, "steps": self.steps, "transport": self.transport,
            "messages": self.messages, "topics": self.topics, "stopped_by": self.stopped_by,
            "error": self.error, "setup_time": self.setup_time,
            "overruns": self.overruns, "worst_lag_s": self.worst_lag_s,
            "stall_overruns": self.stall_overruns, "worst_stall_s": self.worst_stall_s,
            "slow_steps": self.slow_steps, "worst_step_cpu_s": self.worst_step_cpu_s, "dds_domain_id": self.dds_domain_id,
            "live_sent": self.live_sent, "live_dropped": self.live_dropped,
            "units": RUN_UNITS,
        }


def _stopped_by(result: Any, steps: int, cfg: Config) -> str:
    """Why the run ended: the transport's reason, except that a graph gone quiet once the state
    at run.duration is recorded ran its course ("duration"): the tunnel node stops the clock
    there itself, so no /clock is held back. "quiescent" is then only a stall."""
    if result is None:
        return "error"
    if result.reason == "quiescent" and steps >= round(cfg.run.duration / cfg.run.dt):
        return "duration"
    return str(result.reason)


def run_tunnel(
    cfg: Config,
    out: str | Path | None,
    *,
    transport: str | None = None,
    duration: float | None = None,
    progress: Callable[[float, float], None] | None = None,
    extra_factories: list[Callable[[Any], Any]] | None = None,
    dds_settings: Any = None,
    inproc_threads: int | None = None,
    live: Any = None,
) -> RunSummary:
    """Run the tunnel test of ``cfg`` and record every topic to the bag directory ``out``
    (``None``: no bag, only the summary's counts; the messages are built and serialized as ever).

    ``inproc_threads`` overrides ``run.inproc_threads`` (the bag is the same either way).
    ``live``: a :class:`~flexwing_ros.transport.live.LiveServer` (or anything with ``tap``, the
    recorder's signature, and ``sent`` / ``dropped`` counts) that gets every recorded message too.

    Raises:
        FlexwingError: after closing the bag, when the run failed (a node raised, the solver
            diverged, a process died, SIGINT); the message names the node and the sim time.
    """
    from flexwing_ros.transport.runner import run_graph

    if duration is not None:
        cfg = with_duration(cfg, duration)
    transport = transport or cfg.run.transport
    check_transport(transport)
    preflight(cfg)
    if dds_settings is None and transport == "dds":
        from flexwing_ros.assembly import dds_settings as settings_of

        dds_settings = settings_of(cfg)
    if dds_settings is not None:
        # resolved here, once, so the summary names the domain the launcher uses
        dds_settings = replace(dds_settings, domain_id=dds_settings.resolved_domain())
    domain_id = None
    if transport != "inproc":  # (the dds package is not imported on inproc)
        from flexwing_ros.transport.dds.domain import run_domain

        domain_id = run_domain(transport, dds_settings)
    factories = node_factories(cfg) + list(extra_factories or [])
    # one executor thread unless asked: on the tunnel graph a second costs more than it saves
    threads = (inproc_threads or cfg.run.inproc_threads or 1) if transport == "inproc" else 1
    bag = None
    if out is not None:
        custom = {"config": cfg.name, "seed": str(cfg.run.seed), "transport": transport, "dt": repr(cfg.run.dt),
                  CONFIG_KEY: dump_yaml(cfg)}
        bag = BagRecorder(out, custom_data=custom)
    counts: dict[str, int] = {}
    kept = True
    tap = live.tap if live is not None else None

    def record(topic: str, typename: str, stamp_ns: int, data: bytes) -> None:
        with shield:  # SIGINT/SIGTERM wait until the message is whole in the bag
            if topic not in counts:
                # the bag offers each topic with its publishers' QoS, which is what `ros2 bag play` uses
                bag.add_topic(topic, typename, offered_qos(topic))
                counts[topic] = 0
            bag.write(topic, typename, stamp_ns, data)
            counts[topic] += 1
        if tap is not None:
            tap(topic, typename, stamp_ns, data)  # never blocks: the live view queues or drops

    def count(topic: str, typename: str, stamp_ns: int, data: bytes) -> None:
        counts[topic] = counts.get(topic, 0) + 1
        if tap is not None:
            tap(topic, typename, stamp_ns, data)

    wall0 = time.perf_counter()
    error: FlexwingError | None = None
    result = None
    try:
        with blas_threads(cfg.run.blas_threads):  # the inproc graph (and the launcher) in this process
            result = run_graph(factories, transport, recorder=record if bag is not None else count,
                               until=cfg.run.duration, progress=progress,
                               dds_settings=dds_settings, threads=threads)
    except FlexwingError as exc:
        error = exc
    except KeyboardInterrupt as exc:  # SIGINT, or SIGTERM through the CLI's handler
        error = TransportError(f"interrupted ({getattr(exc, 'signame', 'SIGINT')})")
    finally:
        try:
            if bag is not None:
                bag.close()
        except FlexwingError as exc:  # e.g. a full disk at the summary: still report the run, and
            error = exc  # say what the bag holds and how to recover it, whatever stopped the run
        if bag is None:
            kept = False
        elif error is not None and not counts:
            shutil.rmtree(bag.path, ignore_errors=True)  # nothing was recorded: leave no empty bag behind
            kept = False
    total = time.perf_counter() - wall0
    # the real-time factor is that of the running graph (from the first node's start), without
    # the set-up (process start, the initial static aeroelastic equilibrium)
    wall = result.wall_time if result is not None else total
    steps = max(0, counts.get("/wing/state", 0) - 1)
    sim = steps * cfg.run.dt
    pacing = result.pacing if result is not None else None
    summary = RunSummary(
        bag=str(out) if kept else None, sim_time=sim, wall_time=wall, realtime_factor=sim / wall if wall > 0 else 0.0,
        setup_time=max(0.0, total - wall),
        steps=steps, transport=transport, messages=sum(counts.values()), topics=dict(sorted(counts.items())),
        stopped_by=_stopped_by(result, steps, cfg), error=str(error) if error else None,
        overruns=pacing["overruns"] if pacing else None, worst_lag_s=pacing["worst_lag_s"] if pacing else None,
        stall_overruns=pacing.get("stall_overruns") if pacing else None,
        worst_stall_s=pacing.get("worst_stall_s") if pacing else None,
        slow_steps=pacing.get("slow_steps") if pacing else None,
        worst_step_cpu_s=pacing.get("worst_step_cpu_s") if pacing else None,
        dds_domain_id=domain_id,
        live_sent=live.sent if live is not None else None, live_dropped=live.dropped if live is not None else None,
    )
    if error is not None:
        error.summary = summary  # type: ignore[attr-defined]
        raise error
    return summary


__all__ = ["RunSummary", "with_duration", "node_classes", "node_factories", "run_tunnel"]
