"""The exception hierarchy of flexwing_ros.

Every error a user can cause or a computation can hit derives from :class:`FlexwingError`. The
command line maps :attr:`FlexwingError.exit_code` to its exit status: 2 for a user error (bad
config, bad bag, bad arguments), 1 for a computation that failed.
"""

from __future__ import annotations


class FlexwingError(Exception):
    """Base of all flexwing_ros errors."""

    exit_code = 1


class ConfigError(FlexwingError, ValueError):
    """A configuration is malformed or non-physical; the message names the key path."""

    exit_code = 2

    def __init__(self, message: str, path: str = "") -> None:
        self.path = path
        super().__init__(f"{path}: {message}" if path else message)


class UsageError(FlexwingError, ValueError):
    """A command-line argument is invalid (beyond what argparse itself checks)."""

    exit_code = 2


class BagError(FlexwingError):
    """A bag cannot be written, read or repaired."""

    exit_code = 2


class ConvergenceError(FlexwingError):
    """An iterative solver failed to converge.

    Attributes:
        step: time step (or load step) index at which it failed, or None.
        iterations: iterations performed before giving up.
        residual: the last residual norm.
    """

    exit_code = 1

    def __init__(
        self,
        message: str,
        *,
        step: int | None = None,
        iterations: int | None = None,
        residual: float | None = None,
    ) -> None:
        self.step = step
        self.iterations = iterations
        self.residual = residual
        details = []
        if step is not None:
            details.append(f"step {step}")
        if iterations is not None:
            details.append(f"{iterations} iterations")
        if residual is not None:
            details.append(f"residual {residual:.3e}")
        super().__init__(f"{message} ({', '.join(details)})" if details else message)


class TransportError(FlexwingError):
    """A transport failed: a node died, a topic timed out, the middleware refused."""

    exit_code = 1


class DomainInUseError(TransportError):
    """The DDS domain is taken (another graph runs on it, or another process publishes the
    graph's topics there): the run is refused before it publishes anything; choose another."""

    exit_code = 2


__all__ = [
    "BagError",
    "ConfigError",
    "ConvergenceError",
    "DomainInUseError",
    "FlexwingError",
    "TransportError",
    "UsageError",
]
