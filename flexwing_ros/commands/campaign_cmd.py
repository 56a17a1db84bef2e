"""``flexwing campaign FILE`` and ``flexwing campaign status DIR``: many cases on Dask."""

from __future__ import annotations

import argparse
import contextlib
import functools
import io
import json
import math
import os
import shutil
import socket
import sys
import time
from pathlib import Path
from typing import Any

from flexwing_ros.errors import ConfigError, FlexwingError, UsageError

STATUS = "status"


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``campaign``."""
    p = sub.add_parser("campaign", help="run a campaign of cases (grid, Latin hypercube, Monte Carlo) on Dask",
                       description="Run every case of CAMPAIGN.yaml on a Dask cluster (default: a LocalCluster "
                                   "with one worker per core), or `flexwing campaign status DIR` to count the "
                                   "cases done, failed and pending from the results on disk.")
    p.add_argument("target", metavar="CAMPAIGN.yaml | status", help="the campaign file, or `status`")
    p.add_argument("status_dir", metavar="DIR", nargs="?", type=Path, help="with `status`: the campaign's --out")
    p.add_argument("--out", type=Path, metavar="DIR", help="results directory (default campaigns/<name>)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes of the embedded LocalCluster (default: one per core); "
                        "0 = run the cases one by one in this process, without Dask")
    p.add_argument("--scheduler", metavar="ADDRESS", help="submit to this Dask scheduler (tcp://host:8786) instead")
    p.add_argument("--resume", action="store_true", help="skip every case whose result is already in DIR")
    p.add_argument("--json", type=Path, metavar="FILE", help="write the campaign summary here too")
    p.add_argument("--plots", type=Path, metavar="DIR", help="figures: each output against each swept input")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress lines")
    p.set_defaults(func=_campaign)


def _campaign(args: argparse.Namespace) -> int:
    if args.target == STATUS:
        if args.status_dir is None:
            raise UsageError("campaign status needs the campaign's results directory: flexwing campaign status DIR")
        return _status(args.status_dir)
    if args.status_dir is not None:
        raise UsageError(f"unexpected argument {args.status_dir} (did you mean --out {args.status_dir}?)")
    from flexwing_ros.campaign.engine import CampaignRun, run_on_cluster, run_serial
    from flexwing_ros.campaign.spec import expand, load_campaign
    from flexwing_ros.outputs import write_json

    if args.workers is not None and args.workers < 0:
        raise UsageError(f"--workers must be >= 0, got {args.workers}")
    if args.workers is not None and args.scheduler:
        raise UsageError("--workers sizes the embedded cluster; with --scheduler the cluster has its own workers")
    camp = load_campaign(args.target)
    cases = expand(camp)
    check_args(camp, cases)
    out = args.out or Path("campaigns") / camp.name
    run = CampaignRun(camp, out, resume=args.resume, cases=cases)
    say = (lambda *a: None) if args.quiet else (lambda text: print(text, file=sys.stderr, flush=True))
    n_invalid = sum(not c.valid for c in run.cases)
    say(f"campaign {camp.name}: {len(run.cases)} cases of `{camp.analysis}` ({n_invalid} invalid, "
        f"{run.skipped} done already) -> {out}")
    for case in run.cases:
        if not case.valid and case.case_id not in run.results:
            say(f"  case {case.index} {case.case_id}: {case.error}")
    reporter = _Reporter(say, len(run.todo()) - sum(not c.valid for c in run.todo()))
    try:
        if args.workers == 0:
            summary = run_serial(run, run_case, on_progress=reporter)
        else:
            summary = run_on_cluster(run, run_case, workers=args.workers, scheduler=args.scheduler,
                                     on_progress=reporter, on_dashboard=lambda link: say(f"  Dask dashboard: {link}"))
    except KeyboardInterrupt as exc:
        pending = len(run.todo())
        print(f"flexwing: campaign stopped ({getattr(exc, 'signame', 'SIGINT')}): {len(run.cases) - pending} cases "
              f"on disk, {pending} pending; `--resume` continues it", file=sys.stderr)
        raise
    write_json(args.json, summary)
    print(f"campaign {camp.name}: {summary['ok']} ok, {summary['failed']} failed, {summary['invalid']} invalid, "
          f"{summary['pending']} pending, {summary['elapsed_s']:.1f} s; results: {out / 'results.parquet'}")
    for bad in summary["failed_cases"][:10]:
        print(f"  {bad['case_id']} {bad['values']}: {bad['error']}")
    if args.plots is not None:
        from flexwing_ros.campaign.plots import plot_campaign

        for path in plot_campaign(args.plots, camp, out / "results.parquet"):
            print(f"  figure: {path}")
    return 1 if summary["failed"] else 0


class _Reporter:
    """Cases done / total, failed, elapsed and ETA on stderr (one line per case, at most one a second)."""

    def __init__(self, say: Any, total: int) -> None:
        self.say = say
        self.total = total
        self.last = 0.0

    def __call__(self, p: Any) -> None:
        now = time.perf_counter()
        if now - self.last < 1.0 and p.done < p.total:
            return
        self.last = now
        eta = "" if p.eta_s is None or p.done == p.total else f", ETA {_duration(p.eta_s)}"
        self.say(f"  {p.done}/{p.total} cases done, {p.running} running, {p.failed} failed, "
                 f"{_duration(p.elapsed_s)} elapsed{eta}")


def _duration(s: float) -> str:
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.1f} min"


def _status(out: Path) -> int:
    from flexwing_ros.campaign.engine import read_results

    summary_path = out / "campaign.json"
    try:
        summary = json.loads(summary_path.read_text())
    except FileNotFoundError:
        raise UsageError(f"{out} is not a campaign's results directory (no campaign.json)") from None
    except (OSError, ValueError) as exc:
        raise UsageError(f"cannot read {summary_path}: {exc}") from None
    results = read_results(out)
    ids = [c["case_id"] for c in summary.get("case_list", [])]
    counts = {"ok": 0, "failed": 0, "invalid": 0, "pending": 0}
    for cid in ids:
        counts[results.get(cid, {}).get("status", "pending")] += 1
    print(f"campaign {summary.get('name')} ({summary.get('analysis')}), {len(ids)} cases: {counts['ok']} done, "
          f"{counts['failed']} failed, {counts['invalid']} invalid, {counts['pending']} pending "
          f"(last state: {summary.get('state')})")
    return 0


def _argv(analysis: str, config: str, args: dict[str, Any]) -> list[str]:
    """The command line of one case: the analysis' own flags, from the campaign's ``args``."""
    from flexwing_ros.campaign.spec import ANALYSES

    argv = [*ANALYSES[analysis][:2]] if analysis != "compare" else ["run"]
    argv.append(config)
    for key, value in args.items():
        flag = "--" + key.replace("_", "-")
        if value is True:
            argv.append(flag)
        elif value is False or value is None:
            continue
        elif isinstance(value, list):
            argv += [flag, *map(str, value)]
        else:
            argv += [flag, str(value)]
    return argv


def _defaults(analysis: str, config: dict[str, Any], args: dict[str, Any]) -> dict[str, Any]:
    """The options an analysis requires that a case's config already says."""
    args = dict(args)
    if analysis == "gust":
        args.setdefault("speed", config["tunnel"]["speed"])
        gust = config.get("gust") or {}
        if "frequencies" not in args and gust.get("frequency_hz") is not None:
            args["frequencies"] = [gust["frequency_hz"]]
    if analysis == "static-aero":
        args.setdefault("speeds", [config["tunnel"]["speed"]])
    if analysis in ("flutter",):
        args.setdefault("workers", 1)  # one case, one process: the cluster is the parallelism
    return args


@functools.lru_cache(maxsize=1)
def _parser() -> argparse.ArgumentParser:
    """The command line's parser, built once per process (a worker parses every case it runs)."""
    from flexwing_ros.commands import build_parser

    return build_parser()


def _parse(argv: list[str]) -> argparse.Namespace:
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            return _parser().parse_args(argv)
    except SystemExit:
        lines = err.getvalue().strip().splitlines()
        message = lines[-1].split("error: ", 1)[-1] if lines else "bad options"
        raise UsageError(f"{message} (for `flexwing {' '.join(argv[:2] if argv[0] == 'analyze' else argv[:1])}`)") from None


def check_args(camp: Any, cases: list[Any]) -> None:
    """Parse the first valid case's command line now, so a bad option fails the file, not every case."""
    case = next((c for c in cases if c.valid), None)
    if case is not None:
        args = _defaults(camp.analysis, case.config, case.args)
        try:
            _parse(_argv(camp.analysis, "CONFIG.yaml", args))
        except UsageError as exc:
            raise ConfigError(f"{camp.source}: args: {exc}") from None


def _lookup(doc: Any, key: str) -> Any:
    """A JSON key of the analysis: a dotted path, or the one leaf of that name anywhere in it."""
    node = doc
    for part in key.split("."):
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        else:
            break
    else:
        return _scalar(node)
    found: list[Any] = []

    def walk(n: Any) -> None:
        if isinstance(n, dict):
            for k, v in n.items():
                if k == key:
                    found.append(v)
                else:
                    walk(v)
        elif isinstance(n, list):
            for v in n:
                walk(v)

    walk(doc)
    if len(found) != 1:
        raise KeyError(key if not found else f"{key} (found {len(found)} times: give its dotted path)")
    return _scalar(found[0])


def _scalar(v: Any) -> Any:
    if isinstance(v, list) and len(v) == 1 and not isinstance(v[0], (list, dict)):
        return v[0]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def run_case(task: Any) -> dict[str, Any]:
    """Run one case where this process is (a Dask worker, or the campaign's own process).

    Everything the case says goes to ``cases/<id>/log.txt``; its config and JSON stay beside it.
    A case that raises is a failed result with its message: the campaign goes on.
    """
    import yaml

    case_dir = Path(task.case_dir)
    case_dir.mkdir(parents=True, exist_ok=True)
    config_path = case_dir / "config.yaml"
    config_path.write_text(yaml.safe_dump(task.config, sort_keys=False))
    analysis_json = case_dir / "analysis.json"
    bag = case_dir / "bag"
    t0 = time.perf_counter()
    worker = f"{socket.gethostname()}:{os.getpid()}"
    status, error, outputs = "ok", None, {}
    with open(case_dir / "log.txt", "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        try:
            args = _defaults(task.analysis, task.config, task.args)
            if task.analysis in ("run", "compare"):
                shutil.rmtree(bag, ignore_errors=True)
                run_json = case_dir / "run.json"
                # a bag nobody keeps or reads is not written at all (a tenth of a short run's CPU)
                record = ["--out", str(bag)] if task.keep_bags or task.analysis == "compare" else ["--no-bag"]
                _call(_argv(task.analysis, str(config_path), args) + [*record, "--json", str(run_json), "--quiet"])
                if task.analysis == "compare":
                    _call(["compare", str(bag), "--json", str(analysis_json)])
                    doc = json.loads(analysis_json.read_text())
                    doc["run"] = json.loads(run_json.read_text())
                    analysis_json.write_text(json.dumps(doc, indent=1) + "\n")
                else:
                    os.replace(run_json, analysis_json)
            else:
                _call(_argv(task.analysis, str(config_path), args) + ["--json", str(analysis_json)])
            doc = json.loads(analysis_json.read_text())
            missing = []
            for key in task.outputs:
                try:
                    outputs[key] = _lookup(doc, key)
                except KeyError as exc:
                    outputs[key] = None
                    missing.append(str(exc.args[0]))
            if missing:
                error = "not in the analysis' JSON: " + ", ".join(missing)
        except FlexwingError as exc:
            status, error = "failed", str(exc)
        except Exception as exc:  # a defect, not the user's: recorded, and the campaign goes on
            status, error = "failed", f"{type(exc).__name__}: {exc}"
        finally:
            if not task.keep_bags:
                shutil.rmtree(bag, ignore_errors=True)
    return {"status": status, "error": error, "outputs": outputs, "wall_time_s": round(time.perf_counter() - t0, 4),
            "worker": worker}


def _call(argv: list[str]) -> None:
    args = _parse(argv)
    code = int(args.func(args) or 0)
    if code not in (0,):
        raise CaseFailed(f"`flexwing {' '.join(argv[:2])}` exited with status {code}")


class CaseFailed(FlexwingError):
    """A case's command ended with a non-zero status."""

    exit_code = 1
