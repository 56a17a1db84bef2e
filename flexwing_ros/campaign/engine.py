"""The campaign engine: the cases of a campaign run on a Dask cluster, results kept on disk.

By default it starts a ``distributed.LocalCluster`` on loopback: one worker process per core, one
thread per worker (each limits BLAS to one thread, as every solver process does); given a
scheduler address it submits to that cluster instead. Every case's result is written to
``DIR/cases/<id>/result.json`` as it arrives, so a killed campaign loses at most the cases that
were running, and ``--resume`` skips every case whose result is on disk. ``DIR/results.parquet``
(one row per case, in case order) and ``DIR/campaign.json`` (the summary) are rewritten as results
arrive and when the campaign ends, however it ends.

Faults: a case that raises is recorded as failed with its message (the case runner catches it);
a worker that dies under a case has the case retried once on another worker (the scheduler's
``allowed-failures``), then the case is failed. SIGINT/SIGTERM stop the campaign cleanly.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from flexwing_ros.campaign.spec import Campaign, Case, expand
from flexwing_ros.cluster import ALLOWED_WORKER_DEATHS, dask_client
from flexwing_ros.errors import UsageError

#: Result statuses.
OK, FAILED, INVALID = "ok", "failed", "invalid"
#: How often the results table and summary are rewritten while a campaign runs, s.
SAVE_PERIOD = 5.0


@dataclasses.dataclass(frozen=True)
class CaseTask:
    """What a worker needs to run one case (plain data: it travels to the worker by pickle)."""

    case_id: str
    index: int
    analysis: str
    config: dict[str, Any]
    args: dict[str, Any]
    outputs: tuple[str, ...]
    case_dir: str
    keep_bags: bool


#: runner(task) -> {"status": ok|failed, "error": str|None, "outputs": {...}, "wall_time_s": float}
Runner = Callable[[CaseTask], dict[str, Any]]


def _write_json(path: Path, doc: dict[str, Any]) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(doc, indent=1, default=str) + "\n")
    os.replace(tmp, path)


def read_results(out: Path) -> dict[str, dict[str, Any]]:
    """Every case result on disk under ``out``, by case id (unreadable ones are left out: rerun)."""
    found = {}
    for path in sorted((out / "cases").glob("*/result.json")):
        try:
            doc = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(doc, dict) and doc.get("case_id") == path.parent.name:
            found[doc["case_id"]] = doc
    return found


def _row(camp: Campaign, case: Case, result: dict[str, Any] | None) -> dict[str, Any]:
    row: dict[str, Any] = {"case_id": case.case_id, "index": case.index}
    for key in camp.swept:
        row[key] = case.values.get(key)
    outputs = (result or {}).get("outputs") or {}
    for key in camp.outputs:
        row[key] = outputs.get(key)
    status = (result or {}).get("status", "pending")
    row.update(status=status, error=(result or {}).get("error"),
               seed=(case.config or {}).get("run", {}).get("seed"),
               wall_time_s=(result or {}).get("wall_time_s"), worker=(result or {}).get("worker"))
    return row


def _cell(values: list[Any]) -> list[Any]:
    """One column's cells as one Arrow type: numbers stay numbers, anything mixed becomes text."""
    kinds = {type(v) for v in values if v is not None}
    if kinds <= {int, float} or kinds <= {bool} or kinds <= {str}:
        return [float(v) if v is not None and kinds == {int, float} else v for v in values]
    return [None if v is None else json.dumps(v) if not isinstance(v, str) else v for v in values]


def write_table(out: Path, camp: Campaign, cases: list[Case], results: dict[str, dict[str, Any]]) -> Path:
    """Write ``results.parquet``: one row per case, in case order."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows = [_row(camp, c, results.get(c.case_id)) for c in cases]
    columns = list(rows[0]) if rows else ["case_id"]
    table = pa.table({k: pa.array(_cell([r[k] for r in rows])) for k in columns})
    path = out / "results.parquet"
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)
    return path


def counts_of(cases: list[Case], results: dict[str, dict[str, Any]]) -> dict[str, int]:
    counts = {OK: 0, FAILED: 0, INVALID: 0, "pending": 0}
    for c in cases:
        counts[results.get(c.case_id, {}).get("status", "pending")] += 1
    return counts


@dataclasses.dataclass
class Progress:
    """What the campaign reports as it goes (done counts every finished case, failed included)."""

    total: int
    done: int = 0
    running: int = 0
    failed: int = 0
    elapsed_s: float = 0.0
    eta_s: float | None = None


class CampaignRun:
    """One run of a campaign into ``out`` (the cases, the results on disk, the summary)."""

    def __init__(self, camp: Campaign, out: Path, *, resume: bool = False, cases: list[Case] | None = None) -> None:
        """``cases``: ``expand(camp)`` when the caller has it already (expanding validates every case)."""
        self.camp = camp
        self.out = Path(out)
        self.cases = expand(camp) if cases is None else cases
        ids = [c.case_id for c in self.cases]
        if len(set(ids)) != len(ids):
            dup = next(i for i in ids if ids.count(i) > 1)
            same = [c.values for c in self.cases if c.case_id == dup]
            raise UsageError(f"{camp.source}: two cases resolve to the same config and options ({same[0]} and {same[1]})")
        on_disk = read_results(self.out) if self.out.exists() else {}
        if on_disk and not resume:
            raise UsageError(f"{self.out} holds the results of {len(on_disk)} cases: give --resume to continue "
                             f"the campaign, or another --out")
        self.results = {k: v for k, v in on_disk.items() if k in set(ids)}
        self.skipped = len(self.results)
        (self.out / "cases").mkdir(parents=True, exist_ok=True)
        self.started = time.time()
        self.info: dict[str, Any] = {}

    def todo(self) -> list[Case]:
        return [c for c in self.cases if c.case_id not in self.results]

    def task(self, case: Case) -> CaseTask:
        case_dir = self.out / "cases" / case.case_id
        case_dir.mkdir(parents=True, exist_ok=True)
        return CaseTask(case.case_id, case.index, self.camp.analysis, case.config or {}, case.args,
                        self.camp.outputs, str(case_dir), self.camp.keep_bags)

    def record(self, case: Case, result: dict[str, Any]) -> None:
        doc = {"case_id": case.case_id, "index": case.index, "values": case.values, **result}
        case_dir = self.out / "cases" / case.case_id
        case_dir.mkdir(parents=True, exist_ok=True)
        _write_json(case_dir / "result.json", doc)
        self.results[case.case_id] = doc

    def invalid(self, case: Case) -> None:
        self.record(case, {"status": INVALID, "error": case.error, "outputs": {}, "wall_time_s": None,
                           "worker": None})

    def save(self, state: str) -> dict[str, Any]:
        counts = counts_of(self.cases, self.results)
        write_table(self.out, self.camp, self.cases, self.results)
        summary = {
            "name": self.camp.name, "campaign_file": str(self.camp.source), "base": str(self.camp.base),
            "analysis": self.camp.analysis, "state": state, "cases": len(self.cases), **counts,
            "skipped_on_resume": self.skipped, "elapsed_s": round(time.time() - self.started, 3),
            "outputs": list(self.camp.outputs), "swept": self.camp.swept, **self.info,
            "pending_ids": [c.case_id for c in self.cases if c.case_id not in self.results],
            "failed_cases": [{"case_id": r["case_id"], "values": r.get("values"), "error": r.get("error")}
                             for r in sorted(self.results.values(), key=lambda r: r["index"])
                             if r.get("status") in (FAILED, INVALID)],
            "case_list": [{"case_id": c.case_id, "index": c.index, "values": c.values} for c in self.cases],
        }
        _write_json(self.out / "campaign.json", summary)
        return summary


def _killed_message(exc: BaseException) -> str:
    return (f"the worker running the case died {ALLOWED_WORKER_DEATHS + 1} times (killed, or out of memory): "
            f"{type(exc).__name__}")


def run_serial(run: CampaignRun, runner: Runner, on_progress: Callable[[Progress], None] | None = None) -> dict[str, Any]:
    """Run every pending case in this process, in case order (no Dask): the reference the
    cluster's results are held to."""
    return _drive(run, on_progress, lambda todo, done: [done(c, runner(run.task(c))) for c in todo])


def run_on_cluster(run: CampaignRun, runner: Runner, *, workers: int | None = None, scheduler: str | None = None,
                   on_progress: Callable[[Progress], None] | None = None,
                   on_dashboard: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run every pending case on Dask: an embedded LocalCluster, or the scheduler at ``scheduler``."""
    from distributed import as_completed

    def drive(todo: list[Case], done: Callable[[Case, dict[str, Any]], None]) -> None:
        with dask_client(workers, scheduler) as (client, info):
            run.info.update(info)
            if "dashboard" in info and on_dashboard is not None:
                on_dashboard(info["dashboard"])
            futures = {client.submit(runner, run.task(case), key=f"case-{case.case_id}", pure=False): case
                       for case in todo}
            try:
                for fut in as_completed(futures):
                    try:
                        result = fut.result()
                    except Exception as exc:  # KilledWorker, or a failure outside the runner's guard
                        name = type(exc).__name__
                        msg = (_killed_message(exc) if name == "KilledWorker" else
                               f"no worker could run it (every worker died or left): {name}" if name == "NoValidWorkerError"
                               else f"{name}: {exc}")
                        result = {"status": FAILED, "error": msg, "outputs": {}, "wall_time_s": None, "worker": None}
                    done(futures[fut], result)
            finally:
                for fut in futures:
                    fut.cancel()

    return _drive(run, on_progress, drive)


def _drive(run: CampaignRun, on_progress: Callable[[Progress], None] | None,
           drive: Callable[[list[Case], Callable[[Case, dict[str, Any]], None]], Any]) -> dict[str, Any]:
    for case in run.todo():
        if not case.valid:
            run.invalid(case)
    todo = run.todo()
    total, t0 = len(todo), time.perf_counter()
    prog = Progress(total=total)
    last_save = [time.perf_counter()]

    def done(case: Case, result: dict[str, Any]) -> None:
        run.record(case, result)
        prog.done += 1
        prog.failed += result.get("status") != OK
        prog.elapsed_s = time.perf_counter() - t0
        prog.eta_s = prog.elapsed_s / prog.done * (total - prog.done)
        prog.running = min(int(run.info.get("workers") or 1), total - prog.done)
        if on_progress is not None:
            on_progress(prog)
        if time.perf_counter() - last_save[0] > SAVE_PERIOD:
            run.save("running")
            last_save[0] = time.perf_counter()

    run.save("running")
    try:
        drive(todo, done)
    except BaseException:
        run.save("interrupted")
        raise
    return run.save("finished")
