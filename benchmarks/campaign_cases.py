"""A case runner that does nothing, for benchmarks/bench_campaign.py (the workers import it by name)."""

from __future__ import annotations

from typing import Any


def trivial(task: Any) -> dict[str, Any]:
    return {"status": "ok", "error": None, "outputs": {"k": task.index}, "wall_time_s": 0.0, "worker": None}
