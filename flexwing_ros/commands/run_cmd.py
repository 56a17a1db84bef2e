"""``flexwing run``, ``flexwing replay`` and ``flexwing compare``: the tunnel test and its bags."""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from flexwing_ros.commands.common import add_output_args
from flexwing_ros.outputs import plots_dir, write_json
from flexwing_ros.config import load_config
from flexwing_ros.errors import FlexwingError, UsageError
from flexwing_ros.names import TRANSPORTS
from flexwing_ros.transport.live import DEFAULT_HOST, DEFAULT_PORT

if TYPE_CHECKING:
    from flexwing_ros.tunnel_graph import RunSummary



def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``run``, ``replay`` and ``compare``."""
    run = sub.add_parser("run", help="run the tunnel test of a config as a node graph and record a bag")
    run.add_argument("config", metavar="CONFIG", help="YAML config file")
    run.add_argument("--transport", choices=TRANSPORTS, help="override run.transport")
    run.add_argument("--duration", type=float, metavar="S", help="override run.duration (simulated seconds)")
    run.add_argument("--out", type=Path, metavar="DIR", help="bag directory (default bags/<name>-<time>)")
    run.add_argument("--json", type=Path, metavar="FILE", help="write the run summary as JSON")
    run.add_argument("--no-bag", action="store_true",
                     help="record no bag: only the summary (--json), e.g. for a campaign that keeps no bags")
    run.add_argument("--quiet", "-q", action="store_true", help="no progress line")
    run.add_argument("--live", nargs="?", type=int, const=DEFAULT_PORT, metavar="PORT",
                     help=f"serve every topic live to Foxglove (WebSocket) while the run goes, on PORT "
                          f"(default {DEFAULT_PORT}); pair with run.realtime_factor: 1 for tunnel pace")
    run.add_argument("--live-host", default=DEFAULT_HOST, metavar="HOST",
                     help=f"address the live view binds (default {DEFAULT_HOST}, this machine only; "
                          "another address exposes the run, unauthenticated, to that network)")
    run.set_defaults(func=_run)
    register_compare(sub)
    register_replay(sub)


def _default_out(name: str) -> Path:
    return Path("bags") / f"{name}-{time.strftime('%Y%m%d-%H%M%S')}"


class _ProgressLine:
    """sim time, wall time and real-time factor on one refreshed stderr line."""

    def __init__(self, duration: float, enabled: bool) -> None:
        self.duration = duration
        self.enabled = enabled and sys.stderr.isatty()
        self.plain = enabled and not self.enabled
        self._last_plain = -1.0

    def __call__(self, sim: float, wall: float) -> None:
        rtf = sim / wall if wall > 0 else 0.0
        text = f"sim {sim:7.3f} / {self.duration:.3f} s   wall {wall:7.2f} s   real-time factor {rtf:5.2f}"
        if self.enabled:
            sys.stderr.write("\r" + text)
            sys.stderr.flush()
        elif self.plain and wall - self._last_plain >= 5.0:  # a log line every 5 s when not a terminal
            self._last_plain = wall
            print(text, file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


def _check_out(out: Path, what: str) -> None:
    """A bag directory that cannot be created is a one-line user error before anything runs (a
    name too long, a path through a file); one that exists is refused by the bag itself."""
    import errno
    import os

    try:
        os.lstat(out)
    except FileNotFoundError:
        return
    except OSError as exc:
        hint = {errno.ENAMETOOLONG: "the name is too long",
                errno.ENOTDIR: "a part of the path is a file, not a directory"}
        raise UsageError(f"{what} {out}: {hint.get(exc.errno or 0, exc.strerror or str(exc))}") from None


def _stopped_line(partial: RunSummary, exc: FlexwingError, out: Path | None) -> str:
    """The summary of a run that did not finish: how far it went and what the bag holds."""
    head = f"stopped after {partial.steps} steps ({partial.sim_time:.3f} s)"
    if out is None:
        return f"{head} (no bag recorded: --no-bag)"
    if partial.bag is None:
        return f"{head}; nothing was recorded, so no bag is left at {out}"
    written = getattr(exc, "messages_written", None)
    if written is None:
        return f"{head}; the bag {partial.bag} is closed and holds {partial.messages} messages"
    # the bag writer failed (a full disk): what is on disk, and how to recover it
    size = getattr(exc, "bytes_written", None)
    last = getattr(exc, "last_time_ns", None)
    held = [f"{size / 1e6:.1f} MB" if size is not None else "",
            f"up to sim time {last * 1e-9:.3f} s" if last is not None else ""]
    extra = ", ".join(x for x in held if x)
    return (f"{head}; the bag {partial.bag} holds {written} of the {partial.messages} messages recorded"
            + (f" ({extra})" if extra else "")
            + f" and is not indexed: `flexwing bag reindex {partial.bag}` on a disk with room recovers them")


def _run(args: argparse.Namespace) -> int:
    from flexwing_ros.tunnel_graph import run_tunnel

    from flexwing_ros.tunnel_graph import with_duration

    cfg = load_config(args.config)
    if args.duration is not None:
        cfg = with_duration(cfg, args.duration)
    if args.no_bag and args.out:
        raise UsageError("--out names the bag that --no-bag does not record: give one of them")
    out = None if args.no_bag else args.out or _default_out(cfg.name)
    if out is not None:
        _check_out(out, "--out" if args.out else "the bag directory")
    duration = cfg.run.duration
    line = _ProgressLine(duration, not args.quiet)
    transport = args.transport or cfg.run.transport
    from flexwing_ros.tunnel_graph import check_transport

    check_transport(transport)
    live = _live_server(args)
    print(f"running {cfg.name} on {transport} for {duration:g} s (dt {cfg.run.dt:g} s), "
          + (f"recording to {out}" if out is not None else "recording no bag"))
    settings = None
    if transport != "inproc":
        from flexwing_ros.assembly import dds_settings
        from flexwing_ros.transport.dds.domain import run_domain

        if transport == "dds":  # resolved once, here: the launcher (this process) uses the same id
            settings = dds_settings(cfg)
            settings = replace(settings, domain_id=settings.resolved_domain())
        domain = run_domain(transport, settings)
        print(f"DDS domain {domain}: see the topics with `ROS_DOMAIN_ID={domain} ros2 topic list`", flush=True)
    if live is not None:
        print(f"live view: {live.url} (Foxglove: Open connection, Foxglove WebSocket; layout config/foxglove/tunnel.json)")
    try:
        summary = run_tunnel(cfg, out, transport=transport, progress=line, dds_settings=settings, live=live)
    except FlexwingError as exc:
        line.close()
        if live is not None:
            live.close()
        partial = getattr(exc, "summary", None)
        if partial is not None:
            print(_stopped_line(partial, exc, out), file=sys.stderr)
            try:
                write_json(args.json, partial.as_json())
            except FlexwingError as json_exc:  # e.g. the same full disk: say so, keep the run's error
                print(f"flexwing: error: {json_exc}", file=sys.stderr)
        raise
    line.close()
    if live is not None:
        live.close(linger=LIVE_LINGER)
    print(f"done: {summary.steps} steps, {summary.sim_time:.3f} s simulated in {summary.wall_time:.2f} s wall "
          f"(real-time factor {summary.realtime_factor:.3f}; set-up {summary.setup_time:.1f} s), "
          f"{summary.messages} messages{pacing_note(summary, cfg.run.realtime_factor)}")
    if summary.live_sent is not None:
        print(f"live view: {summary.live_sent} messages served, {summary.live_dropped} dropped")
    if summary.bag is not None:
        print(f"bag: {summary.bag}")
        print(f"compare SDT with the truth: flexwing compare {summary.bag}")
    write_json(args.json, summary.as_json())
    return 0


#: s the live view stays up after the run, so a viewer gets the last messages
LIVE_LINGER = 1.0


def _live_server(args: argparse.Namespace) -> object | None:
    """The live view's server, bound before the run starts (a port in use: exit 2, no bag)."""
    if args.live is None:
        return None
    if not 0 <= args.live <= 65535:
        raise UsageError(f"--live: expected a port 0..65535, got {args.live}")
    from flexwing_ros.transport.live import LiveServer

    return LiveServer(args.live, args.live_host)


def pacing_note(summary: RunSummary, factor: float) -> str:
    """", paced at 1x: 0 overruns, worst lag 0.21 ms" for a paced run, "" otherwise."""
    if summary.overruns is None or summary.worst_lag_s is None:
        return f", paced at {factor:g}x (lateness not measured on {summary.transport})" if factor > 0 else ""
    note = f", paced at {factor:g}x: {summary.overruns} overruns, worst lag {summary.worst_lag_s * 1e3:.2f} ms"
    if summary.overruns and summary.stall_overruns is not None and summary.worst_stall_s is not None:
        note += (f" ({summary.stall_overruns} of them from the process being off the processor, "
                 f"up to {summary.worst_stall_s * 1e3:.1f} ms in one step: preempted, or hypervisor steal)")
    if summary.overruns and summary.slow_steps and summary.worst_step_cpu_s is not None:
        note += (f"; {summary.slow_steps} steps computed for longer than a step's period, up to "
                 f"{summary.worst_step_cpu_s * 1e3:.1f} ms of CPU")
    return note


def register_compare(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``compare``."""
    cmp_ = sub.add_parser("compare", help="SDT shape against the solver's truth in a recorded bag")
    cmp_.add_argument("bag", metavar="BAG", type=Path, help="bag directory recorded by flexwing run")
    add_output_args(cmp_)
    cmp_.set_defaults(func=_compare)


def _compare(args: argparse.Namespace) -> int:
    from flexwing_ros.analysis.bag_compare import comparison_metrics, comparison_plots, load_comparison

    data = load_comparison(args.bag)
    result = comparison_metrics(data)
    peak = result["tip_peak_truth"]
    print(f"{args.bag}: SDT ({result['method']}) against truth over {result['samples']} scans")
    print(f"  tip Uz: rms error {result['tip_rms_error'] * 1e3:.3f} mm, max error {result['tip_max_error'] * 1e3:.3f} mm, "
          f"peak truth {peak * 1e3:.2f} mm ({100 * result['tip_rms_error_fraction_of_peak']:.2f} % of peak)")
    if result["phase_lag"] is not None:
        print(f"  phase lag of SDT behind truth: {result['phase_lag'] * 1e3:.3f} ms")
    else:
        print(f"  phase lag: not measured: {result['phase_lag_note']}")
    write_json(args.json, {"bag": str(args.bag), **result})
    out = plots_dir(args.plots)
    if out is not None:
        for p in comparison_plots(data, out, bag=args.bag):
            print(f"  figure: {p}")
    return 0


RERUNNABLE = {"sdt": ("/sdt/shape", "/sdt/tip")}


def register_replay(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``replay``."""
    rep = sub.add_parser("replay", help="publish a recorded bag again (optionally re-running the SDT on it)")
    rep.add_argument("bag", metavar="BAG", type=Path, help="bag directory recorded by flexwing run")
    rep.add_argument("--rate", type=float, default=1.0, metavar="X",
                     help="timing scale: 1 = as recorded (simulated seconds per wall second), 0 = as fast as possible")
    rep.add_argument("--transport", choices=TRANSPORTS, default="inproc")
    rep.add_argument("--rerun", choices=sorted(RERUNNABLE), help="run this node again on the recorded inputs")
    rep.add_argument("--sdt-method", choices=("curvature", "curvature_linear", "ko"),
                     help="with --rerun sdt: the SDT method (default the recorded config's)")
    rep.add_argument("--sdt-stations", type=int, metavar="N", help="with --rerun sdt: number of output stations")
    rep.add_argument("--out", type=Path, metavar="BAG2", help="record the replay (required with --rerun)")
    rep.set_defaults(func=_replay)


def _replay(args: argparse.Namespace) -> int:
    import functools
    from dataclasses import replace

    from flexwing_ros.bag import BagRecorder
    from flexwing_ros.blas import blas_threads
    from flexwing_ros.config import SdtConfig, dump_yaml
    from flexwing_ros.config import CONFIG_KEY, bag_config
    from flexwing_ros.nodes.replay import ReplayNode
    from flexwing_ros.nodes.sdt import SdtNode
    from flexwing_ros.transport.dds import DdsSettings
    from flexwing_ros.transport.runner import run_graph

    import math

    if not (math.isfinite(args.rate) and args.rate >= 0):
        raise UsageError(f"--rate must be a finite number >= 0 (0 = as fast as possible), got {args.rate}")
    if args.rerun and args.out is None:
        raise UsageError("--rerun needs --out BAG2 for the new recording")
    if (args.sdt_method or args.sdt_stations) and args.rerun != "sdt":
        raise UsageError("--sdt-method and --sdt-stations go with --rerun sdt")
    cfg = bag_config(args.bag)
    factories = [functools.partial(ReplayNode, bag=str(args.bag), rate=args.rate,
                                   exclude=RERUNNABLE.get(args.rerun or "", ()))]
    if args.rerun == "sdt":
        sdt = cfg.sdt or SdtConfig()
        sdt = replace(sdt, method=args.sdt_method or sdt.method, output_stations=args.sdt_stations or sdt.output_stations)
        if args.sdt_stations is not None and args.sdt_stations < 2:
            raise UsageError("--sdt-stations must be at least 2")
        cfg = replace(cfg, sdt=sdt)
        factories.append(functools.partial(SdtNode, cfg=cfg))
    bag = None
    record = None
    if args.out is not None:
        bag = BagRecorder(args.out, custom_data={"config": cfg.name, "replayed_from": str(args.bag),
                                                 "rerun": args.rerun or "", CONFIG_KEY: dump_yaml(cfg)})
        record = bag.write
    print(f"replaying {args.bag} at rate {args.rate:g} on {args.transport}"
          + (f", re-running {args.rerun}" if args.rerun else "") + (f", recording to {args.out}" if args.out else ""))
    try:
        with blas_threads(cfg.run.blas_threads):  # a re-run SDT solves in this process on inproc
            result = run_graph(factories, args.transport, recorder=record,
                               parameters={"replay": {"use_sim_time": False}},
                               dds_settings=DdsSettings(blas_threads=cfg.run.blas_threads)
                               if args.transport == "dds" else None)
    finally:
        if bag is not None:
            bag.close()
    sent = sum(result.published.values())
    print(f"done: {sent} messages on {len(result.published)} topics in {result.wall_time:.2f} s wall")
    if args.out is None and args.transport == "inproc":
        # nothing outside this process saw them: say so, and how to see them
        print("nothing was recorded and no other process could hear the replay on inproc: give --out BAG2 to "
              "record it, or --transport dds to let ROS 2 tools (ros2 topic echo) see it")
    if args.out is not None:
        print(f"bag: {args.out}" + (f"   compare: flexwing compare {args.out}" if args.rerun == "sdt" else ""))
    return 0
