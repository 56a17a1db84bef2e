"""Speed of the rig's core objects per call, and of each instrument node's callback before and
after the compiled paths (printed, never asserted).

    .venv/bin/python benchmarks/bench_rig.py [--config config/meng2021.yaml] [--passes 7] [--core] [--graph 1]

Each core figure is the median of repeated timings; the ratio is against the coupled time step
(2 ms of simulated time, the paper's dt), i.e. the share of a real-time budget one call takes.

The node table feeds each instrument node the messages of a short recorded run (0.2 s of the
config) and times its callback: the core call and the building of its messages, publishing into a
graph with no subscriber and no bag (serialization and the bag writer are the transport's, timed
by bench_graph.py). "reference" is the node after ``use_reference()`` (the numpy paths and
``msgs.make``, what ran before), "compiled" the default; both in one run, same messages. Per
callback: the median over all calls of each pass, then the best pass (the machine is shared).

The graph table (``--graph S``, default 1) runs the graph for S simulated seconds with its bag and
gives each callback's thread CPU time per step inside it, split into its publishes (the
transport's serialization and bag writer) and the rest (what the node and its core cost).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from flexwing_ros.core.beam import BeamSections, StrainBeam
from flexwing_ros.core.rig.adxl345 import Adxl345, Adxl345Settings, specific_force
from flexwing_ros.core.rig.fbg import FbgInterrogator, FbgSettings
from flexwing_ros.core.rig.gust_generator import GustGenerator, GustSettings, discrete_vortex_gust, gust_coefficient
from flexwing_ros.core.rig.sdt import METHODS, SdtSettings, ShapeSensing

DT = 2e-3


def median_time(fn: Callable[[], object], repeat: int = 200) -> float:
    """Median wall time of fn() over `repeat` calls, s."""
    fn()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def row(name: str, seconds: float) -> None:
    print(f"{name:<52s} {1e6 * seconds:10.1f} us   {seconds / DT:7.4f} of a 2 ms step")


CALLBACKS = {
    # name: (module, class, callback, input topic)
    "fbg_interrogator": ("flexwing_ros.nodes.fbg_interrogator", "FbgInterrogatorNode", "on_state", "/wing/state"),
    "adxl345": ("flexwing_ros.nodes.adxl345", "Adxl345Node", "on_state", "/wing/state"),
    "sdt": ("flexwing_ros.nodes.sdt", "SdtNode", "on_scan", "/sensors/fbg"),
    "gust_generator": ("flexwing_ros.nodes.gust_generator", "GustGeneratorNode", "on_clock", "/clock"),
    "tunnel": ("flexwing_ros.nodes.tunnel", "TunnelNode", "on_state", "/wing/state"),
}


def recorded_inputs(config: str, duration: float) -> tuple[object, dict[str, list[object]]]:
    """The config and the decoded messages of a short recorded run of it, by topic."""
    import shutil
    import tempfile
    from pathlib import Path

    from flexwing_ros import msgs
    from flexwing_ros.bag import read_messages
    from flexwing_ros.config import load_config
    from flexwing_ros.tunnel_graph import run_tunnel

    cfg = load_config(config)
    tmp = Path(tempfile.mkdtemp())
    try:
        run_tunnel(cfg, tmp / "inputs", duration=duration)
        by_topic: dict[str, list[object]] = {}
        for m in read_messages(tmp / "inputs"):
            by_topic.setdefault(m.topic, []).append(msgs.deserialize(m.data, m.typename))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return cfg, by_topic


def callback_times(cfg: object, inputs: dict[str, list[object]], name: str, reference: bool, passes: int,
                   serialize: bool = False) -> tuple[float, float]:
    """(best-pass median wall time, best-pass mean CPU time of the thread) seconds per callback of
    one node over the recorded inputs (CPU time: what preemption by other jobs does not inflate)."""
    import importlib

    from flexwing_ros import msgs
    from flexwing_ros.transport.inproc import InprocContext, InprocGraph

    mod, cls, meth, topic = CALLBACKS[name]
    klass = getattr(importlib.import_module(mod), cls)
    seq = inputs[topic]
    medians, means = [], []
    for _ in range(passes + 1):  # the first pass warms up (kernel loading, caches)
        graph = InprocGraph()
        node = klass(InprocContext(graph, {}), cfg=cfg)
        if reference:
            node.use_reference()
        if serialize:  # the transport's share: every published message serialized
            for pub in [v for k, v in vars(node).items() if k.endswith("pub")]:
                pub._send = lambda msg, pub=pub: msgs.serialize(msg, pub.typename)
        graph.started = True
        f = getattr(node, meth)
        ts = []
        c0 = time.thread_time()
        for msg in seq:
            t0 = time.perf_counter()
            f(msg)
            ts.append(time.perf_counter() - t0)
            graph.queue.clear()
        medians.append(float(np.median(ts)))
        means.append((time.thread_time() - c0) / len(seq))
    return min(medians[1:]), min(means[1:])


def node_table(config: str, passes: int) -> None:
    import os

    cfg, inputs = recorded_inputs(config, 0.2)  # 100 steps; the gust starts at settle_time
    counts = {k: len(v) for k, v in inputs.items()}
    print(f"\nnode callbacks, {cfg.name}: {counts['/wing/state']} states, {counts['/sensors/fbg']} scans, "
          f"{counts['/clock']} clocks; load {os.getloadavg()[0]:.2f}")
    print(f"{'callback (core + messages)':<20s} {'reference':>22s} {'compiled':>22s} {'speed-up':>9s} "
          f"{'+ serialize':>12s}")
    print(f"{'':<20s} {'wall med / CPU mean ms':>22s} {'wall med / CPU mean ms':>22s}")
    for name in CALLBACKS:
        rm, ra = callback_times(cfg, inputs, name, True, passes)
        cm, ca = callback_times(cfg, inputs, name, False, passes)
        sm, _ = callback_times(cfg, inputs, name, False, passes, serialize=True)
        print(f"{name:<20s} {1e3 * rm:10.4f} / {1e3 * ra:8.4f}  {1e3 * cm:10.4f} / {1e3 * ca:8.4f}  {rm / cm:8.1f}x "
              f"{1e3 * sm:11.4f}")
    print("(+ serialize: the compiled callback with its messages serialized to CDR, as the transport does)")


def graph_table(config: str, duration: float, reps: int) -> None:
    """Each instrument callback's thread CPU time per step inside the running graph (the default
    paths, bag recorded), split into its publishes (serialization and the bag writer, the
    transport's) and the rest (core and message building): CPU time, so that other jobs on a
    shared machine inflate it only through the caches; best of ``reps`` runs."""
    import collections
    import importlib
    import os
    import shutil
    import tempfile
    from pathlib import Path

    from flexwing_ros.config import load_config
    from flexwing_ros.transport import api
    from flexwing_ros.tunnel_graph import run_tunnel

    spent: dict[str, float] = collections.defaultdict(float)
    pub: dict[str, float] = collections.defaultdict(float)
    originals = []
    for name, (mod, cls, meth, _) in CALLBACKS.items():
        klass = getattr(importlib.import_module(mod), cls)
        orig = getattr(klass, meth)
        originals.append((klass, meth, orig))

        def timed(self, *args, _orig=orig, _name=name):  # noqa: ANN001, ANN002, ANN202
            c0 = time.thread_time()
            try:
                return _orig(self, *args)
            finally:
                spent[_name] += time.thread_time() - c0

        setattr(klass, meth, timed)
    publish = api.Publisher.publish

    def timed_publish(self, msg):  # noqa: ANN001, ANN202
        c0 = time.thread_time()
        try:
            return publish(self, msg)
        finally:
            pub[self.node.get_name()] += time.thread_time() - c0

    api.Publisher.publish = timed_publish
    cfg = load_config(config)
    tmp = Path(tempfile.mkdtemp())
    best: dict[str, tuple[float, float]] = {}
    try:
        run_tunnel(cfg, tmp / "warm", duration=0.1)
        for rep in range(reps):
            spent.clear()
            pub.clear()
            s = run_tunnel(cfg, tmp / f"run{rep}", duration=duration)
            for name in CALLBACKS:
                v = (spent[name] / s.steps, pub[name] / s.steps)
                if name not in best or v[0] < best[name][0]:
                    best[name] = v
    finally:
        api.Publisher.publish = publish
        for klass, meth, orig in originals:
            setattr(klass, meth, orig)
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"\nin the graph, {cfg.name}, {duration:g} s simulated, best of {reps}; load {os.getloadavg()[0]:.2f}")
    print(f"{'callback':<20s} {'CPU ms/step':>12s} {'publishes':>10s} {'the rest':>9s}")
    for name, (total, p) in best.items():
        print(f"{name:<20s} {1e3 * total:12.4f} {1e3 * p:10.4f} {1e3 * (total - p):9.4f}")


def main() -> None:
    import argparse
    import platform

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="config/meng2021.yaml")
    ap.add_argument("--passes", type=int, default=7)
    ap.add_argument("--core", action="store_true", help="also time the core objects alone")
    ap.add_argument("--graph", type=float, default=1.0, metavar="S",
                    help="simulated seconds of the in-graph CPU table (0: skip it)")
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {__import__('os').cpu_count()} cores, python {platform.python_version()}")
    node_table(args.config, args.passes)
    if args.graph > 0:
        graph_table(args.config, args.graph, 3)
    if args.core:
        core()


def core() -> None:
    print()
    span, n = 0.9, 16
    edges = np.linspace(0.0, span, n + 1)
    strains = np.zeros((n, 6))
    strains[:, 4] = -0.5 * (span - 0.5 * (edges[1:] + edges[:-1]))
    fbg = FbgInterrogator(FbgSettings(strain_field="element"), span)
    st = fbg.initial_state()
    row("FBG surface strains + scan (16 elements, 5 gratings)", median_time(lambda: fbg.step(st, 0.0, strains, edges)))
    fbg_lin = FbgInterrogator(FbgSettings(strain_field="linear"), span)
    row("FBG, strain_field=linear", median_time(lambda: fbg_lin.step(st, 0.0, strains, edges)))

    adxl = Adxl345(Adxl345Settings())
    ast = adxl.initial_state()
    g = np.array([9.81, 0.0, 0.0])
    row("ADXL345 specific_force", median_time(lambda: specific_force(np.zeros(3), np.eye(3), np.ones(3), np.ones(3), np.ones(3), np.full(3, 0.01), g)))
    row("ADXL345 step (filter + sample)", median_time(lambda: adxl.step(ast, 0.0, np.ones(3))))
    beam = StrainBeam(BeamSections.uniform(span, n, EA=None, GA2=None, GA3=None, GJ=1.0, EI2=2.0, EI3=3.0, mass=0.5))
    q = np.full(beam.n_dof, 0.01)
    s_sensor = np.array([0.6])
    row("StrainBeam.kinematics_at 2/3 span (16 elements)", median_time(lambda: beam.kinematics_at(q, q, q, s_sensor)))

    lay = fbg.layout
    eps = fbg.surface_strains(strains, edges)
    for m in METHODS:
        sdt = ShapeSensing(SdtSettings(method=m, output_stations=20), span, lay.stations, lay.y_face, lay.z_face)
        row(f"SDT reconstruct, {m} (5 gratings, 20 outputs)", median_time(lambda sdt=sdt: sdt.reconstruct(eps)))
    lay2 = FbgInterrogator(FbgSettings(strain_field="element", faces=("flap+", "edge+"), channels=2), span).layout
    sdt3 = ShapeSensing(SdtSettings(output_stations=20), span, lay2.stations, lay2.y_face, lay2.z_face)
    eps3 = lay2.z_face * -0.3 - lay2.y_face * 0.01
    row("SDT reconstruct, curvature, flap + edge (3-D)", median_time(lambda: sdt3.reconstruct(eps3), 50))

    gen = GustGenerator(GustSettings(), 14.0)
    gst = gen.initial_state()
    gen.transfer()
    state = [gst]

    def gust_step() -> None:
        state[0], _ = gen.step(state[0], state[0].t + DT)

    row("gust generator step (servo 15 Hz, 2 ms)", median_time(gust_step))
    t0 = time.perf_counter()
    discrete_vortex_gust(14.0, 2.0)
    t_dvm = time.perf_counter() - t0
    t0 = time.perf_counter()
    gust_coefficient.__wrapped__(14.0, 2.0)
    t_th = time.perf_counter() - t0
    print(f"A_g, vortex simulation (once per speed and frequency): {t_dvm:.3f} s; closed form: {1e3 * t_th:.1f} ms; ratio {t_dvm / t_th:.0f}")


if __name__ == "__main__":
    main()
