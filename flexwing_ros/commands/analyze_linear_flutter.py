"""``flexwing analyze flutter-linear CONFIG --speeds LO HI [--about undeformed|deformed] --json F``.

Linear flutter by the p-k method: the beam linearized about the undeformed state or the nonlinear
static aeroelastic equilibrium, reduced to its first modes, coupled with the frequency-domain
vortex lattice (or Theodorsen strip theory with ``--aero strip``). Prints the modes, progress and
a summary; writes the V-g / V-f branches as JSON and, with ``--plots DIR``, as figures.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from flexwing_ros.commands.common import Progress, add_output_args
from flexwing_ros.commands.units import with_units
from flexwing_ros.outputs import plots_dir, write_json
from flexwing_ros.config import load_config
from flexwing_ros.errors import UsageError


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``analyze flutter-linear``."""
    p = sub.add_parser("flutter-linear", help="linear flutter (p-k method, V-g and V-f branches)")
    p.add_argument("config", metavar="CONFIG", help="YAML config file")
    p.add_argument("--speeds", nargs=2, type=float, metavar=("LO", "HI"), required=True, help="speed range, m/s")
    p.add_argument("--points", type=int, default=41, help="speeds in the sweep (default 41)")
    p.add_argument("--about", choices=("undeformed", "deformed", "each"), default="undeformed",
                   help="linearize about the undeformed wing, the static aeroelastic equilibrium at "
                        "--equilibrium-speed, or each speed's own equilibrium (each: a static solve per "
                        "speed, ~1-3 s each; fewer --points keep it short)")
    p.add_argument("--equilibrium-speed", type=float, default=None,
                   help="m/s, speed of the static equilibrium for --about deformed (default: tunnel.speed)")
    p.add_argument("--modes", type=int, default=5, help="structural modes retained (default 5, as the paper)")
    p.add_argument("--aero", choices=("vlm", "strip"), default="vlm",
                   help="frequency-domain vortex lattice (default) or Theodorsen strip theory")
    p.add_argument("--steady-terms", action="store_true",
                   help="about a deformed state: add the lattice's perturbation terms of the steady "
                        "circulation (the steady loads then enter the tangent as dead loads)")
    p.add_argument("--force-law", choices=("free_stream", "eq55"), default="free_stream",
                   help="with --steady-terms: the lattice's force law, Kutta-Joukowski in the free stream on "
                        "the spanwise segments (default) or the time-domain UVLM's Eq. 55 (induced velocities, "
                        "chordwise segments)")
    p.add_argument("--damping-about", choices=("undeformed", "equilibrium"), default="undeformed",
                   help="build the config's modal damping on the undeformed wing's modes (default: the constant "
                        "damping matrix the time domain integrates) or on the modes of the state linearized about")
    p.add_argument("--wake-delay", choices=("step", "centroid"), default="step",
                   help="the lattice's wake: each ring's strength delayed to its downstream edge (default: the "
                        "time-domain UVLM's image at dt = panel / V) or to its middle (closer to dt -> 0)")
    p.add_argument("--method", choices=("pk", "state-space"), default="pk",
                   help="with --about each: p-k on the frequency-domain lattice (default), or the eigenvalues of the "
                        "time-domain coupled step linearized about each equilibrium (the UVLM's bound and wake "
                        "circulations as states; --dt, --subiterations)")
    p.add_argument("--dt", type=float, default=None,
                   help="with --method state-space: the time step, s (default: run.dt); the wake rows are speed x dt")
    p.add_argument("--subiterations", type=int, default=None,
                   help="with --method state-space: predictor-corrector passes per step (default 3, the strong "
                        "coupling of analyze flutter --subiterations 3; 0 is the paper's loose coupling)")
    add_output_args(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from flexwing_ros.analysis.linear_flutter import result_json, run_linear_flutter

    lo, hi = args.speeds
    if not 0 < lo < hi:
        raise UsageError("--speeds needs 0 < LO < HI")
    if args.points < 2:
        raise UsageError("--points must be >= 2")
    if args.modes < 1:
        raise UsageError("--modes must be >= 1")
    cfg = load_config(args.config)
    if cfg.aero is None:
        raise UsageError(f"{args.config}: linear flutter needs an `aero` section")
    eq_speed = args.equilibrium_speed
    if eq_speed is not None and not (math.isfinite(eq_speed) and eq_speed > 0):
        raise UsageError(f"--equilibrium-speed must be a positive number, got {eq_speed:g}")
    if args.about == "deformed" and eq_speed is None:
        if cfg.tunnel is None or cfg.tunnel.speed is None:
            raise UsageError("--about deformed needs --equilibrium-speed (or tunnel.speed in the config)")
        eq_speed = cfg.tunnel.speed
    if args.force_law != "free_stream" and not args.steady_terms:
        raise UsageError("--force-law eq55 needs --steady-terms")
    if args.method == "state-space":
        if args.about != "each":
            raise UsageError("--method state-space needs --about each (the time domain starts from each speed's "
                             "own equilibrium)")
        if (args.steady_terms or args.aero != "vlm" or args.damping_about != "undeformed"
                or args.wake_delay != "step"):
            raise UsageError("--method state-space linearizes the time-domain model itself: --steady-terms, "
                             "--force-law, --aero strip, --damping-about equilibrium and --wake-delay are p-k "
                             "options")
        if args.dt is not None and not (math.isfinite(args.dt) and args.dt > 0):
            raise UsageError(f"--dt must be a positive number, got {args.dt:g}")
        if args.subiterations is None:
            args.subiterations = 3
        if args.subiterations < 0:
            raise UsageError(f"--subiterations must be >= 0, got {args.subiterations}")
    elif args.dt is not None or args.subiterations is not None:
        raise UsageError("--dt and --subiterations are options of --method state-space")
    plots = plots_dir(args.plots)
    speeds = np.linspace(lo, hi, args.points)
    if args.about == "each":
        return _run_each(args, cfg, speeds, plots)
    progress = Progress("p-k sweep", args.points)
    t0 = time.perf_counter()
    setup, result = run_linear_flutter(
        cfg, speeds, n_modes=args.modes, about=args.about, aero_model=args.aero,
        equilibrium_speed=eq_speed, progress=lambda done, total: progress.update(done),
        steady_terms=args.steady_terms, force_law=args.force_law, damping_about=args.damping_about,
        wake_delay=args.wake_delay,
    )
    progress.close()
    wall = time.perf_counter() - t0
    doc = result_json(result, setup, args.about, args.aero)
    doc["steady_terms"] = bool(args.steady_terms)
    doc["force_law"] = args.force_law
    doc["damping_about"] = args.damping_about
    doc["wake_delay"] = args.wake_delay
    doc["wall_time_s"] = wall
    write_json(args.json, with_units(doc))
    print(f"{cfg.name}: linear flutter ({args.aero}, about {args.about}), {args.modes} modes, rho = {result.density:g} kg/m^3")
    for i, (f, k) in enumerate(zip(setup.model.frequencies_hz, setup.model.kinds)):
        print(f"  mode {i + 1}: {f:9.3f} Hz  {k}")
    if setup.equilibrium is not None:
        tip = setup.equilibrium.tip_displacement
        print(f"  equilibrium at {setup.equilibrium.speed:g} m/s: tip displacement "
              f"[{tip[0]:.4g}, {tip[1]:.4g}, {tip[2]:.4g}] m ({setup.equilibrium.iterations} iterations)")
    fl = result.flutter
    if fl is None:
        print(f"  no flutter between {lo:g} and {hi:g} m/s")
    else:
        print(f"  flutter speed {fl.speed:.3f} m/s, frequency {fl.frequency_hz:.3f} Hz "
              f"(branch of mode {fl.branch + 1}, k = {fl.k:.4f})")
    for item in doc["beyond_k_range"]:  # type: ignore[union-attr]
        print(f"  note: mode {item['mode'] + 1}'s branch exceeds the lattice's reduced-frequency range "
              f"up to {item['below_speed']:g} m/s (aerodynamics held at k_max there; not trusted)")
    if result.divergence_speed is not None:
        print(f"  divergence speed {result.divergence_speed:.3f} m/s (modal basis)")
    print(f"  damping g = 2 Re(s)/Im(s) (p-k); wall time {wall:.1f} s")
    if plots is not None:
        _plot(result, plots, cfg.name)
        print(f"  figures in {plots}", file=sys.stderr)
    return 0


def _run_each(args: argparse.Namespace, cfg: object, speeds: np.ndarray, plots: Path | None) -> int:
    from types import SimpleNamespace

    from flexwing_ros.analysis.linear_flutter import each_result_json, run_linear_flutter_each

    state_space = args.method == "state-space"
    dt = (cfg.run.dt if args.dt is None else args.dt) if state_space else None  # type: ignore[attr-defined]
    progress = Progress("equilibria and " + ("step Jacobians" if state_space else "p-k"), speeds.size)
    t0 = time.perf_counter()
    result = run_linear_flutter_each(cfg, speeds, n_modes=args.modes, aero_model=args.aero,  # type: ignore[arg-type]
                                     progress=lambda done, total: progress.update(done),
                                     steady_terms=args.steady_terms, force_law=args.force_law,
                                     damping_about=args.damping_about, wake_delay=args.wake_delay,
                                     method=args.method, dt=dt,
                                     subiterations=args.subiterations if state_space else 3)
    progress.close()
    wall = time.perf_counter() - t0
    doc = each_result_json(result)
    doc["aero_model"] = "uvlm-step" if state_space else args.aero
    doc["method"] = args.method
    doc["steady_terms"] = bool(args.steady_terms)
    doc["force_law"] = args.force_law
    doc["damping_about"] = args.damping_about
    doc["wake_delay"] = args.wake_delay
    if state_space:
        doc["dt"] = dt
        doc["subiterations"] = args.subiterations
    doc["wall_time_s"] = wall
    write_json(args.json, with_units(doc))
    how = (f"eigenvalues of the coupled step, dt {dt * 1e3:g} ms, {args.subiterations} sub-iterations" if state_space
           else f"{args.aero}, {args.modes} modes")
    print(f"{cfg.name}: linear flutter ({how}) about each speed's own static aeroelastic equilibrium, "  # type: ignore[attr-defined]
          f"{speeds.size} speeds")
    for c in result.crossings:
        what = "onset" if c.onset else "restabilization"
        if c.speed is None:
            print(f"  {what} of branch {c.branch + 1} ({c.kind} at the first speed) between {c.bracket[0]:g} and "
                  f"{c.bracket[1]:g} m/s (the branch could not be followed in between: bracket only)")
            continue
        print(f"  {what} of branch {c.branch + 1} ({c.kind} at the first speed): {c.speed:.3f} m/s, "
              f"{c.frequency_hz:.3f} Hz (between {c.bracket[0]:g} and {c.bracket[1]:g} m/s)")
    if result.flutter is None:
        print(f"  no flutter between {speeds[0]:g} and {speeds[-1]:g} m/s")
    for br in result.branches:
        if br.lost_at():
            print(f"  note: branch {br.index + 1}'s shape could not be followed at "
                  f"{', '.join(f'{v:g}' for v in br.lost_at())} m/s (no crossing is read there)")
    print(f"  damping g = 2 Re(s)/Im(s)" + (", s = ln(mu) / dt" if state_space else " (p-k)")
          + f"; wall time {wall:.1f} s")
    if plots is not None:
        fl = result.flutter
        view = SimpleNamespace(
            branches=[SimpleNamespace(mode=b.index, kind=b.kind, speed=b.speed, damping=b.damping,
                                      frequency_hz=b.frequency_hz) for b in result.branches],
            flutter=None if fl is None or fl.speed is None else SimpleNamespace(speed=fl.speed,
                                                                                 frequency_hz=fl.frequency_hz))
        _plot(view, plots, f"{cfg.name}, about each equilibrium",  # type: ignore[attr-defined]
              f"coupled step, dt {dt * 1e3:g} ms" if state_space else "p-k")
        print(f"  figures in {plots}", file=sys.stderr)
    return 0


def _plot(result: object, out: Path, name: str, method: str = "p-k") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_g, ax_f) = plt.subplots(2, 1, sharex=True, figsize=(6.4, 7.0))
    for br in result.branches:  # type: ignore[attr-defined]
        g = np.where(np.isfinite(br.damping), br.damping, np.nan)
        label = f"mode {br.mode + 1} ({br.kind})"
        ax_g.plot(br.speed, g, marker=".", label=label)
        ax_f.plot(br.speed, br.frequency_hz, marker=".", label=label)
    fl = result.flutter  # type: ignore[attr-defined]
    ax_g.axhline(0.0, color="k", lw=0.8)
    if fl is not None:
        for ax in (ax_g, ax_f):
            ax.axvline(fl.speed, color="r", ls="--", lw=0.8)
        ax_f.plot([fl.speed], [fl.frequency_hz], "r*", ms=10)
    ax_g.set_ylabel("damping g = 2 Re(s)/Im(s)")
    ax_g.set_ylim(-0.6, 0.4)
    ax_f.set_ylabel("frequency (Hz)")
    ax_f.set_xlabel("speed (m/s)")
    ax_g.legend(fontsize=7)
    title = f"{name}: V-g and V-f ({method})"
    ax_g.set_title(title, fontsize=10 if len(title) < 64 else 8)
    fig.tight_layout()
    fig.savefig(out / "flutter_linear_vg_vf.png", dpi=120)
    plt.close(fig)
