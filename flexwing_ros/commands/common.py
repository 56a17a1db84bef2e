"""Helpers shared by the CLI subcommands: output options and progress (JSON and plot outputs:
:mod:`flexwing_ros.outputs`)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any


def add_output_args(parser: argparse.ArgumentParser, *, plots: bool = True) -> None:
    """Add the standard ``--json FILE`` and (optionally) ``--plots DIR`` options."""
    parser.add_argument("--json", metavar="FILE", type=Path, help="write machine-readable results here")
    if plots:
        parser.add_argument("--plots", metavar="DIR", type=Path, help="write figures (PNG) into DIR")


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
