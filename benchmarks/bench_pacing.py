"""A paced tunnel run: ``run.realtime_factor: 1`` for 60 s simulated, its overruns and worst lag.

Usage: ``python benchmarks/bench_pacing.py [CONFIG] [--duration 60] [--pacing spin|sleep] [--json FILE]``

Runs ``flexwing run`` on a copy of CONFIG with ``run.realtime_factor: 1`` (the graph paced to the
wall clock) and prints the ``overruns`` and ``worst_lag_s`` of its ``--json`` summary (target:
no step later than 2 ms on an idle machine), and how many of those overruns the tunnel's thread
being off the processor accounts for (``stall_overruns``, ``worst_stall_s``: preempted, or its
vCPU taken by the hypervisor). When the summary has no such keys (a revision
before the paced-run report), says so and prints the real-time factor alone. Printed, never asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent


def machine_line() -> str:
    load = os.getloadavg()
    return (f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


def steal_ms() -> float | None:
    """CPU time the hypervisor gave to others while this machine's vCPUs wanted it (the "steal"
    column of /proc/stat, all CPUs), ms since boot; None off Linux. A late step on a virtual
    machine is often this: the guest idle, its CPU taken away for a few to tens of ms."""
    try:
        fields = open("/proc/stat").readline().split()
        return int(fields[8]) * 1e3 / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


def unpaced_ms_per_step(cfg: Path, tmp: str, duration: float = 2.0) -> float | None:
    """ms of wall time per step of the same config unpaced (no bag): how fast this machine runs
    the graph right now (a virtual machine's host can change it by 2x within minutes)."""
    data = yaml.safe_load(cfg.read_text())
    data["run"]["realtime_factor"] = 0.0
    probe, js = Path(tmp) / "probe.yaml", Path(tmp) / "probe.json"
    probe.write_text(yaml.safe_dump(data, sort_keys=False))
    r = subprocess.run([sys.executable, "-m", "flexwing_ros.cli", "run", str(probe), "--duration", f"{duration:g}",
                        "--no-bag", "--json", str(js), "--quiet"], cwd=ROOT,
                       env={**os.environ, "PYTHONPATH": str(ROOT)}, capture_output=True, text=True)
    if r.returncode != 0 or not js.exists():
        return None
    doc = json.loads(js.read_text())
    return 1e3 * doc["wall_time"] / max(doc["steps"], 1)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default="config/meng2021.yaml")
    ap.add_argument("--duration", type=float, default=60.0, help="simulated s (default 60)")
    ap.add_argument("--pacing", choices=("spin", "sleep"), default=None, help="run.pacing (default: the config's)")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    data = yaml.safe_load((ROOT / args.config).read_text() if not Path(args.config).is_absolute()
                          else Path(args.config).read_text())
    data.setdefault("run", {})["realtime_factor"] = 1.0
    if args.pacing:
        data["run"]["pacing"] = args.pacing
    print(f"paced run of {args.config}: run.realtime_factor 1, run.pacing {data['run'].get('pacing', 'default')}, "
          f"{args.duration:g} s simulated")
    print("  " + machine_line())
    with tempfile.TemporaryDirectory(prefix="flexwing-bench-pacing-") as tmp:
        cfg, js = Path(tmp) / "paced.yaml", Path(tmp) / "run.json"
        cfg.write_text(yaml.safe_dump(data, sort_keys=False))
        before = unpaced_ms_per_step(cfg, tmp)
        t0, steal0 = time.perf_counter(), steal_ms()
        r = subprocess.run([sys.executable, "-m", "flexwing_ros.cli", "run", str(cfg), "--duration",
                            f"{args.duration:g}", "--out", str(Path(tmp) / "bag"), "--json", str(js), "--quiet"],
                           cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)}, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        steal1 = steal_ms()
        if r.returncode != 0 or not js.exists():
            print(f"  run failed (exit {r.returncode}): {r.stderr.strip()[-800:]}")
            return 1
        doc = json.loads(js.read_text())
        after = unpaced_ms_per_step(cfg, tmp)
    res = {"unpaced_ms_per_step_before": before, "unpaced_ms_per_step_after": after,"realtime_factor": doc.get("realtime_factor"), "steps": doc.get("steps"), "command_s": wall,
           "overruns": doc.get("overruns"), "worst_lag_s": doc.get("worst_lag_s"),
           "stall_overruns": doc.get("stall_overruns"), "worst_stall_s": doc.get("worst_stall_s"),
           "slow_steps": doc.get("slow_steps"), "worst_step_cpu_s": doc.get("worst_step_cpu_s"),
           "steal_ms": None if steal0 is None or steal1 is None else steal1 - steal0}
    print(f"  {doc['steps']} steps, {doc['sim_time']:.2f} s simulated in {doc['wall_time']:.2f} s wall "
          f"(real-time factor {doc['realtime_factor']:.3f})")
    if res["overruns"] is None or res["worst_lag_s"] is None:
        print("  this revision's `flexwing run --json` has no `overruns` / `worst_lag_s`: not reported")
    else:
        print(f"  overruns {res['overruns']}, worst lag {1e3 * res['worst_lag_s']:.2f} ms (target: no step later than 2 ms)")
        if res["stall_overruns"] is not None:
            print(f"  of them {res['stall_overruns']} from the tunnel's thread being off the processor; longest such "
                  f"stall in one step {1e3 * res['worst_stall_s']:.2f} ms; overruns with the thread running: "
                  f"{res['overruns'] - res['stall_overruns']}")
        if res["slow_steps"] is not None:
            print(f"  steps whose own computation took longer than 2 ms of CPU: {res['slow_steps']}; the longest "
                  f"{1e3 * res['worst_step_cpu_s']:.2f} ms (the same work every step: more CPU time for it is the "
                  "machine running slower)")
    if before is not None and after is not None:
        print(f"  the same graph unpaced, 2 s just before and just after: {before:.3f} and {after:.3f} ms per step "
              "(the machine's speed at the time)")
    if res["steal_ms"] is not None:
        print(f"  hypervisor steal during the run: {res['steal_ms']:.0f} ms of CPU, both vCPUs (/proc/stat; "
              "on a virtual machine a late step is often this)")
    print("  " + machine_line())
    if args.json is not None:
        args.json.write_text(json.dumps({**res, "machine": machine_line()}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
