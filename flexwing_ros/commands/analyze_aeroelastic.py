"""``flexwing analyze static-aero | flutter | lco | gust``: the paper's aeroelastic analyses.

JSON keys are an interface:

* static-aero: ``{"points": [{"speed", "tip_displacement", "tip_twist_deg", "lift", "CL", "shape",
  "curvature_flap", ...}]}``
* flutter: ``{"flutter_speed", "flutter_frequency_hz", "method": "time-domain", "status", "bracket",
  "mode_tracking": {"status", "reason", "bracket", "signals", "stable", "unstable", "branch", ...},
  "probes": [{"speed", "growth_rate", "frequency_hz", ...}], "lco_amplitude", ...}``; ``status``
  "mode-lost" (``flutter_speed`` null, ``bracket`` the answer) when the unstable mode could not be
  followed across the bracket; with ``--converged`` also
  ``{"converged_flutter_speed", "converged_flutter_frequency_hz", "numerical_uncertainty",
  "numerical_uncertainty_frequency_hz", "convergence": {"runs": [{"dt", "speed", "frequency_hz", "status",
  ...}], "speed_order", "speed_status", ...}}``
* gust: ``{"cases": [{"frequency_hz", "tip_uz_amplitude", "tip_uz_mean", "curvature_amplitude", ...}]}``
* lco: ``{"branches": [{"direction", "speed", "amplitude_in", "state", "tip_uz_amplitude",
  "twist_amplitude_deg", "growth_rate", "valid", "invalid_reason", ...}], "bifurcation", "bifurcation_reason",
  "onset_speed", "hysteresis": {"present", ...}, "validity", "criteria", "dt_convergence", ...}``
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from flexwing_ros.config import load_config
from flexwing_ros.errors import UsageError

from flexwing_ros.commands.common import Progress, add_output_args
from flexwing_ros.commands.units import with_units
from flexwing_ros.outputs import plots_dir, write_json


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the static-aero, flutter, lco and gust subcommands to ``flexwing analyze``."""
    p = sub.add_parser("static-aero", help="static aeroelastic equilibrium at a list of speeds (paper Figs. 18-20)")
    p.add_argument("config", metavar="CONFIG", help="YAML config file")
    p.add_argument("--speeds", type=float, nargs="+", required=True, metavar="V", help="m/s")
    p.add_argument("--linear", action="store_true", help="small-displacement (linear) structure")
    p.add_argument("--alpha-deg", type=float, default=None, help="root angle of attack, deg (default: the config's)")
    add_output_args(p)
    p.set_defaults(func=_static)

    f = sub.add_parser("flutter", help="time-domain nonlinear flutter boundary (paper section 4.2)")
    f.add_argument("config", metavar="CONFIG", help="YAML config file")
    f.add_argument("--speeds", type=float, nargs=2, required=True, metavar=("LO", "HI"), help="m/s search range")
    f.add_argument("--duration", type=float, default=3.0, help="s of transient per probe (default 3)")
    f.add_argument("--dt", type=float, default=None, help="time step, s (default: run.dt)")
    f.add_argument("--disturbance", type=float, default=0.02, help="initial bending strain rate, 1/(m s)")
    f.add_argument("--skip", type=float, default=0.5, help="s left out of the growth fit (default 0.5)")
    f.add_argument("--tolerance", type=float, default=0.1, help="m/s width of the final bracket (default 0.1)")
    f.add_argument("--max-probes", type=int, default=8, help="probes of the refinement after the scan (default 8)")
    f.add_argument("--scan-step", type=float, default=1.0,
                   help="m/s between the scan probes from LO up (default 1; 0 = bracket from LO and HI only)")
    f.add_argument("--subiterations", type=int, default=None,
                   help="predictor-corrector passes per step (default 0, the paper's loose coupling; "
                        "3, strong coupling, with --converged)")
    f.add_argument("--converged", action="store_true",
                   help="the boundary converged in the time step: the search at 2 dt, dt and dt/2 (4, 2, 1 ms for "
                        "run.dt = 2 ms), strongly coupled (--subiterations 3 unless given), the observed order "
                        "and the Richardson extrapolation to dt -> 0 with its numerical uncertainty (1.25 x the "
                        "extrapolation's correction, 3 x where the observed order is not within 10 %% of 1); "
                        "JSON: converged_flutter_speed, converged_flutter_frequency_hz, numerical_uncertainty "
                        "and convergence (one record per dt). Takes about 3.5 times as long as one search")
    f.add_argument("--alpha-deg", type=float, default=None, help="root angle of attack, deg (default: the config's)")
    f.add_argument("--workers", type=int, default=None,
                   help="Dask workers for the scan's transients (default 1: serial in this process, the fastest on "
                        "meng2021, where starting the cluster costs more than it saves; the result is the same)")
    f.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the scan's transients on this Dask scheduler's workers (tcp://host:8786)")
    add_output_args(f)
    f.set_defaults(func=_flutter)

    c = sub.add_parser("lco", help="limit-cycle amplitude against speed, up and down; super- or subcritical flutter")
    c.add_argument("config", metavar="CONFIG", help="YAML config file")
    c.add_argument("--speeds", type=float, nargs=2, required=True, metavar=("LO", "HI"), help="m/s sweep range")
    c.add_argument("--step", type=float, required=True, help="m/s between the sweep's speeds")
    c.add_argument("--amplitudes", type=float, nargs="+", default=[0.02, 0.2], metavar="A",
                   help="initial bending strain rates, 1/(m s), each a transient at every speed (default 0.02 0.2; "
                        "0.02 is the flutter probes' disturbance)")
    c.add_argument("--duration", type=float, default=6.0, help="s of transient per speed and disturbance (default 6)")
    c.add_argument("--dt", type=float, default=None, help="time step, s (default: run.dt)")
    c.add_argument("--subiterations", type=int, default=0,
                   help="predictor-corrector passes per step (default 0: the paper's loose coupling)")
    c.add_argument("--window", type=float, default=1.0,
                   help="s per envelope window: the amplitude is read over the last one, the end growth rate "
                        "fitted over the last three (default 1)")
    c.add_argument("--convergence-speed", type=float, default=None,
                   help="m/s, one of the sweep's speeds, where the amplitude is recomputed at dt / 2 (default: the "
                        "lowest speed whose smallest disturbance ends on a limit cycle)")
    c.add_argument("--convergence-levels", type=int, default=2, metavar="N",
                   help="time steps of the convergence check: dt, dt / 2, ..., dt / 2^(N-1) (default 2; from 3 on, "
                        "the three finest are extrapolated to dt -> 0 with their observed order)")
    c.add_argument("--no-convergence", action="store_true", help="skip the time-step check")
    c.add_argument("--alpha-deg", type=float, default=None, help="root angle of attack, deg (default: the config's)")
    add_output_args(c)
    c.set_defaults(func=_lco)

    g = sub.add_parser("gust", help="sinusoidal gust response amplitudes (paper section 4.3)")
    g.add_argument("config", metavar="CONFIG", help="YAML config file")
    g.add_argument("--speed", type=float, required=True, help="m/s")
    g.add_argument("--frequencies", type=float, nargs="+", required=True, metavar="F", help="Hz")
    g.add_argument("--duration", type=float, default=None, help="s simulated per case (default: run.duration)")
    g.add_argument("--dt", type=float, default=None, help="time step, s (default: run.dt)")
    g.add_argument("--amplitude", type=float, default=None, help="gust amplitude at the wing, m/s (default: A_g a_m)")
    g.add_argument("--subiterations", type=int, default=0,
                   help="predictor-corrector passes per step (default 0: the paper's loose coupling)")
    g.add_argument("--workers", type=int, default=1,
                   help="Dask workers, one frequency each (default 1: one by one in this process; the result is the same)")
    g.add_argument("--scheduler", metavar="ADDRESS", help="run the frequencies on this Dask scheduler's workers")
    add_output_args(g)
    g.set_defaults(func=_gust)


def _positive(name: str, value: float | None) -> None:
    """A user error (exit 2) unless ``value`` (when given) is a positive finite number."""
    if value is not None and not (math.isfinite(value) and value > 0):
        raise UsageError(f"{name} must be a positive number, got {value:g}")


def _model(args: argparse.Namespace):  # type: ignore[no-untyped-def]
    for name in ("duration", "dt", "tolerance", "speed", "amplitude"):
        if getattr(args, name, None) is not None:
            _positive("--" + name.replace("_", "-"), getattr(args, name))
    scan = getattr(args, "scan_step", None)
    if scan is not None and not (math.isfinite(scan) and scan >= 0):  # 0 = no scan (documented)
        raise UsageError(f"--scan-step must be >= 0, got {scan:g}")
    for v in getattr(args, "speeds", None) or ():
        _positive("--speeds", v)
    for f in getattr(args, "frequencies", None) or ():
        _positive("--frequencies", f)
    if getattr(args, "duration", None) is not None and getattr(args, "frequencies", None):
        # the amplitude is fitted over whole periods of the gust's steady state
        slowest = min(args.frequencies)
        if args.duration < 2.0 / slowest:
            raise UsageError(f"--duration {args.duration:g} s is shorter than two periods of the {slowest:g} Hz gust")
    from flexwing_ros.assembly import build_model  # the solvers load when an analysis runs

    cfg = load_config(args.config)
    return cfg, build_model(cfg, root_alpha_deg=getattr(args, "alpha_deg", None))


def _static(args: argparse.Namespace) -> int:
    from flexwing_ros.analysis.aeroelastic import static_sweep

    cfg, model = _model(args)
    prog = Progress("static-aero", len(args.speeds))
    doc, res = static_sweep(cfg, args.speeds, linear=args.linear, model=model,
                            on_point=lambda k, r: prog.update(k + 1, f"{r.speed:g} m/s"))
    prog.close()
    L = cfg.wing.span
    kind = "linear" if args.linear else "nonlinear"
    print(f"static aeroelastic ({kind} structure), {cfg.name}:")
    print("  speed m/s   tip Uz m  (Uz/L)   tip Ux m   twist deg   lift N     CL    its")
    for r in res:
        u = r.tip_displacement
        print(f"  {r.speed:8.2f}  {u[2]:9.4f} ({u[2] / L:5.1%}) {u[0]:9.4f}  {math.degrees(r.tip_twist):9.3f}  "
              f"{r.loads.lift:8.3f}  {r.loads.CL:6.3f}  {r.iterations:4d}")
    for point in doc["points"]:
        for warning in point["warnings"]:
            print(f"  warning at {point['speed']:g} m/s: {warning}", file=sys.stderr)
    write_json(args.json, with_units(doc))
    out = plots_dir(args.plots)
    if out is not None:
        from flexwing_ros.analysis.aeroelastic_plots import plot_static

        lin = res if args.linear else ()
        non = () if args.linear else res
        kap = model.beam.full_strains(res[-1].q)[:, 4]
        for path in plot_static(out, non, lin, kap):
            print(f"  figure: {path}")
    return 0


def _flutter(args: argparse.Namespace) -> int:
    from flexwing_ros.analysis.aeroelastic import flutter_search
    from flexwing_ros.core.aeroelastic.flutter import FlutterSettings

    if args.subiterations is not None and args.subiterations < 0:
        raise UsageError(f"--subiterations must be >= 0, got {args.subiterations}")
    subiterations = args.subiterations if args.subiterations is not None else (3 if args.converged else 0)
    cfg, model = _model(args)
    try:
        st = FlutterSettings(duration=args.duration, dt=cfg.run.dt if args.dt is None else args.dt, disturbance=args.disturbance,
                             skip=args.skip, subiterations=subiterations)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    workers = 1 if args.workers is None else args.workers
    if workers < 1:
        raise UsageError(f"--workers must be >= 1, got {workers}")
    if args.scheduler and args.workers is not None:
        raise UsageError("--workers sizes the embedded Dask cluster; with --scheduler the cluster has its own workers")
    lo, hi = args.speeds
    if args.converged:
        return _flutter_converged(args, cfg, model, st, workers)
    n_scan = int((hi - lo) / args.scan_step) + 1 if args.scan_step else 2
    prog = Progress("flutter", n_scan + args.max_probes)
    count = [0]

    def on_probe(p) -> None:  # type: ignore[no-untyped-def]
        count[0] += 1
        prog.update(count[0], f"{p.probe.speed:.3f} m/s growth {p.probe.growth_rate:+.3f} 1/s")

    t0 = time.perf_counter()
    doc, res = flutter_search(cfg, lo, hi, st, tolerance=args.tolerance, max_probes=args.max_probes,
                              scan_step=args.scan_step or None, model=model, on_probe=on_probe, workers=workers,
                              scheduler=args.scheduler)
    prog.close()
    doc["search_wall_time"] = time.perf_counter() - t0
    doc["workers"] = workers if args.scheduler is None else args.scheduler
    print(f"time-domain flutter search, {cfg.name} ({len(res.probes)} probes, {doc['search_wall_time']:.0f} s, "
          f"{'on ' + args.scheduler if args.scheduler else str(workers) + (' Dask workers' if workers > 1 else ' process')}):")
    for p in sorted(res.probes, key=lambda p: p.probe.speed):
        print(f"  {p.probe.speed:8.3f} m/s  growth {p.probe.growth_rate:+8.4f} 1/s  {p.probe.frequency_hz:6.2f} Hz  ({p.signal})")
    b = res.boundary
    if b.speed is not None:
        print(f"  flutter speed {b.speed:.3f} m/s at {b.frequency_hz:.2f} Hz (bracket {b.bracket[0]:.3f}-{b.bracket[1]:.3f})")
        if b.tracking is not None:
            print(f"  mode tracked: {b.tracking.reason}")
    elif b.status == "mode-lost" and b.bracket is not None:
        print(f"  the growth rate changes sign between {b.bracket[0]:.3f} and {b.bracket[1]:.3f} m/s, but the unstable "
              f"mode could not be followed across: no crossing interpolated ({b.tracking.reason if b.tracking else ''})")
    else:
        print(f"  no crossing in [{lo}, {hi}] m/s: {b.status}")
    if res.lco_amplitude is not None:
        print(f"  end amplitude at {res.lco_speed:.3f} m/s: tip Uz {res.lco_amplitude[0]:.4g} m "
              f"({'saturated' if res.lco_saturated else 'still growing'})")
    write_json(args.json, with_units(doc))
    out = plots_dir(args.plots)
    if out is not None:
        from flexwing_ros.analysis.aeroelastic_plots import plot_flutter

        for path in plot_flutter(out, res):
            print(f"  figure: {path}")
    return 0


def _flutter_converged(args: argparse.Namespace, cfg, model, st, workers: int) -> int:  # type: ignore[no-untyped-def]
    """``analyze flutter --converged``: the search at 2 dt, dt, dt/2 and the extrapolation to dt -> 0."""
    from flexwing_ros.analysis.aeroelastic import convergence_steps, flutter_convergence

    lo, hi = args.speeds
    n_scan = int((hi - lo) / args.scan_step) + 1 if args.scan_step else 2
    steps = convergence_steps(st.dt)
    prog: list[Progress] = []

    def on_search(k: int, dt: float):  # type: ignore[no-untyped-def]
        if prog:
            prog[-1].close()
        prog.append(Progress(f"flutter dt {dt * 1e3:g} ms ({k + 1}/{len(steps)})", n_scan + args.max_probes))
        count = [0]

        def on_probe(p) -> None:  # type: ignore[no-untyped-def]
            count[0] += 1
            prog[-1].update(count[0], f"{p.probe.speed:.3f} m/s growth {p.probe.growth_rate:+.3f} 1/s")

        return on_probe

    t0 = time.perf_counter()
    doc, res = flutter_convergence(cfg, lo, hi, st, model=model, on_search=on_search, tolerance=args.tolerance,
                                   max_probes=args.max_probes, scan_step=args.scan_step or None, workers=workers,
                                   scheduler=args.scheduler)
    if prog:
        prog[-1].close()
    doc["search_wall_time"] = time.perf_counter() - t0
    doc["workers"] = workers if args.scheduler is None else args.scheduler
    c = doc["convergence"]
    print(f"time-domain flutter boundary under dt refinement, {cfg.name} ({st.subiterations} sub-iterations, "
          f"{doc['search_wall_time']:.0f} s):")
    for r in c["runs"]:
        if r["speed"] is not None:
            print(f"  dt {r['dt'] * 1e3:7.3f} ms  flutter speed {r['speed']:.3f} m/s at {r['frequency_hz']:.2f} Hz "
                  f"({r['probe_count']} probes, {r['search_wall_time']:.0f} s)")
        else:
            print(f"  dt {r['dt'] * 1e3:7.3f} ms  {r['reason']}")
    for what, key, unc, unit, fmt in (("speed", "converged_flutter_speed", "numerical_uncertainty", "m/s", ".3f"),
                                      ("frequency", "converged_flutter_frequency_hz",
                                       "numerical_uncertainty_frequency_hz", "Hz", ".2f")):
        v, status = doc[key], c[f"{what}_status"]
        if v is None:
            print(f"  {what}: not extrapolated ({status}): {c[f'{what}_reason']}")
        else:
            print(f"  {what} dt -> 0: {v:{fmt}} +- {doc[unc]:{fmt}} {unit} ({status}: {c[f'{what}_reason']})")
    for w in c["warnings"]:
        print(f"  warning: {w}", file=sys.stderr)
    write_json(args.json, with_units(doc))
    out = plots_dir(args.plots)
    if out is not None and res is not None:
        from flexwing_ros.analysis.aeroelastic_plots import plot_flutter

        for path in plot_flutter(out, res):
            print(f"  figure: {path}")
    return 0


def _lco(args: argparse.Namespace) -> int:
    from flexwing_ros.analysis.aeroelastic import LCO_CONVERGED_KEYS, lco_analysis
    from flexwing_ros.core.aeroelastic.lco import LCOSettings

    _positive("--step", args.step)
    _positive("--window", args.window)
    for a in args.amplitudes:
        _positive("--amplitudes", a)
    if args.subiterations < 0:
        raise UsageError(f"--subiterations must be >= 0, got {args.subiterations}")
    lo, hi = args.speeds
    if not hi >= lo:
        raise UsageError(f"need LO <= HI, got {lo:g} {hi:g}")
    cfg, model = _model(args)
    n = int(math.floor((hi - lo) / args.step + 1e-9)) + 1
    speeds = [lo + k * args.step for k in range(n)]
    try:
        st = LCOSettings(duration=args.duration, dt=cfg.run.dt if args.dt is None else args.dt,
                         subiterations=args.subiterations, window=args.window)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    total = len(args.amplitudes) * (2 * n - 1) + (0 if args.no_convergence else args.convergence_levels)
    prog = Progress("lco", total)
    count = [0]

    def on_run(r) -> None:  # type: ignore[no-untyped-def]
        count[0] += 1
        prog.update(count[0], f"{r.direction} {r.speed:g} m/s from {r.amplitude_in:g}: {r.heave.state}")

    doc, sweep, conv = lco_analysis(cfg, speeds, args.amplitudes, st, model=model,
                                    convergence_speed=args.convergence_speed,
                                    check_convergence=not args.no_convergence,
                                    convergence_levels=args.convergence_levels, on_run=on_run)
    prog.close()
    print(f"limit cycles, {cfg.name} ({len(sweep.runs)} transients of {st.duration:g} s at dt {st.dt * 1e3:g} ms, "
          f"{doc['wall_time']:.0f} s):")
    print("  dir   speed m/s  dist 1/(m s)  state    tip Uz amp m  twist amp deg  rate 1/s  alpha max deg  "
          "TE/row  valid")
    for b in doc["branches"]:
        rate = "-" if b["growth_rate"] is None else f"{b['growth_rate']:+.3f}"
        print(f"  {b['direction']:<4} {b['speed']:9.3f}  {b['amplitude_in']:12.4g}  {b['state']:<7}  "
              f"{b['tip_uz_amplitude']:12.4g}  {b['twist_amplitude_deg']:13.3f}  {rate:>8}  {b['alpha_max_deg']:13.1f}  "
              f"{b['te_excursion_rows']:6.2f}  {'yes' if b['valid'] else 'no'}")
    print(f"  bifurcation: {doc['bifurcation']} ({doc['bifurcation_reason']})")
    if not doc["bifurcation_within_validity"]:
        print("  (decided on oscillations outside the model's validity: the model's bifurcation, not necessarily "
              "the wing's)")
    h = doc["hysteresis"]
    print(f"  hysteresis: {'yes' if h['present'] else 'no'} (up and down differ at {h['up_down_differ_speeds']} m/s; "
          f"small and large disturbances differ at {h['coexisting_speeds']} m/s)")
    v = doc["validity"]
    if v["first_invalid_speed"] is not None:
        print(f"  beyond the model's validity from {v['first_invalid_speed']:g} m/s (the sustained oscillations' "
              "invalid_reason in the JSON)")
    if v["smallest_invalid_tip_uz_amplitude"] is not None:
        print(f"  the model is left at oscillations of {v['smallest_invalid_tip_uz_amplitude']:.3g} m tip Uz / "
              f"{v['smallest_invalid_twist_amplitude_deg']:.2f} deg twist (the smallest over the up sweep's "
              "transients, which grow from the equilibrium through the limits)")
    c = doc["dt_convergence"]
    if c["status"] == "skipped":
        print(f"  dt convergence: skipped: {c['reason']}")
    else:
        print(f"  dt convergence at {c['speed']:g} m/s ({c['status']}" + (f": {c['reason']}" if c["reason"] else "")
              + "):")
        for r in c["runs"]:
            left = ""
            for name, what in (("attached_flow", "attached flow"), ("fixed_wake", "the fixed wake")):
                if r[f"{name}_lost_tip_uz_amplitude"] is not None:
                    left += (f"; {what} left at {r[f'{name}_lost_at']:.2f} s, at "
                             f"{r[f'{name}_lost_tip_uz_amplitude']:.4g} m / {r[f'{name}_lost_twist_amplitude_deg']:.2f} deg")
            print(f"    dt {r['dt'] * 1e3:g} ms: {r['state']}, tip Uz {r['tip_uz_amplitude']:.4g} m, twist "
                  f"{r['twist_amplitude_deg']:.2f} deg{left}")
        if c["relative_change_tip_uz"] is not None:
            print(f"    the two finest steps differ by {c['relative_change_tip_uz']:.1%} in tip Uz amplitude")
        if len(c["runs"]) >= 3:
            for key, _ in LCO_CONVERGED_KEYS:
                if c[f"extrapolated_{key}"] is not None:
                    print(f"    dt -> 0, {key}: {c[f'extrapolated_{key}']:.4g} +- {c[f'{key}_uncertainty']:.2g} (order "
                          f"{c[f'{key}_order']:.2f}, {c[f'{key}_status']})")
                else:
                    print(f"    dt -> 0, {c[f'{key}_reason']} ({c[f'{key}_status']})")
    for b in doc["branches"]:
        if b["invalid_reason"] and b["state"] != "decay":
            print(f"  {b['direction']} {b['speed']:g} m/s from {b['amplitude_in']:g}: {b['invalid_reason']}",
                  file=sys.stderr)
    write_json(args.json, with_units(doc))
    out = plots_dir(args.plots)
    if out is not None:
        from flexwing_ros.analysis.aeroelastic_plots import plot_lco_branches

        for path in plot_lco_branches(out, doc, sweep, conv):
            print(f"  figure: {path}")
    return 0


def _gust(args: argparse.Namespace) -> int:
    from flexwing_ros.analysis.aeroelastic import gust_campaign

    cfg, model = _model(args)
    duration = cfg.run.duration if args.duration is None else args.duration
    dt = cfg.run.dt if args.dt is None else args.dt
    if args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")
    slowest = min(args.frequencies)
    if duration < 2.0 / slowest:
        raise UsageError(f"a {duration:g} s run is shorter than two periods of the {slowest:g} Hz gust; give --duration")
    n = len(args.frequencies)
    prog = Progress("gust", n)
    doc, cases = gust_campaign(cfg, args.speed, args.frequencies, duration=duration, dt=dt,
                               subiterations=args.subiterations, amplitude=args.amplitude, model=model,
                               callback=lambda i, f, k, m: prog.update(i + k / m, f"{f:g} Hz"),
                               workers=args.workers, scheduler=args.scheduler)
    prog.close()
    print(f"gust response at {args.speed:g} m/s, {cfg.name}:")
    print("  f Hz   w_g m/s   tip Uz amp m   mean m    curvature amplitude 1/m at s/L = 0.1 .. 0.9")
    for c in cases:
        ks = " ".join(f"{k:.4f}" for k in c.curvature_amplitude)
        print(f"  {c.frequency_hz:4.2f}  {c.gust_amplitude:7.3f}  {c.tip_uz_amplitude:12.5f}  {c.tip_uz_mean:8.4f}   {ks}")
    write_json(args.json, with_units(doc))
    out = plots_dir(args.plots)
    if out is not None:
        from flexwing_ros.analysis.aeroelastic_plots import plot_gust

        for path in plot_gust(out, cases):
            print(f"  figure: {path}")
    return 0
