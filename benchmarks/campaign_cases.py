"""Case runners for benchmarks/bench_campaign.py (the workers import them by name)."""

from __future__ import annotations

import time
from typing import Any


def trivial(task: Any) -> dict[str, Any]:
    return {"status": "ok", "error": None, "outputs": {"k": task.index}, "wall_time_s": 0.0, "worker": None}


_seen: list[int] = []


def measured(task: Any) -> dict[str, Any]:
    """``run_case``, and the CPU time the case took in the worker (its process time: the figure a
    loaded machine does not change much, unlike the wall time)."""
    c0, t0, h0 = time.process_time(), time.perf_counter(), time.thread_time()
    from flexwing_ros.commands.campaign_cmd import run_case  # the first case pays the import

    result = run_case(task)
    result["cpu_s"] = round(time.process_time() - c0, 4)
    result["first"] = not _seen
    _seen.append(1)
    result["case_wall_s"] = round(time.perf_counter() - t0, 4)
    result["thread_cpu_s"] = round(time.thread_time() - h0, 4)
    return result
