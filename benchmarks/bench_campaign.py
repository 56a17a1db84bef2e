"""The campaign engine's speed (printed, never asserted).

    .venv/bin/python benchmarks/bench_campaign.py [--runs 16] [--duration 2] [--trivial 1000]

1. Speed-up from 1 to 2 workers on ``--runs`` independent short tunnel runs (``flexwing run`` of
   config/meng2021.yaml for ``--duration`` simulated seconds, a different seed each); each
   campaign's wall time counts from the cluster being up to the last result (so it includes each
   worker's first import of the package and load of its compiled kernels), and the cluster's
   start-up is printed apart.
2. The engine's overhead per case: ``--trivial`` cases of a runner that returns at once, on one
   worker (case expansion and validation, submission, the result files, the table).
3. The same 1000-case trivial campaign's scheduling time on 2 workers.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))

from flexwing_ros.campaign import engine  # noqa: E402
from flexwing_ros.campaign.engine import CampaignRun, run_on_cluster  # noqa: E402
from flexwing_ros.campaign.spec import expand, load_campaign  # noqa: E402
from flexwing_ros.commands.campaign_cmd import run_case  # noqa: E402


def campaign_file(tmp: Path, name: str, body: str) -> Path:
    path = tmp / f"{name}.yaml"
    path.write_text(f"name: {name}\nbase: {ROOT / 'config' / 'meng2021.yaml'}\n{body}")
    return path


def timed_campaign(path: Path, out: Path, runner, workers: int) -> tuple[float, float, dict]:
    """(cluster start-up s, cluster up to the last result s, summary)."""
    import contextlib

    marks: dict[str, float] = {}
    t0 = time.perf_counter()
    original = engine.dask_client

    @contextlib.contextmanager
    def timed_client(*args, **kwargs):  # note when the cluster is up, and when the last case is in
        with original(*args, **kwargs) as pair:
            marks["start"] = time.perf_counter()
            yield pair
            marks["end"] = time.perf_counter()

    engine.dask_client = timed_client
    try:
        summary = run_on_cluster(CampaignRun(load_campaign(path), out), runner, workers=workers)
    finally:
        engine.dask_client = original
    return marks["start"] - t0, marks["end"] - marks["start"], summary


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--trivial", type=int, default=1000)
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}, "
          f"python {platform.python_version()}")
    tmp = Path(tempfile.mkdtemp(prefix="bench-campaign-"))
    try:
        seeds = ", ".join(str(s) for s in range(1, args.runs + 1))
        runs = campaign_file(tmp, "runs", f"analysis: run\nargs: {{duration: {args.duration}}}\n"
                                          f"grid:\n  run.seed: [{seeds}]\noutputs: [steps]\n")
        walls = {}
        for workers in (1, 2):
            startup, wall, summary = timed_campaign(runs, tmp / f"runs{workers}", run_case, workers)
            walls[workers] = wall
            print(f"{args.runs} tunnel runs of {args.duration:g} s on {workers} worker{'s' if workers > 1 else ''}: "
                  f"{wall:6.2f} s ({wall / args.runs:.2f} s per case; cluster start-up {startup:.2f} s; "
                  f"{summary['ok']} ok)")
        print(f"speed-up 1 -> 2 workers: {walls[1] / walls[2]:.2f}x (target >= 1.8x on 2 cores)")

        ks = ", ".join(str(k) for k in range(args.trivial))
        trivial = campaign_file(tmp, "trivial", f"analysis: modal\ngrid:\n  args.k: [{ks}]\noutputs: [k]\n")
        from campaign_cases import trivial as runner

        t = time.perf_counter()
        n = len(expand(load_campaign(trivial)))
        expand_s = time.perf_counter() - t
        print(f"{n} cases expanded and validated in {expand_s:.2f} s ({1e3 * expand_s / n:.2f} ms per case)")
        for workers in (1, 2):
            startup, wall, summary = timed_campaign(trivial, tmp / f"trivial{workers}", runner, workers)
            print(f"{n} trivial cases on {workers} worker{'s' if workers > 1 else ''}: {wall:6.2f} s of scheduling and "
                  f"bookkeeping, {1e3 * wall / n:.2f} ms per case (target <= 50 ms); cluster start-up {startup:.2f} s")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
