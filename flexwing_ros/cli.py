"""The ``flexwing`` command line.

Each subcommand lives in a module of :mod:`flexwing_ros.commands` that exposes
``register(subparsers)``; :data:`COMMAND_MODULES` lists them explicitly (no import side effects).
Errors derived from :class:`~flexwing_ros.errors.FlexwingError` print one line to stderr and exit
with their ``exit_code`` (2 user error, 1 computation failed); nothing a user can cause prints a
traceback.
"""

from __future__ import annotations

import logging
import signal
import sys
from collections.abc import Sequence

from flexwing_ros import stopping
from flexwing_ros.commands import COMMAND_MODULES, build_parser  # noqa: F401 (COMMAND_MODULES: re-exported)
from flexwing_ros.errors import FlexwingError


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
