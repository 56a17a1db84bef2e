"""``flexwing config check CONFIG`` and ``flexwing config schema``."""

from __future__ import annotations

import argparse
import json
import sys

from flexwing_ros.config import dump_yaml, estimate_run, json_schema, load_config, run_bound_lines, schema_lines


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``config`` command group."""
    parser = sub.add_parser("config", help="validate configs, show the schema")
    group = parser.add_subparsers(dest="config_command", metavar="ACTION", parser_class=type(parser))
    group.required = True
    check = group.add_parser("check", help="validate a config, estimate its run and print it resolved (defaults filled in)")
    check.add_argument("config", metavar="CONFIG", help="YAML config file")
    check.add_argument("--quiet", "-q", action="store_true", help="only validate; print nothing on success")
    check.set_defaults(func=_check)
    schema = group.add_parser("schema", help="list every config key with its default, unit and limits")
    schema.add_argument("--format", choices=("text", "json"), default="text",
                        help="text (one line per key, defaults as YAML) or a JSON Schema (draft 2020-12) "
                             "that editors can validate configs with")
    schema.set_defaults(func=_schema)


def _check(args: argparse.Namespace) -> int:
    from flexwing_ros.errors import ConfigError

    try:
        cfg = load_config(args.config)
    except ConfigError as exc:
        errors = getattr(exc, "errors", None) or [str(exc)]
        for line in errors:  # every error found, one line each (the other commands stop at the first)
            print(f"flexwing: error: {line}", file=sys.stderr)
        if len(errors) > 1:
            print(f"flexwing: {len(errors)} errors in {args.config}", file=sys.stderr)
        return exc.exit_code
    if not args.quiet:
        print(f"# {args.config}: valid ({'structural-only' if cfg.structural_only else 'aeroelastic'} case)")
        print("\n".join(estimate_run(cfg).lines()))
        print(dump_yaml(cfg), end="")
    return 0


def _schema(args: argparse.Namespace) -> int:
    if args.format == "json":
        print(json.dumps(json_schema(), indent=2))
    else:
        print("\n".join(schema_lines()))
        print("\nbounds on the whole file and run:")
        print("\n".join(f"  {line}" for line in run_bound_lines()))
    return 0
