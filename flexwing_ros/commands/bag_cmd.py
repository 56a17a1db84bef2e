"""``flexwing bag info BAG [--verify]`` and ``flexwing bag reindex BAG``."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from flexwing_ros.outputs import write_json


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``bag`` command group."""
    parser = sub.add_parser("bag", help="inspect and repair rosbag2 (MCAP) bags")
    group = parser.add_subparsers(dest="bag_command", metavar="ACTION", parser_class=type(parser))
    group.required = True
    info = group.add_parser("info", help="topics, types, counts, duration and rates of a bag")
    info.add_argument("bag", metavar="BAG", type=Path, help="bag directory")
    info.add_argument("--json", metavar="FILE", type=Path, help="also write the summary as JSON")
    info.add_argument("--verify", action="store_true",
                      help="also check every chunk's CRC (exit 2 naming the topics and time range of a damaged one)")
    info.set_defaults(func=_info)
    fix = group.add_parser("reindex", help="rebuild metadata.yaml and a damaged MCAP summary after a crash")
    fix.add_argument("bag", metavar="BAG", type=Path, help="bag directory")
    fix.set_defaults(func=_reindex)


def _info(args: argparse.Namespace) -> int:
    from flexwing_ros.bag import bag_info, format_bag_info, verify_bag  # the bag reader loads when used

    info = bag_info(args.bag)
    data = dataclasses.asdict(info)
    if args.verify:
        check = verify_bag(args.bag)  # raises BagError (exit 2) on a damaged chunk
    print(format_bag_info(info))
    if args.verify:
        if check.unchecked_chunks:
            print(f"Integrity:    {check.unchecked_chunks} of {check.chunks} chunks carry no CRC (recorded without "
                  f"checksums) and cannot be verified; the others match")
        else:
            print(f"Integrity:    {check.chunks} chunks, {check.messages} messages: every CRC matches")
        data["verify"] = dataclasses.asdict(check)
    write_json(args.json, data)
    return 0


def _reindex(args: argparse.Namespace) -> int:
    from flexwing_ros.bag import reindex

    report = reindex(args.bag)
    what = "rewrote the MCAP with a fresh summary" if report.rewrote_mcap else "MCAP intact"
    print(
        f"reindexed {args.bag}: {report.messages} messages on {report.topics} topics "
        f"({'truncated recording' if report.truncated else 'complete recording'}; {what}); wrote metadata.yaml"
    )
    for lost in report.dropped_chunks:
        print(f"  left out the torn end of the recording: {lost}")
    return 0
