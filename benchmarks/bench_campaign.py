"""The campaign engine's speed (printed, never asserted).

    .venv/bin/python benchmarks/bench_campaign.py [--runs 16] [--duration 2] [--repeat 3] [--trivial 1000]

1. Speed-up from 1 to 2 workers on ``--runs`` independent short tunnel runs (``flexwing run`` of
   config/meng2021.yaml for ``--duration`` simulated seconds, a different seed each; no bags
   kept), best of ``--repeat`` interleaved runs; each campaign's wall time counts from the
   cluster being up (its workers warm: ``flexwing_ros.campaign.warm`` runs in each worker as it
   starts) to the last result, and the cluster's start-up (worker processes started and warmed,
   in parallel) is printed apart, with the speed-up of the two together. Beside it, the
   CPU time of each process (the campaign's own: client, scheduler, nannies; each worker) and of
   each case, and the speed-up those CPU times allow on an idle machine (wall times on a loaded
   machine say little: the other jobs take the cores).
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


def cpu_by_process() -> dict[int, tuple[str, float]]:
    """CPU time (user + system, s) of this process and of each process it started, with its role:
    the campaign's own process (client, scheduler and nannies: a LocalCluster's nannies are objects
    in it) and each worker process."""
    import psutil

    me = psutil.Process()
    found = {me.pid: ("campaign", sum(me.cpu_times()[:2]))}
    for child in me.children(recursive=True):
        try:
            cmd = " ".join(child.cmdline())
            role = "worker" if "multiprocessing" in cmd or "spawn" in cmd else child.name()
            found[child.pid] = (role, sum(child.cpu_times()[:2]))
        except psutil.Error:
            continue
    return found


def cpu_between(before: dict[int, tuple[str, float]], after: dict[int, tuple[str, float]]) -> dict[str, list[float]]:
    """The CPU each process used between two ``cpu_by_process`` samples, by role."""
    roles: dict[str, list[float]] = {}
    for pid, (role, cpu) in after.items():
        roles.setdefault(role, []).append(cpu - before.get(pid, (role, 0.0))[1])
    return roles


def timed_campaign(path: Path, out: Path, runner, workers: int) -> tuple[float, float, dict]:
    """(cluster start-up s, cluster up to the last result s, summary); the summary's ``cpu`` is the
    CPU time by process role over the same span."""
    import contextlib

    marks: dict[str, float] = {}
    cpu: dict[str, dict] = {}
    t0 = time.perf_counter()
    original = engine.dask_client

    @contextlib.contextmanager
    def timed_client(*args, **kwargs):  # note when the cluster is up, and when the last case is in
        with original(*args, **kwargs) as pair:
            marks["start"] = time.perf_counter()
            cpu["start"] = cpu_by_process()
            yield pair
            marks["end"] = time.perf_counter()
            cpu["end"] = cpu_by_process()

    engine.dask_client = timed_client
    try:
        summary = run_on_cluster(CampaignRun(load_campaign(path), out), runner, workers=workers)
    finally:
        engine.dask_client = original
    summary["cpu"] = cpu_between(cpu["start"], cpu["end"])
    return marks["start"] - t0, marks["end"] - marks["start"], summary


def cpu_line(summary: dict, out: Path) -> tuple[str, dict[str, float]]:
    """Where the CPU went over the campaign (each process, and the cases' own CPU in the workers),
    and the figures the CPU-bound speed-up is made of."""
    cpu = summary["cpu"]
    parts = [f"{role} {' + '.join(f'{c:.2f}' for c in sorted(cs, reverse=True) if c >= 0.005)}"
             for role, cs in sorted(cpu.items()) if max(cs) >= 0.005]
    results = list(engine.read_results(out).values())
    cases = sorted(r.get("cpu_s") or 0.0 for r in results)
    later = sorted(r.get("cpu_s") or 0.0 for r in results if not r.get("first")) or [0.0]
    first = [r.get("cpu_s") or 0.0 for r in results if r.get("first")]
    median = later[len(later) // 2]
    figures = {"busiest_worker": max(cpu.get("worker", [0.0])), "all": sum(sum(cs) for cs in cpu.values()),
               "case": median, "warm_up": sum(first) / max(1, len(first)) - median}
    return (f"CPU s: {'; '.join(parts)}; cases {sum(cases):.2f}: each worker's first "
            f"{' '.join(f'{c:.2f}' for c in first)}, the others median {median:.3f}"), figures


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--trivial", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3, help="runs of each worker count, interleaved; the best is kept")
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}, "
          f"python {platform.python_version()}")
    tmp = Path(tempfile.mkdtemp(prefix="bench-campaign-"))
    try:
        seeds = ", ".join(str(s) for s in range(1, args.runs + 1))
        runs = campaign_file(tmp, "runs", f"analysis: run\nargs: {{duration: {args.duration}}}\n"
                                          f"grid:\n  run.seed: [{seeds}]\noutputs: [steps]\n")
        from campaign_cases import measured

        walls: dict[int, list[float]] = {1: [], 2: []}
        totals: dict[int, list[float]] = {1: [], 2: []}
        cpus: dict[int, list[dict[str, float]]] = {1: [], 2: []}
        for rep in range(args.repeat):  # interleaved, so both see the same machine
            for workers in (1, 2):
                startup, wall, summary = timed_campaign(runs, tmp / f"runs{workers}-{rep}", measured, workers)
                walls[workers].append(wall)
                totals[workers].append(startup + wall)
                print(f"{args.runs} tunnel runs of {args.duration:g} s on {workers} worker{'s' if workers > 1 else ''}: "
                      f"{wall:6.2f} s ({wall / args.runs:.2f} s per case; cluster start-up {startup:.2f} s; "
                      f"{summary['ok']} ok; load {os.getloadavg()[0]:.2f})")
                line, figures = cpu_line(summary, tmp / f"runs{workers}-{rep}")
                cpus[workers].append(figures)
                print("  " + line)
        best = {k: min(v) for k, v in walls.items()}
        print(f"speed-up 1 -> 2 workers: {best[1] / best[2]:.2f}x (target >= 1.8x on 2 cores); "
              f"with the cluster's start-up: {min(totals[1]) / min(totals[2]):.2f}x "
              f"({min(totals[1]):.2f} s against {min(totals[2]):.2f} s)")
        # The same from CPU times, which a loaded machine changes far less than wall times: on an
        # idle machine the 1-worker campaign takes its worker's CPU time, and the 2-worker one at
        # least its busier worker's and half of all the CPU the campaign used.
        one = min(cpus[1], key=lambda f: f["busiest_worker"])
        two = min(cpus[2], key=lambda f: max(f["busiest_worker"], f["all"] / 2))
        bound = one["busiest_worker"] / max(two["busiest_worker"], two["all"] / 2)
        per = args.runs / 2
        print(f"CPU-bound speed-up (what these CPU times allow on an idle machine): {bound:.2f}x; "
              f"a case takes {one['case']:.3f} s CPU on "
              f"1 worker, {two['case']:.3f} s on 2, and each worker's first one {two['warm_up']:.2f} s more "
              f"(imports, compiled kernels loaded): that alone caps it at "
              f"{(one['warm_up'] + args.runs * one['case']) / (one['warm_up'] + per * one['case']):.2f}x")

        if not args.trivial:
            return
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
