"""Wall time of ``flexwing analyze flutter config/meng2021.yaml --speeds 14 30`` (target: <= 20 s on 2 cores).

Usage: ``python benchmarks/bench_flutter.py [CONFIG] [--speeds LO HI] [--workers N ...] [--duration S] [--no-warm] [--json FILE]``

Runs the CLI command in a subprocess, as a user would, once per ``--workers`` value (default: the
CLI's default, i.e. the available cores up to 2; give ``--workers 1 2`` to see the serial figure
beside it), after a short warm-up run that fills numba's kernel cache (a fresh clone compiles
every kernel once). Prints the whole command's wall time, the search's own wall time, the CPU time of the command and
its workers (steadier than the wall time on a shared machine; the parallel scan adds the probe it
ran ahead of the first unstable speed, then discarded), the probes
and the flutter speed found (the same for every ``--workers``: the scan's processes change when a
probe runs, not what it computes). Figures are printed, never asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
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


def flexwing(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "flexwing_ros.cli", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default="config/meng2021.yaml")
    ap.add_argument("--speeds", type=float, nargs=2, default=[14.0, 30.0])
    ap.add_argument("--workers", type=int, nargs="+", default=[None],
                    help="--workers values to time (default: the CLI's default)")
    ap.add_argument("--duration", type=float, default=None, help="s per probe (default: the CLI's, 3)")
    ap.add_argument("--no-warm", action="store_true", help="skip the warm-up run (time a cold kernel cache too)")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    print(f"analyze flutter {args.config} --speeds {args.speeds[0]:g} {args.speeds[1]:g}")
    print("  " + machine_line())
    if not args.no_warm:
        t0 = time.perf_counter()
        r = flexwing("analyze", "flutter", args.config, "--speeds", "14", "15", "--duration", "0.6", "--skip", "0.1",
                     "--scan-step", "0", "--max-probes", "0", "--workers", "1")
        print(f"  warm-up (numba cache): {time.perf_counter() - t0:.1f} s, exit {r.returncode}")
    results = []
    with tempfile.TemporaryDirectory(prefix="flexwing-bench-flutter-") as tmp:
        for w in args.workers:
            out = Path(tmp) / f"flutter-{w}.json"
            extra = ([] if w is None else ["--workers", str(w)]) + \
                ([] if args.duration is None else ["--duration", f"{args.duration:g}"])
            t0, c0 = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
            r = flexwing("analyze", "flutter", args.config, "--speeds", *(f"{v:g}" for v in args.speeds),
                         "--json", str(out), *extra)
            wall = time.perf_counter() - t0
            c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
            if r.returncode != 0:
                print(f"  workers {w}: failed (exit {r.returncode}): {r.stderr.strip()[-500:]}")
                return 1
            doc = json.loads(out.read_text())
            speeds = [p["speed"] for p in doc["probes"]]
            res = {"workers": doc.get("workers", w), "wall_s": wall, "cpu_s": cpu, "search_s": doc.get("search_wall_time"),
                   "probes": len(speeds), "flutter_speed": doc["flutter_speed"],
                   "flutter_frequency_hz": doc["flutter_frequency_hz"]}
            results.append(res)
            fs = "none" if doc["flutter_speed"] is None else f"{doc['flutter_speed']:.3f} m/s at {doc['flutter_frequency_hz']:.2f} Hz"
            print(f"  workers {res['workers']}: {wall:.1f} s wall for the command (search {res['search_s']:.1f} s; "
                  f"CPU of all its processes {cpu:.1f} s), "
                  f"{len(speeds)} probes ({', '.join(f'{v:.3f}' for v in speeds)}), flutter {fs}")
    print("  " + machine_line())
    if args.json is not None:
        args.json.write_text(json.dumps({"runs": results, "machine": machine_line()}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
