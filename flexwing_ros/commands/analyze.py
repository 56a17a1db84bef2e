"""``flexwing analyze ...``: the analyses. Each analysis module registers itself here.

:data:`ANALYSIS_MODULES` lists the modules contributing ``analyze`` subcommands; each exposes
``register(analyze_subparsers)``.
"""

from __future__ import annotations

import argparse
import functools
import importlib
from collections.abc import Callable
from typing import Any

from flexwing_ros.blas import DEFAULT_BLAS_THREADS, limit_blas_threads
from flexwing_ros.config import load_config

#: Modules contributing ``flexwing analyze <name>`` subcommands (added as the issues land).
ANALYSIS_MODULES: tuple[str, ...] = (
    "flexwing_ros.commands.analyze_beam",
    "flexwing_ros.commands.analyze_aero",
    "flexwing_ros.commands.analyze_aeroelastic",
    "flexwing_ros.commands.analyze_linear_flutter",
    "flexwing_ros.commands.analyze_sdt_study",
)


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``analyze`` and its subcommands."""
    if not ANALYSIS_MODULES:
        return
    parser = sub.add_parser("analyze", help="run an analysis on a config")
    analyses = parser.add_subparsers(dest="analysis", metavar="ANALYSIS", parser_class=type(parser))
    analyses.required = True
    for name in ANALYSIS_MODULES:
        importlib.import_module(name).register(analyses)
    for analysis in analyses.choices.values():
        func = analysis.get_default("func")
        if func is not None:
            analysis.set_defaults(func=_with_blas_threads(func))


def _with_blas_threads(func: Callable[[argparse.Namespace], Any]) -> Callable[[argparse.Namespace], Any]:
    """Run an analysis with its config's ``run.blas_threads`` (default 1) BLAS threads.

    Every analysis is a solver process: small dense solves thrash with more threads than that on
    a shared machine (flexwing_ros/blas.py says why).
    """

    @functools.wraps(func)
    def run(args: argparse.Namespace) -> Any:
        threads = DEFAULT_BLAS_THREADS
        config = getattr(args, "config", None)
        if config is not None:
            threads = load_config(config).run.blas_threads  # a bad config fails here as it would later
        limit_blas_threads(threads)
        return func(args)

    return run
