"""Real-time factor of the tunnel node graph, and where its time goes (printed, never asserted).

    .venv/bin/python benchmarks/bench_graph.py [--config config/meng2021.yaml] [--duration 1.0] [--dds]
        [--chunk-period S] [--threads 1,2] [--repeat N]
    .venv/bin/python benchmarks/bench_graph.py --busy 2 [--duration 1.0]
    .venv/bin/python benchmarks/bench_graph.py --paced 60   # run.realtime_factor 1 for 60 s simulated

``--busy N`` runs the graph beside N busy loops (a shared machine), each case in a fresh process:
the default ``run.blas_threads`` (1), one thread forced from the environment before numpy loads
(``OPENBLAS_NUM_THREADS=1``), and ``run.blas_threads: 2`` (OpenBLAS's own default on 2 cores),
and prints their ms/step and ratios to the forced case.

Runs the default tunnel test for a short simulated time on inproc (and optionally on dds), reports
the real-time factor of the running graph (set-up excluded), the wall time per coupled step, and,
on inproc on 1 and 2 executor threads (``--threads``; 2 runs the instruments on a worker), the
time each node spends in its callbacks per step, wall and CPU (thread clock) time (the rest is the executor, message
construction and serialization, and the bag writer), the per-message cost of serializing the run's
messages (flexwing_ros.msgs against rosbags) and of the bag writer, and the start-up before step
0 in a fresh process, twice: with an empty numba cache (NUMBA_CACHE_DIR a new directory: every
kernel compiled) and again with that cache warm. ``--paced S`` runs S simulated seconds at
``run.realtime_factor: 1`` and prints the pacer's overruns and worst lag.
"""

from __future__ import annotations

import time

T_START = time.perf_counter()  # the start-up figure counts from here (plus the interpreter's own start)

import argparse
import collections
import functools
import os
import platform
import shutil
import tempfile
from pathlib import Path
from typing import Any

from flexwing_ros.config import load_config
from flexwing_ros.tunnel_graph import run_tunnel

CALLBACKS = {
    "tunnel": ("flexwing_ros.nodes.tunnel", "TunnelNode", "on_state"),
    "gust_generator": ("flexwing_ros.nodes.gust_generator", "GustGeneratorNode", "on_clock"),
    "aero": ("flexwing_ros.nodes.aero", "AeroNode", "on_pair"),
    "structure": ("flexwing_ros.nodes.structure", "StructureNode", "on_loads"),
    "fbg_interrogator": ("flexwing_ros.nodes.fbg_interrogator", "FbgInterrogatorNode", "on_state"),
    "adxl345": ("flexwing_ros.nodes.adxl345", "Adxl345Node", "on_state"),
    "sdt": ("flexwing_ros.nodes.sdt", "SdtNode", "on_scan"),
    "viz": ("flexwing_ros.nodes.viz", "VizNode", ("on_state", "on_lattice", "on_shape")),
    # the aero node's /aero/lattice for the viewer, timed inside aero's on_pair too
    "aero_lattice": ("flexwing_ros.nodes.aero", "AeroNode", "_publish_lattice"),
}
#: callbacks timed inside another one of the table (left out of the sum)
NESTED = {"aero_lattice"}


#: the callbacks' CPU time (thread clock), filled by the wrappers of :func:`instrument` beside
#: their wall time: on a loaded machine the wall time counts the other jobs' turns, this does not
CPU_SPENT: dict[str, float] = collections.defaultdict(float)


def instrument() -> dict[str, float]:
    """Wrap each node's main callback with a timer (inproc only: same process): wall time in
    the dict returned, CPU time of the calling thread in :data:`CPU_SPENT`."""
    import importlib

    spent: dict[str, float] = collections.defaultdict(float)
    cpu = CPU_SPENT
    for name, (mod, cls, meths) in CALLBACKS.items():
        klass = getattr(importlib.import_module(mod), cls)
        for meth in (meths,) if isinstance(meths, str) else meths:
            original = getattr(klass, meth)

            def timed(self, *args, _orig=original, _name=name):
                t0, c0 = time.perf_counter(), time.thread_time()
                try:
                    return _orig(self, *args)
                finally:
                    cpu[_name] += time.thread_time() - c0
                    spent[_name] += time.perf_counter() - t0

            setattr(klass, meth, functools.wraps(original)(timed))
    return spent


#: the nodes the inproc executor runs on its worker with 2 threads (the graph's sinks)
WORKER_NODES = ("fbg_interrogator", "adxl345", "sdt", "viz")

def thread_clocks() -> dict[str, float]:
    """CPU time of the inproc executor's main thread (inside ``run``) and of its worker thread,
    s, summed over runs: a figure the machine's load barely changes, unlike the wall time."""
    from flexwing_ros.transport import inproc

    cpu = {"main": 0.0, "worker": 0.0}
    run, work = inproc.InprocGraph.run, inproc._Lane._work

    def timed_run(self, *args, **kwargs):
        t0 = time.thread_time()
        try:
            return run(self, *args, **kwargs)
        finally:
            cpu["main"] += time.thread_time() - t0

    def timed_work(self):
        t0 = time.thread_time()
        try:
            return work(self)
        finally:
            cpu["worker"] += time.thread_time() - t0

    inproc.InprocGraph.run, inproc._Lane._work = timed_run, timed_work
    return cpu


BUSY_CASES = {
    # name: (run.blas_threads, extra environment)
    "default": (None, {}),
    "forced-1": (None, {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}),
    "blas-2": (2, {}),
}


def _spin(deadline: float) -> None:
    """A busy loop (another user's job), bounded in time so it always ends by itself."""
    x = 0
    while time.monotonic() < deadline:
        x += 1


def _one_case(config: str, duration: float, threads: int | None) -> None:
    """Child mode: one warm run, one measured run; prints ms/step as JSON."""
    import dataclasses
    import json

    cfg = load_config(config)
    if threads is not None:
        cfg = dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, blas_threads=threads))
    tmp = Path(tempfile.mkdtemp())
    try:
        run_tunnel(cfg, tmp / "warm", duration=10 * cfg.run.dt)
        s = run_tunnel(cfg, tmp / "run", duration=duration)
        print(json.dumps({"ms_per_step": 1e3 * s.wall_time / s.steps, "rtf": s.realtime_factor,
                          "blas_threads": cfg.run.blas_threads}))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def busy(config: str, duration: float, loops: int) -> None:
    """The graph beside ``loops`` busy loops, once per case of :data:`BUSY_CASES`."""
    import json
    import multiprocessing
    import subprocess
    import sys

    deadline = time.monotonic() + 900.0  # the busy loops end by themselves even if we are killed
    spinners = [multiprocessing.Process(target=_spin, args=(deadline,), daemon=True) for _ in range(loops)]
    for p in spinners:
        p.start()
    results = {}
    try:
        for name, (threads, env) in BUSY_CASES.items():
            cmd = [sys.executable, __file__, "--config", config, "--duration", str(duration), "--case-threads",
                   str(threads or 0)]
            out = subprocess.run(cmd, env={**os.environ, **env}, capture_output=True, text=True, check=True,
                                 timeout=1800).stdout
            results[name] = json.loads(out.strip().splitlines()[-1])
            r = results[name]
            print(f"  {name:9s} {r['ms_per_step']:8.2f} ms/step  RTF {r['rtf']:.3f}  "
                  f"(run.blas_threads {r['blas_threads']}, environment {env or 'as is'})",
                  flush=True)
    finally:
        for p in spinners:
            p.terminate()
            p.join(5)
    forced = results["forced-1"]["ms_per_step"]
    print(f"\ndefault / forced-1: {results['default']['ms_per_step'] / forced:.2f}   "
          f"blas-2 / forced-1: {results['blas-2']['ms_per_step'] / forced:.2f}")


def bag_writer(src: Path, steps: int, dt: float, tmp: Path) -> None:
    """The bag recorder alone: the run's messages recorded again, per chunk period (wall time of
    the write calls, the chunk ends and their write calls; opening, the topics' set-up and the
    summary excluded)."""
    from flexwing_ros import bag as bagmod

    messages = [(m.topic, m.typename, m.timestamp_ns, m.data) for m in bagmod.read_messages(src)]
    print(f"\nbag writer ({len(messages)} messages of the inproc run, best of 3):")
    periods = [("one step", dt), ("default", bagmod.CHUNK_PERIOD), ("1 MiB only", 1e6)]
    for case, (label, period) in enumerate(periods):
        best = float("inf")
        for rep in range(3):
            rec = bagmod.BagRecorder(tmp / f"bag-{case}-{rep}", chunk_period=period)
            for topic, typename in dict((m[0], m[1]) for m in messages).items():
                rec.add_topic(topic, typename)  # once per topic: message definitions, QoS (not timed)
            t0 = time.perf_counter()
            for topic, typename, stamp, data in messages:
                rec.write(topic, typename, stamp, data)
            rec.flush()
            best = min(best, time.perf_counter() - t0)
            rec.close()
        size = rec.mcap_path.stat().st_size
        chunks = bagmod.verify_bag(rec.path).chunks
        print(f"  chunk period {period:g} s ({label:10s}) {1e6 * best / steps:7.1f} us/step "
              f"{1e6 * best / len(messages):5.1f} us/message "
              f"{chunks:5d} chunks  {size / 1e6:6.2f} MB")


def message_path(src: Path) -> None:
    """Per-message serialization of the run's messages: msgs.serialize (generated per type) and
    rosbags' serialize_cdr (the reference), best of 3 over all of them."""
    from flexwing_ros import bag as bagmod
    from flexwing_ros import msgs

    decoded = [(m.typename, msgs.deserialize(m.data, m.typename)) for m in bagmod.read_messages(src)]
    print(f"\nserializing the run's {len(decoded)} messages (per message, best of 3):")
    for label, fn in (("flexwing_ros.msgs.serialize", msgs.serialize), ("rosbags serialize_cdr", msgs.serialize_reference)):
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            for typename, msg in decoded:
                fn(msg, typename)
            best = min(best, time.perf_counter() - t0)
        print(f"  {label:28s} {1e6 * best / len(decoded):7.2f} us/message")


def _startup_child(config: str) -> None:
    """Child mode: seconds from process start (interpreter included) to step 0 on the graph."""
    import json

    from flexwing_ros import bag as bagmod

    first: list[float] = []
    write = bagmod.BagRecorder.write

    def spy(self, topic, *rest):  # the structure's step 0 reaching the bag
        if topic == "/wing/state" and not first:
            first.append(time.perf_counter())
        return write(self, topic, *rest)

    bagmod.BagRecorder.write = spy
    cfg = load_config(config)
    tmp = Path(tempfile.mkdtemp())
    try:
        s = run_tunnel(cfg, tmp / "run", duration=2 * cfg.run.dt)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(json.dumps({"to_step0": first[0] - T_START + _interpreter_start(), "setup": s.setup_time}))


def _interpreter_start() -> float:
    """s from the process start to this module's first line (the interpreter and site)."""
    try:
        with open(f"/proc/{os.getpid()}/stat") as fh:
            started = int(fh.read().rsplit(")", 1)[1].split()[19]) / os.sysconf("SC_CLK_TCK")
        with open("/proc/uptime") as fh:
            now = float(fh.read().split()[0])
        return max(0.0, (now - started) - (time.perf_counter() - T_START))
    except (OSError, ValueError, IndexError):
        return 0.0


def startup(config: str) -> None:
    """Start-up before step 0 in a fresh process: empty numba cache, then the same cache warm."""
    import json
    import subprocess
    import sys

    cache = Path(tempfile.mkdtemp(prefix="numba-cache-"))
    try:
        rows = []
        for label in ("first run (numba cache empty)", "later run (numba cache warm)"):
            out = subprocess.run([sys.executable, __file__, "--config", config, "--startup-child"],
                                 env={**os.environ, "NUMBA_CACHE_DIR": str(cache)}, capture_output=True,
                                 text=True, check=True, timeout=1800).stdout
            rows.append((label, json.loads(out.strip().splitlines()[-1])))
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    print("\nstart-up before step 0 (fresh process: interpreter, imports, config, set-up, the initial equilibrium):")
    for label, r in rows:
        print(f"  {label:32s} {r['to_step0']:6.2f} s   (run_tunnel set-up {r['setup']:.2f} s)")


def paced(config: str, duration: float) -> None:
    """``run.realtime_factor: 1`` for ``duration`` simulated seconds: the pacer's overruns and worst lag."""
    import dataclasses

    cfg = load_config(config)
    cfg = dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, realtime_factor=1.0))
    tmp = Path(tempfile.mkdtemp())
    try:
        run_tunnel(cfg, tmp / "warm", duration=10 * cfg.run.dt)
        s = run_tunnel(cfg, tmp / "paced", duration=duration)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"\npaced at 1x, {s.steps} steps ({s.sim_time:g} s simulated) in {s.wall_time:.2f} s wall: "
          f"{s.overruns} steps later than {1e3 * cfg.run.dt:g} ms, worst lag {1e3 * (s.worst_lag_s or 0.0):.3f} ms")


def dds_runs(cfg: Any, args: Any, tmp: Path, inproc: Any) -> None:
    """The tunnel test on dds in each process layout of --dds-containers, interleaved, best of
    --repeat each (wall time: the figure needs an idle machine; the load is printed)."""
    import dataclasses

    from flexwing_ros.tunnel_graph import run_tunnel

    layouts = {}
    for name in args.dds_containers:
        if name not in ("config", "none"):
            raise SystemExit(f"--dds-containers: expected config or none, got {name!r}")
        dds = cfg.run.dds if name == "config" else dataclasses.replace(cfg.run.dds, containers=())
        layouts[name] = dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, dds=dds))
    best: dict[str, Any] = {}
    for rep in range(max(1, args.repeat)):
        for name, layout in layouts.items():
            d = run_tunnel(layout, tmp / f"dds-{name}-{rep}", duration=args.duration, transport="dds")
            what = ([list(g) for g in layout.run.dds.containers] if layout.run.dds.containers
                    else "a process per node")
            print(f"\ndds ({name}: {what}): {d.steps} steps in {d.wall_time:.2f} s -> "
                  f"{1e3 * d.wall_time / d.steps:.2f} ms/step, real-time factor {d.realtime_factor:.3f} "
                  f"(set-up incl. process start {d.setup_time:.2f} s)  (load {os.getloadavg()[0]:.2f})", flush=True)
            if name not in best or d.wall_time / d.steps < best[name].wall_time / best[name].steps:
                best[name] = d
    for name, d in best.items():
        print(f"dds ({name}), best of {max(1, args.repeat)}: {1e3 * d.wall_time / d.steps:.2f} ms/step, "
              f"real-time factor {d.realtime_factor:.3f}; dds / inproc wall time per step: "
              f"{(d.wall_time / d.steps) / (inproc.wall_time / inproc.steps):.2f}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default="config/meng2021.yaml")
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--dds", action="store_true", help="also run on dds")
    ap.add_argument("--dds-containers", type=lambda v: v.split(","), default=["config"],
                    help="dds process layouts to measure, e.g. config,none: the config's run.dds.containers, "
                         "or a process per node (interleaved, --repeat runs each, best kept)")
    ap.add_argument("--threads", type=lambda v: [int(x) for x in v.split(",")], default=[1, 2],
                    help="inproc executor threads to measure, e.g. 1,2 (run.inproc_threads)")
    ap.add_argument("--repeat", type=int, default=1, help="interleaved runs per thread count (best kept)")
    ap.add_argument("--busy", type=int, metavar="N", help="run beside N busy loops, per BLAS-thread setting")
    ap.add_argument("--case-threads", type=int, help=argparse.SUPPRESS)  # child mode of --busy
    ap.add_argument("--startup-child", action="store_true", help=argparse.SUPPRESS)  # child mode of the start-up
    ap.add_argument("--paced", type=float, metavar="S", help="only: S simulated seconds at run.realtime_factor 1")
    ap.add_argument("--no-startup", action="store_true", help="skip the start-up figures (two fresh processes)")
    ap.add_argument("--chunk-period", type=float, metavar="S",
                    help="record with this bag chunk period (simulated s; default flexwing_ros.bag.CHUNK_PERIOD)")
    args = ap.parse_args()
    if args.chunk_period is not None:
        from flexwing_ros import bag as bagmod

        bagmod.CHUNK_PERIOD = args.chunk_period
    if args.case_threads is not None:
        _one_case(args.config, args.duration, args.case_threads or None)
        return
    if args.startup_child:
        _startup_child(args.config)
        return
    cfg = load_config(args.config)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()}, "
          f"load average {os.getloadavg()[0]:.2f}")
    if args.paced is not None:
        paced(args.config, args.paced)
        return
    if args.busy:
        print(f"config {cfg.name}, {args.duration:g} s simulated, beside {args.busy} busy loops:")
        busy(args.config, args.duration, args.busy)
        return
    print(f"config {cfg.name}: {cfg.wing.elements} elements, {cfg.aero.chordwise_panels} chordwise panels, "
          f"wake {cfg.aero.wake_length_chords:g} chords, dt {cfg.run.dt:g} s, {args.duration:g} s simulated")
    tmp = Path(tempfile.mkdtemp())
    try:
        run_tunnel(cfg, tmp / "warm", duration=10 * cfg.run.dt)  # numba compilation, caches
        spent = instrument()
        cpu = thread_clocks()
        runs = {}
        cpu_runs: dict[int, dict[str, float]] = {}
        for rep in range(args.repeat):  # interleaved, best of N per thread count
            for threads in args.threads:
                spent.clear()
                CPU_SPENT.clear()
                cpu.update(main=0.0, worker=0.0)
                name = f"inproc-{threads}-{rep}"
                r = run_tunnel(cfg, tmp / name, duration=args.duration, inproc_threads=threads)
                if threads not in runs or r.wall_time < runs[threads][0].wall_time:
                    runs[threads] = (r, dict(spent), name, dict(cpu))
                # the least CPU time of each callback over the repeats (per thread count)
                best = cpu_runs.setdefault(threads, {})
                for key, value in CPU_SPENT.items():
                    per_step = value / max(r.steps, 1)
                    best[key] = min(best.get(key, per_step), per_step)
        s, _, last, _ = runs[args.threads[-1]]
        for old in tmp.glob("inproc-*"):
            if old.name != last:
                shutil.rmtree(old, ignore_errors=True)
        for threads in args.threads:
            r = runs[threads][0]
            print(f"\ninproc, {threads} thread{'s' if threads > 1 else ''}: {r.steps} steps in {r.wall_time:.2f} s -> "
                  f"{1e3 * r.wall_time / r.steps:.2f} ms/step, real-time factor {r.realtime_factor:.3f} "
                  f"(set-up {r.setup_time:.2f} s; best of {args.repeat})")
        heads = "".join(f"  {t} thread{'s' if t > 1 else ' '}" for t in args.threads)
        print(f"\n  ms per step, callbacks {heads}")
        names = sorted(CALLBACKS, key=lambda n: -runs[args.threads[0]][1].get(n, 0.0))
        for name in names:
            cells = "".join(f"  {1e3 * runs[t][1].get(name, 0.0) / runs[t][0].steps:9.3f}" for t in args.threads)
            lane = "  (worker on 2 threads)" if name in WORKER_NODES else "  (inside aero)" if name in NESTED else ""
            print(f"  {name:22s}{cells}{lane}")
        cells = ""
        for t in args.threads:
            r, sp, _, _ = runs[t]
            main = sum(v for k, v in sp.items() if (t == 1 or k not in WORKER_NODES) and k not in NESTED)
            cells += f"  {1e3 * (r.wall_time - main) / r.steps:9.3f}"
        print(f"  {'main thread, the rest':22s}{cells}  (executor, bag writes, messages; on 2 threads also the"
              " wait for the worker)")
        print("  (the bag writer runs inside each publishing callback on 1 thread: see the next figures)")
        for t in args.threads:
            r, sp, _, _ = runs[t]
            view = sp.get("viz", 0.0) + sp.get("aero_lattice", 0.0)
            print(f"  the 3-D view on {t} thread{'s' if t > 1 else ''} (viz node + aero's lattice, viz.rate_hz "
                  f"{cfg.viz.rate_hz:g}): {1e3 * view / r.steps:.3f} ms/step, {100 * view / r.wall_time:.2f} % of the step")
        print("\n  CPU ms per step, callbacks (thread clock, least of the repeats)")
        for name in names:
            cells = "".join(f"  {1e3 * cpu_runs[t].get(name, 0.0):9.3f}" for t in args.threads)
            print(f"  {name:22s}{cells}")
        print("\n  CPU time per step (thread clocks; the machine's load changes these far less than the wall time):")
        for t in args.threads:
            r, _, _, c = runs[t]
            line = f"    {t} thread{'s' if t > 1 else ' '}: main {1e3 * c['main'] / r.steps:6.3f} ms"
            if t > 1:
                line += f", worker {1e3 * c['worker'] / r.steps:6.3f} ms (the main thread's is the step's floor)"
            print(line)
        tmp_inproc = tmp / last
        bag_writer(tmp_inproc, s.steps, cfg.run.dt, tmp)
        message_path(tmp_inproc)
        if not args.no_startup:
            startup(args.config)
        if args.dds:
            dds_runs(cfg, args, tmp, s)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
