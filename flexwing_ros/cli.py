"""The ``flexwing`` command line.

Each subcommand lives in a module of :mod:`flexwing_ros.commands` that exposes
``register(subparsers)``; :data:`COMMAND_MODULES` lists them explicitly (no import side effects).
Errors derived from :class:`~flexwing_ros.errors.FlexwingError` print one line to stderr and exit
with their ``exit_code`` (2 user error, 1 computation failed); nothing a user can cause prints a
traceback.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import signal
import sys
from collections.abc import Sequence

from flexwing_ros import __version__, stopping
from flexwing_ros.errors import FlexwingError

#: Modules that contribute subcommands, in the order they appear in ``flexwing --help``.
COMMAND_MODULES: tuple[str, ...] = (
    "flexwing_ros.commands.config_cmd",
    "flexwing_ros.commands.bag_cmd",
    "flexwing_ros.commands.run_cmd",
    "flexwing_ros.commands.analyze",
    "flexwing_ros.commands.campaign_cmd",
)


class _Parser(argparse.ArgumentParser):
    """argparse with the exit status 2 and a one-line message for usage errors."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """Build the full ``flexwing`` parser from :data:`COMMAND_MODULES`."""
    parser = _Parser(prog="flexwing", description="Virtual wind tunnel for very flexible wings.")
    parser.add_argument("--version", action="version", version=f"flexwing {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (128 + the signal's number after SIGINT or
    SIGTERM: 130, 143, as shells report a process those signals killed)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    # SIGINT and SIGTERM stop a run cleanly (bag closed, nodes stopped, summary printed), as they
    # stop a ROS 2 node; SIGTERM is what `timeout`, systemd and `docker stop` send.
    previous = stopping.install()
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        return int(args.func(args) or 0)
    except FlexwingError as exc:
        stopped = stopping.exit_status()
        if stopped is not None:  # the command stopped on the signal (the message says so): no error
            print(f"flexwing: {exc}", file=sys.stderr)
            return stopped
        print(f"flexwing: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt as exc:
        print(f"flexwing: interrupted ({getattr(exc, 'signame', 'SIGINT')})", file=sys.stderr)
        return stopping.exit_status() or 128 + signal.SIGINT
    except BrokenPipeError:
        return 0
    finally:
        stopping.restore(previous)  # in-process callers (tests, scripts) get their handlers back


if __name__ == "__main__":
    sys.exit(main())
