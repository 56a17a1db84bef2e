"""SIGINT and SIGTERM stop a command cleanly.

The command line installs :func:`install` for the duration of a command. The first SIGINT or
SIGTERM raises :class:`StopSignal` (a ``KeyboardInterrupt``) where the main thread is, so every
layer's clean-up runs: the graph stops its nodes, the bag is closed, the summary is printed. Later
ones are ignored while that clean-up runs (it is bounded: nodes are asked to stop, then killed).
Inside :data:`shield` (the recorder writing one message) the interrupt waits until the block
ends, so a message is never half-written into the bag.
"""

from __future__ import annotations

import logging
import signal
from typing import Any

_log = logging.getLogger(__name__)

#: The signals a command stops on.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopSignal(KeyboardInterrupt):
    """SIGINT or SIGTERM; ``signame`` names it in messages ("interrupted (SIGTERM)")."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        self.signame = signal.Signals(signum).name
        super().__init__(self.signame)


class _Shield:
    """A block the stop signal does not cut: its StopSignal is raised when the block ends."""

    def __init__(self) -> None:
        self.depth = 0
        self.pending: StopSignal | None = None

    def __enter__(self) -> None:
        self.depth += 1

    def __exit__(self, *exc: object) -> None:
        self.depth -= 1
        if not self.depth and self.pending is not None:
            pending, self.pending = self.pending, None
            raise pending


shield = _Shield()

#: The signals received since :func:`install` (the first decides the exit status: 128 + its number).
received: list[int] = []


def _on_signal(signum: int, frame: Any) -> None:
    received.append(signum)
    if len(received) > 1:
        _log.warning("%s ignored: still stopping after %s", signal.Signals(signum).name,
                     signal.Signals(received[0]).name)
        return
    if shield.depth:
        shield.pending = StopSignal(signum)
        return
    raise StopSignal(signum)


def install() -> dict[int, Any]:
    """Stop on SIGINT and SIGTERM from now on (also where a non-interactive shell started us with
    SIGINT ignored: `flexwing run &` then `kill -INT`, as ros2 bag record is stopped from
    scripts). Returns the previous handlers, for :func:`restore`."""
    received.clear()
    shield.pending = None
    return {sig: signal.signal(sig, _on_signal) for sig in STOP_SIGNALS}


def restore(previous: dict[int, Any]) -> None:
    for sig, handler in previous.items():
        signal.signal(sig, handler)


def exit_status() -> int | None:
    """128 + the number of the signal that stopped the command (130 SIGINT, 143 SIGTERM, as shells
    report a process those signals ended), or None."""
    return 128 + received[0] if received else None


__all__ = ["STOP_SIGNALS", "StopSignal", "exit_status", "install", "received", "restore", "shield"]
