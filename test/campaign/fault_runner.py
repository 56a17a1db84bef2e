"""Case runners for the engine's fault tests: they run in Dask worker processes (imported there by
name), so they live in a module of their own, not in a test function."""

from __future__ import annotations

import os
import signal
from pathlib import Path
from typing import Any


def dying_runner(task: Any) -> dict[str, Any]:
    """``args.die``: "never" returns, "once" kills its worker on the first attempt only (a marker in
    the case's directory remembers the attempt), "always" kills every worker that runs it."""
    die = task.args.get("die", "never")
    marker = Path(task.case_dir) / "attempted"
    if die == "always" or (die == "once" and not marker.exists()):
        marker.touch()
        os.kill(os.getpid(), signal.SIGKILL)
    attempts = 2 if marker.exists() else 1
    return {"status": "ok", "error": None, "outputs": {"attempts": attempts}, "wall_time_s": 0.0,
            "worker": str(os.getpid())}
