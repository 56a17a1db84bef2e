"""The dds transport's own cost per lock step: the tunnel graph with trivial callbacks.

    .venv/bin/python benchmarks/bench_dds.py [--duration 2] [--no-rig] [--repeat 3] [--profile DIR]
        [--no-ahead] [--physics] [--containers config|none]

Runs the tunnel graph's topology (docs/graph.md) with every node but the tunnel replaced by one
that republishes a real message of the default tunnel test (taken from a short inproc run of
config/meng2021.yaml), restamped: the same topics, types, sizes and QoS, and no physics. The
step time is then the transport's floor: /clock -> gust -> aero -> structure -> /wing/state ->
tunnel over DDS, with the launcher recording everything to a bag, and (unless ``--no-rig``) the
rig's three nodes beside it. Prints ms per 2 ms step and the real-time factor (set-up excluded),
best and median of ``--repeat`` runs, with the load. Prints figures; asserts nothing.

The gust echo publishes step n+1 with /clock t_n, as the gust generator does (the chain each
step waits for is then structure -> aero -> structure); ``--no-ahead`` gives the chain before,
the field of t_n on /clock t_n. ``--physics`` then runs the real tunnel graph on dds too and
prints, per node, the time of its step callback and its process's CPU per step.

``--profile DIR`` runs each node process under cProfile and writes DIR/<node>.prof (and the
launcher's, DIR/launcher.prof): `python -m pstats DIR/aero.prof`.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import functools
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from flexwing_ros import msgs
from flexwing_ros.nodes.common import (
    ADXL_IMU, ADXL_RAW, AERO_LOADS, CLOCK, COUPLING_QOS, FBG, GUST_FIELD, GUST_SERVO, SDT_SHAPE, SDT_TIP,
    SENSOR_QOS, WING_STATE,
)
from flexwing_ros.nodes.tunnel import TunnelNode
from flexwing_ros.transport.api import Node
from flexwing_ros.transport.sync import ExactTimeSynchronizer

#: node name -> (trigger topics, published topics); two triggers are synchronised on their stamp
FLOOR = {
    "gust_generator": ((CLOCK,), (GUST_SERVO, GUST_FIELD)),
    "aero": ((WING_STATE, GUST_FIELD), (AERO_LOADS,)),
    "structure": ((AERO_LOADS,), (WING_STATE,)),
}
RIG = {
    "fbg_interrogator": ((WING_STATE,), (FBG,)),
    "sdt": ((FBG,), (SDT_SHAPE, SDT_TIP)),
    "adxl345": ((WING_STATE,), (ADXL_RAW, ADXL_IMU)),
}


def _stamp_ns(msg: Any) -> int:
    return msgs.time_to_ns(msg.clock if hasattr(msg, "clock") else msg.header.stamp)


def _cpu() -> float:
    t = os.times()
    return t.user + t.system


def _wakeups() -> tuple[int, int]:
    """Voluntary context switches (times a thread slept and was woken) of this process's main
    thread and of all its threads (Cyclone's receive threads included); Linux only, else 0."""
    main = total = 0
    try:
        for tid in os.listdir("/proc/self/task"):
            with open(f"/proc/self/task/{tid}/status") as f:
                n = next(int(line.split()[1]) for line in f if line.startswith("voluntary_ctxt_switches"))
            total += n
            main += n if int(tid) == os.getpid() else 0
    except (OSError, StopIteration, ValueError):
        pass
    return main, total


def _mark() -> tuple[float, int, int]:
    return (_cpu(), *_wakeups())


def _note_cpu(directory: str | None, name: str, since: tuple[float, int, int]) -> None:
    """Leave this process's CPU time (user + system, every thread) and wake-ups since start()
    in directory/<pid>-<name>.cpu (nodes composed in one process each leave the process's)."""
    if directory:
        now = _mark()
        Path(directory, f"{os.getpid()}-{name}.cpu").write_text(repr(tuple(b - a for a, b in zip(since, now))))


def per_process(directory: Path) -> dict[str, tuple]:
    """The .cpu files of a run, one entry per process: its nodes' names joined by "+" -> the
    largest figures its nodes noted (the first node started first, so it saw the most)."""
    procs: dict[str, dict[str, tuple]] = {}
    for f in sorted(directory.glob("*.cpu")):
        pid, name = f.stem.split("-", 1)
        procs.setdefault(pid, {})[name] = ast.literal_eval(f.read_text())
    return {"+".join(nodes): tuple(max(v) for v in zip(*nodes.values())) for nodes in procs.values()}


def with_containers(cfg: Any, choice: str) -> Any:
    """``cfg`` with ``run.dds.containers`` as ``--containers`` says: "config" keeps it, "none"
    runs every node alone."""
    import dataclasses

    if choice == "config":
        return cfg
    dds = dataclasses.replace(cfg.run.dds, containers=())
    return dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, dds=dds))


def _named(factory: Any, name: str) -> Any:
    factory.node_name = name  # composed as run.dds.containers says
    return factory


class Tunnel(TunnelNode):
    """The real tunnel node, noting its CPU time at the end."""

    def __init__(self, context: Any, cfg: Any, cpu_dir: str | None = None) -> None:
        super().__init__(context, cfg)
        self.cpu_dir, self.cpu0 = cpu_dir, (0.0, 0, 0)

    def start(self) -> None:
        self.cpu0 = _mark()
        super().start()

    def destroy_node(self) -> None:
        _note_cpu(self.cpu_dir, self.get_name(), self.cpu0)
        super().destroy_node()


class Echo(Node):
    """Republishes its template messages, restamped, when its triggers arrive (no physics).

    ``templates``: topic -> (typename, CDR bytes of a real message on that topic); ``types``: the
    typename of each trigger topic. The structure echo publishes step 0 at start and step n+1 on
    the loads of step n, as the real one does.
    """

    def __init__(self, context: Any, name: str, triggers: tuple[str, ...], outputs: tuple[str, ...],
                 templates: dict[str, tuple[str, bytes]], types: dict[str, str], dt: float,
                 profile: str | None = None, cpu_dir: str | None = None, ahead: bool = True,
                 steps: int = 0) -> None:
        super().__init__(name, context)
        self.dt = dt
        self.ahead = ahead and name == "gust_generator"
        self.steps, self.sent = steps, -1
        self.templates = {t: (typename, msgs.deserialize(data, typename)) for t, (typename, data) in templates.items()
                          if t in outputs}
        self.pubs = {t: self.create_publisher(self.templates[t][0], t, SENSOR_QOS if name in RIG else COUPLING_QOS)
                     for t in outputs}
        if len(triggers) == 2:
            self.sync = ExactTimeSynchronizer(self, [(types[t], t) for t in triggers], self.on_inputs,
                                              qos=COUPLING_QOS)
        else:
            self.create_subscription(types[triggers[0]], triggers[0], self.on_inputs, COUPLING_QOS)
        self.profile, self.cpu_dir, self.cpu0 = profile, cpu_dir, (0.0, 0, 0)
        self.profiler = None
        if profile:
            import cProfile

            self.profiler = cProfile.Profile(time.thread_time)  # CPU of this thread: a shared host inflates wall time
            self.profiler.enable()

    def start(self) -> None:
        self.cpu0 = _mark()
        if self.get_name() == "structure":
            self._publish(0, 0)

    def on_inputs(self, first: Any, *_: Any) -> None:
        step = int(getattr(first, "step", 0))
        if self.get_name() == "structure":
            self._publish(step + 1, round((step + 1) * self.dt * 1e9))
        elif self.ahead:
            ns = _stamp_ns(first)
            n = round(ns / round(self.dt * 1e9))
            if n > self.sent:
                self._publish(n, ns)
            if n + 1 < self.steps:
                self._publish(n + 1, round((n + 1) * self.dt * 1e9))
            self.sent = n + 1
        else:
            self._publish(step, _stamp_ns(first))

    def _publish(self, step: int, stamp_ns: int) -> None:
        # a new message each time (a shallow copy): a published message is never mutated, since
        # nodes composed in one process receive the object itself
        for topic, (_, msg) in self.templates.items():
            fields: dict[str, Any] = {"header": dataclasses.replace(msg.header, stamp=msgs.time_msg(stamp_ns * 1e-9))}
            if hasattr(msg, "step"):
                fields["step"] = step
            self.pubs[topic].publish(dataclasses.replace(msg, **fields))

    def destroy_node(self) -> None:
        _note_cpu(self.cpu_dir, self.get_name(), self.cpu0)
        if self.profiler is not None:
            self.profiler.disable()
            self.profiler.dump_stats(os.path.join(self.profile, f"{self.get_name()}.prof"))


def templates_of(cfg: Any, tmp: Path) -> tuple[dict[str, tuple[str, bytes]], dict[str, str]]:
    """One real message per topic (the second of each, past the start) from a short inproc run."""
    from flexwing_ros import bag as bagmod
    from flexwing_ros.tunnel_graph import run_tunnel

    run_tunnel(cfg, tmp / "templates", duration=4 * cfg.run.dt)
    seen: dict[str, int] = {}
    out: dict[str, tuple[str, bytes]] = {}
    types: dict[str, str] = {}
    for m in bagmod.read_messages(tmp / "templates"):
        types[m.topic] = m.typename
        seen[m.topic] = seen.get(m.topic, 0) + 1
        if seen[m.topic] <= 2:
            out[m.topic] = (m.typename, bytes(m.data))
    return out, types


def floor_factories(cfg: Any, templates: dict[str, tuple[str, bytes]], types: dict[str, str], rig: bool,
                    profile: str | None, cpu_dir: str | None = None, ahead: bool = True) -> list[Any]:
    nodes = dict(FLOOR, **(RIG if rig else {}))
    steps = int(round(cfg.run.duration / cfg.run.dt))
    return [_named(functools.partial(Tunnel, cfg=cfg, cpu_dir=cpu_dir), "tunnel")] + [
        _named(functools.partial(Echo, name=name, triggers=trig, outputs=outs, templates=templates, types=types,
                                 dt=cfg.run.dt, profile=profile, cpu_dir=cpu_dir, ahead=ahead, steps=steps), name)
        for name, (trig, outs) in nodes.items()]


def run_floor(cfg: Any, factories: list[Any], out: Path, profile: str | None = None,
              start_timeout: float | None = None) -> Any:
    """One recorded dds run of the floor graph (as run_tunnel records: every message to a bag)."""
    from flexwing_ros.assembly import dds_settings
    from flexwing_ros.bag import BagRecorder
    from flexwing_ros.transport.runner import run_graph
    from flexwing_ros.tunnel_graph import offered_qos

    bag = BagRecorder(out)
    counts: dict[str, int] = {}

    cpu_span = [0.0, 0.0]  # the launcher's CPU at its first and its latest recorded message

    def record(topic: str, typename: str, stamp_ns: int, data: bytes) -> None:
        cpu_span[1] = _cpu()
        if not counts:
            cpu_span[0] = cpu_span[1]
        if topic not in counts:
            bag.add_topic(topic, typename, offered_qos(topic))
            counts[topic] = 0
        bag.write(topic, typename, stamp_ns, data)
        counts[topic] += 1

    prof = None
    if profile:
        import cProfile

        prof = cProfile.Profile()
        prof.enable()
    try:
        settings = dds_settings(cfg)
        if start_timeout is not None:
            import dataclasses

            settings = dataclasses.replace(settings, start_timeout=start_timeout)
        result = run_graph(factories, "dds", recorder=record, until=cfg.run.duration, dds_settings=settings)
    finally:
        if prof is not None:
            prof.disable()
            prof.dump_stats(os.path.join(profile, "launcher.prof"))
        bag.close()
    steps = counts.get(WING_STATE, 1) - 1
    return result, steps, counts, cpu_span[1] - cpu_span[0]


#: node name -> (module, class, the callback that does its step's work), as bench_graph.py times them
CALLBACKS = {
    "tunnel": ("flexwing_ros.nodes.tunnel", "TunnelNode", "on_state"),
    "gust_generator": ("flexwing_ros.nodes.gust_generator", "GustGeneratorNode", "on_tick"),
    "aero": ("flexwing_ros.nodes.aero", "AeroNode", "on_pair"),
    "structure": ("flexwing_ros.nodes.structure", "StructureNode", "on_loads"),
    "fbg_interrogator": ("flexwing_ros.nodes.fbg_interrogator", "FbgInterrogatorNode", "on_state"),
    "adxl345": ("flexwing_ros.nodes.adxl345", "Adxl345Node", "on_state"),
    "sdt": ("flexwing_ros.nodes.sdt", "SdtNode", "on_scan"),
}


def timed_node(context: Any, cls: type, cfg: Any, cpu_dir: str) -> Any:
    """Build the real node ``cls`` in its dds process with its step callback timed (the class is
    patched in this process only: one node per process); its callback time, CPU and wake-ups
    since start() go to cpu_dir/<node>.cpu when the node is destroyed."""
    name = next((n for n, (_, c, _) in CALLBACKS.items() if c == cls.__name__), None)
    spent = [0.0]
    if name is not None:
        method = CALLBACKS[name][2]
        original = getattr(cls, method)

        def timed(self: Any, *args: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return original(self, *args)
            finally:
                spent[0] += time.perf_counter() - t0

        setattr(cls, method, functools.wraps(original)(timed))
    node = cls(context, cfg=cfg)
    start, destroy = node.start, node.destroy_node
    marks = [(0.0, 0, 0)]

    def started() -> None:
        marks[0] = _mark()
        start()

    def destroyed() -> None:
        now = _mark()
        Path(cpu_dir, f"{os.getpid()}-{node.get_name()}.cpu").write_text(
            repr((spent[0],) + tuple(b - a for a, b in zip(marks[0], now))))
        destroy()

    node.start, node.destroy_node = started, destroyed
    return node


def physics(cfg: Any, repeat: int, tmp: Path) -> None:
    """The real tunnel graph on dds: ms per step, and per node its step callback's time and its
    process's CPU per step (what the floor adds to is the transport)."""
    from flexwing_ros.tunnel_graph import _node_names, node_classes

    print(f"dds, the default tunnel graph (real nodes), {cfg.run.duration:g} s simulated at dt {cfg.run.dt:g} s, "
          f"{repeat} runs:")
    per_step = []
    for rep in range(repeat):
        cpu_dir = tmp / f"phys-{rep}"
        cpu_dir.mkdir()
        factories = [_named(functools.partial(timed_node, cls=cls, cfg=cfg, cpu_dir=str(cpu_dir)), name)
                     for cls, name in zip(node_classes(cfg), _node_names(cfg))]
        # the real nodes build their models before they say hello: minutes on a host loaded far
        # beyond its cores (the step figures start after the set-up)
        result, steps, counts, launcher_cpu = run_floor(cfg, factories, tmp / f"phys-bag-{rep}", start_timeout=600)
        steps = max(steps, 1)
        ms = 1e3 * result.wall_time / steps
        per_step.append(ms)
        callbacks = {f.stem.split("-", 1)[1]: ast.literal_eval(f.read_text())[0] for f in cpu_dir.glob("*.cpu")}
        procs = per_process(cpu_dir)
        print(f"  run {rep}: {steps} steps, {ms:.3f} ms/step, RTF {cfg.run.dt * 1e3 / ms:.2f}  "
              f"(load {os.getloadavg()[0]:.2f})")
        print(f"    {'node':18s} {'callback':>9s}  ms/step")
        for name, spent in sorted(callbacks.items(), key=lambda kv: -kv[1]):
            print(f"    {name:18s} {1e3 * spent / steps:9.3f}")
        print(f"    {'process':45s} {'CPU':>7s}  ms/step")
        for name, m in sorted(procs.items(), key=lambda kv: -kv[1][1]):
            print(f"    {name:45s} {1e3 * m[1] / steps:7.3f}")
        print(f"    {'launcher (bag)':45s} {1e3 * launcher_cpu / steps:7.3f}")
        total = sum(m[1] for m in procs.values()) + launcher_cpu
        print(f"    {'all processes':45s} {1e3 * total / steps:7.3f}")
    best, median = min(per_step), statistics.median(per_step)
    print(f"dds tunnel graph: best {best:.3f} ms/step (RTF {cfg.run.dt * 1e3 / best:.2f}), "
          f"median {median:.3f} ms/step (RTF {cfg.run.dt * 1e3 / median:.2f})")


def main() -> None:
    import dataclasses

    from flexwing_ros.config import load_config

    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default="config/meng2021.yaml")
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-rig", action="store_true", help="the coupled chain only (no FBG, SDT, ADXL345)")
    ap.add_argument("--profile", metavar="DIR", help="cProfile every node process into DIR/<node>.prof")
    ap.add_argument("--physics", action="store_true",
                    help="also the real tunnel graph: per node, its step callback and its process's CPU per step")
    ap.add_argument("--containers", choices=("config", "none"), default="config",
                    help="compose the nodes as the config's run.dds.containers says (default), or run each alone")
    ap.add_argument("--no-ahead", action="store_true",
                    help="the gust echo publishes step n on /clock t_n (the chain before the pipelined gust)")
    args = ap.parse_args()
    cfg = load_config(args.config)
    cfg = dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, duration=args.duration))
    cfg = with_containers(cfg, args.containers)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()}")
    tmp = Path(tempfile.mkdtemp())
    try:
        templates, types = templates_of(cfg, tmp)
        profile = None
        if args.profile:
            profile = str(Path(args.profile).resolve())
            os.makedirs(profile, exist_ok=True)
        label = ("coupled chain only" if args.no_rig else "coupled chain + rig") + (
            ", gust at t_n" if args.no_ahead else ", gust one step ahead") + (
            f", containers {[list(g) for g in cfg.run.dds.containers]}" if cfg.run.dds.containers else ", a process per node")
        print(f"dds floor ({label}, trivial callbacks), {args.duration:g} s simulated at dt {cfg.run.dt:g} s, "
              f"{args.repeat} runs:")
        per_step, cpu_per_step = [], []
        for rep in range(args.repeat):
            cpu_dir = tmp / f"cpu-{rep}"
            cpu_dir.mkdir()
            factories = floor_factories(cfg, templates, types, not args.no_rig, profile if rep == 0 else None,
                                        str(cpu_dir), ahead=not args.no_ahead)
            result, steps, counts, launcher_cpu = run_floor(cfg, factories, tmp / f"floor-{rep}",
                                                            profile if rep == 0 else None)
            steps = max(steps, 1)
            ms = 1e3 * result.wall_time / steps
            per_step.append(ms)
            # CPU per step of every process: the node processes from their start() to their end,
            # the launcher's (recording, every thread) from its first recorded message to its last
            marks = per_process(cpu_dir)
            cpu = {name: m[0] for name, m in marks.items()}
            cpu["launcher"] = launcher_cpu
            main_wakes = sum(m[1] for m in marks.values()) / steps
            all_wakes = sum(m[2] for m in marks.values()) / steps
            total = sum(cpu.values())
            cpu_per_step.append(1e3 * total / steps)
            print(f"  run {rep}: {steps} steps, {sum(counts.values())} messages recorded, {ms:.3f} ms/step, "
                  f"RTF {cfg.run.dt * 1e3 / ms:.2f}; CPU {1e3 * total / steps:.3f} ms/step ("
                  + ", ".join(f"{k} {1e3 * v / steps:.3f}" for k, v in sorted(cpu.items(), key=lambda kv: -kv[1]))
                  + f"); node processes woken {main_wakes:.1f} times/step (main threads), "
                  f"{all_wakes:.1f} (all threads)  (load {os.getloadavg()[0]:.2f})", flush=True)
        best, median = min(per_step), statistics.median(per_step)
        print(f"dds floor: best {best:.3f} ms/step (RTF {cfg.run.dt * 1e3 / best:.2f}), "
              f"median {median:.3f} ms/step (RTF {cfg.run.dt * 1e3 / median:.2f}); "
              f"CPU of all processes, median {statistics.median(cpu_per_step):.3f} ms/step")
        if args.physics:
            physics(cfg, args.repeat, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_dds  # noqa: E402 - the factories must pickle by module name, not as __main__

    bench_dds.main()
