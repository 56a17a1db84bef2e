"""Start-up before step 0 of ``flexwing run`` (target: later runs <= 0.5 s with every kernel cached).

Usage: ``python benchmarks/bench_startup.py [CONFIG] [--repeat N] [--json FILE]``

Runs ``flexwing run CONFIG --duration <10 steps>`` in fresh processes with numba's kernel cache in a
new directory (``NUMBA_CACHE_DIR``): the first run compiles every kernel (a fresh clone), the later
runs (best and median of ``--repeat``) load them from that cache. Two figures per run: the set-up
the run reports (``setup_time`` of ``--json``: from the graph's construction to its first step,
the initial static equilibrium included) and the whole command's wall time less the graph's
running time (the interpreter's start, the imports, the set-up and the bag's closing). Beside them,
the command's CPU time (user + system of the child): on a loaded machine the wall times stretch
with the load, the CPU time much less, so it is the figure to compare between runs there. Printed,
never asserted.

The runs write Python's bytecode cache as an installed or checked-out package does, even where
``PYTHONDONTWRITEBYTECODE`` is set (it would make every run compile the package's modules
again). Last, the floor of any run: a process that imports numpy and numba and calls one cached
kernel (numba's own start: its import, its CPU target's first use, which imports scipy.linalg,
and LLVM's); what a run costs beyond it is ours.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def machine_line() -> str:
    load = os.getloadavg()
    return (f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


def _env(cache: Path) -> dict[str, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_CACHE_DIR": str(cache)}
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # later runs load bytecode, as a user's do
    return env


_FLOOR = """
import resource
from flexwing_ros.core import _backend

@_backend.njit(cache=True)
def one(x):
    return x + 1.0

one(1.0)
r = resource.getrusage(resource.RUSAGE_SELF)
print(r.ru_utime + r.ru_stime)
"""


def floor_cpu(cache: Path, tmp: Path, repeat: int) -> float:
    """Best CPU time of a process that imports numba and calls one cached kernel."""
    script = tmp / "floor_kernel.py"  # a file, so that numba can cache the kernel
    script.write_text(_FLOOR)
    env = _env(cache)
    runs = [float(subprocess.run([sys.executable, str(script)], cwd=ROOT, env=env, capture_output=True, text=True,
                                 check=True).stdout.split()[-1]) for _ in range(repeat + 1)]
    return min(runs[1:])  # the first compiles it


def one_run(config: str, cache: Path, tmp: Path, k: int) -> dict:
    from flexwing_ros.config import load_config

    dt = load_config(config).run.dt
    out, js = tmp / f"bag-{k}", tmp / f"run-{k}.json"
    env = _env(cache)
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "flexwing_ros.cli", "run", config, "--duration", f"{10 * dt:.12g}",
                        "--out", str(out), "--json", str(js), "--quiet"], cwd=ROOT, env=env, capture_output=True,
                       text=True)
    total = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    if r.returncode != 0:
        raise RuntimeError(f"flexwing run failed: {r.stderr.strip()[-800:]}")
    doc = json.loads(js.read_text())
    return {"setup_s": doc["setup_time"], "outside_graph_s": total - doc["wall_time"], "command_s": total,
            "command_cpu_s": cpu}


def main() -> int:
    sys.path.insert(0, str(ROOT))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default="config/meng2021.yaml")
    ap.add_argument("--repeat", type=int, default=3, help="later runs (default 3)")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    print(f"start-up of `flexwing run {args.config}` (10 steps), numba cache in a fresh directory")
    print("  " + machine_line())
    with tempfile.TemporaryDirectory(prefix="flexwing-bench-startup-") as tmp:
        cache = Path(tmp) / "numba-cache"
        first = one_run(args.config, cache, Path(tmp), 0)
        later = [one_run(args.config, cache, Path(tmp), k + 1) for k in range(args.repeat)]
        floor = floor_cpu(cache, Path(tmp), args.repeat)
    print(f"  first run (kernels compiled): set-up {first['setup_s']:.2f} s, "
          f"command less the graph's run {first['outside_graph_s']:.2f} s, command CPU {first['command_cpu_s']:.2f} s")
    ls = [r["setup_s"] for r in later]
    lt = [r["outside_graph_s"] for r in later]
    lc = [r["command_cpu_s"] for r in later]
    print(f"  later runs (cached), best / median of {len(later)}: set-up {min(ls):.2f} / {statistics.median(ls):.2f} s, "
          f"command less the graph's run {min(lt):.2f} / {statistics.median(lt):.2f} s, "
          f"command CPU {min(lc):.2f} / {statistics.median(lc):.2f} s")
    print(f"  floor (numpy, numba and one cached kernel in a fresh process), best of {len(later)}: CPU {floor:.2f} s; "
          f"a later run's CPU above it: {min(lc) - floor:.2f} s")
    print("  " + machine_line())
    if args.json is not None:
        args.json.write_text(json.dumps({"first": first, "later": later, "later_setup_median_s": statistics.median(ls),
                                         "later_outside_graph_median_s": statistics.median(lt),
                                         "later_command_cpu_median_s": statistics.median(lc),
                                         "floor_cpu_s": floor,
                                         "machine": machine_line()}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
