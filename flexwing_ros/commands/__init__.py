"""Subcommands of the ``flexwing`` CLI: each module exposes ``register(subparsers)``.

The parser is built here, in the commands' own layer, so a command can parse another's command
line (a campaign runs each case as its command would run).
"""

from __future__ import annotations

import argparse
import importlib

from flexwing_ros import __version__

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


