"""Helpers shared by the CLI subcommands: output options, JSON writing, progress."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from flexwing_ros.errors import UsageError


def add_output_args(parser: argparse.ArgumentParser, *, plots: bool = True) -> None:
    """Add the standard ``--json FILE`` and (optionally) ``--plots DIR`` options."""
    parser.add_argument("--json", metavar="FILE", type=Path, help="write machine-readable results here")
    if plots:
        parser.add_argument("--plots", metavar="DIR", type=Path, help="write figures (PNG) into DIR")


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, Path):
        return str(value)
    return value


def write_json(path: Path | None, data: dict[str, Any]) -> None:
    """Write ``data`` as JSON (numpy values converted, non-finite floats as null)."""
    if path is None:
        return
    text = json.dumps(_jsonable(data), indent=2) + "\n"
    # Written beside the target and renamed over it, so a full disk never leaves half a file.
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_text(text)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise UsageError(f"cannot write JSON to {path}: {exc.strerror}") from None


def plots_dir(path: Path | None) -> Path | None:
    """Create the ``--plots`` directory if one was given."""
    if path is None:
        return None
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot create plot directory {path}: {exc.strerror}") from None
    return path


class Progress:
    """A single-line progress report on stderr (only when stderr is a terminal or forced)."""

    def __init__(self, label: str, total: float, *, stream: Any = None, force: bool = False) -> None:
        self.label = label
        self.total = total
        self.stream = stream or sys.stderr
        self.enabled = force or getattr(self.stream, "isatty", lambda: False)()
        self.start = time.perf_counter()
        self._last = 0.0

    def update(self, done: float, extra: str = "") -> None:
        """Report progress ``done`` of ``total`` (throttled to 10 updates per second)."""
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last < 0.1 and done < self.total:
            return
        self._last = now
        frac = min(1.0, done / self.total) if self.total else 1.0
        self.stream.write(f"\r{self.label}: {100 * frac:5.1f}%  {now - self.start:6.1f} s {extra}   ")
        self.stream.flush()

    def close(self) -> None:
        """End the progress line."""
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
