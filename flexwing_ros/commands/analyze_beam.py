"""``flexwing analyze modal|static|transient``: structural analyses of a config's wing.

All three use the strain-based beam built by :mod:`flexwing_ros.assembly`; gravity from
the config is included (the modes are about the gravity equilibrium, the static and transient
loads add to gravity), so a config with ``gravity: [0, 0, 0]`` gives the bare cantilever. Results
are in the wing frame B.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from flexwing_ros.commands.common import Progress, add_output_args
from flexwing_ros.commands.units import with_units
from flexwing_ros.outputs import plots_dir, write_json
from flexwing_ros.config import load_config
from flexwing_ros.errors import UsageError

if TYPE_CHECKING:  # the solvers load when an analysis runs: `flexwing run` does not pay for them
    from flexwing_ros.assembly import Structure

log = logging.getLogger(__name__)


def register(analyses: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``modal``, ``static`` and ``transient`` analyses."""
    p = analyses.add_parser(
        "modal", help="natural frequencies and mode shapes of the wing structure (about its gravity equilibrium)"
    )
    p.add_argument("config", metavar="CONFIG", help="YAML config file")
    p.add_argument("--modes", type=int, default=10, help="number of modes (default 10)")
    add_output_args(p)
    p.set_defaults(func=_modal)

    p = analyses.add_parser(
        "static",
        help="nonlinear static deflection under a tip load (plus the config's gravity; displacements from the undeformed wing)",
    )
    p.add_argument("config", metavar="CONFIG", help="YAML config file")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--tip-force", nargs=3, type=float, metavar=("FX", "FY", "FZ"), help="N, in B")
    g.add_argument("--tip-moment", nargs=3, type=float, metavar=("MX", "MY", "MZ"), help="N m, in B")
    p.add_argument("--follower", action="store_true",
                   help="the load turns with the tip (its components are given in B for the undeformed tip)")
    p.add_argument("--steps", type=int, default=10, help="load levels (default 10)")
    add_output_args(p)
    p.set_defaults(func=_static)

    p = analyses.add_parser(
        "transient", help="response to a sinusoidal tip force from the gravity equilibrium (the paper's Figs. 15-16)"
    )
    p.add_argument("config", metavar="CONFIG", help="YAML config file")
    p.add_argument("--tip-force-amplitude", nargs=3, type=float, required=True, metavar=("FX", "FY", "FZ"),
                   help="N, in B")
    p.add_argument("--frequency", type=float, required=True, metavar="HZ", help="force frequency, Hz")
    p.add_argument("--duration", type=float, required=True, metavar="S", help="simulated time, s")
    p.add_argument("--dt", type=float, default=None, metavar="S", help="time step, s (default: the config's run.dt)")
    p.add_argument("--alpha", type=float, default=0.0, help="HHT-alpha in [-1/3, 0] (default 0: average acceleration)")
    add_output_args(p)
    p.set_defaults(func=_transient)


def _structure(path: str) -> Structure:
    from flexwing_ros.assembly import build_structure

    cfg = load_config(path)
    if cfg.wing.rigid:
        raise UsageError(f"{path}: wing.rigid is true, there is no structure to analyse")
    return build_structure(cfg.wing)


def _equilibrium(st: Structure) -> np.ndarray:
    from flexwing_ros.core.beam import StaticSolver

    q = np.zeros(st.beam.n_dof)
    if st.gravity is not None:
        q = StaticSolver(st.beam).solve(st.gravity, steps=4).q
    return q


# ------------------------------------------------------------------------------------ modal
def _modal(args: argparse.Namespace) -> int:
    from flexwing_ros.core.beam import MODE_KINDS, modal_analysis

    if args.modes < 1:
        raise UsageError("--modes must be >= 1")
    st = _structure(args.config)
    q0 = _equilibrium(st)
    res = modal_analysis(st.beam, q0, st.gravity, n_modes=args.modes)
    about = "gravity equilibrium" if st.gravity is not None else "undeformed"
    print(f"{len(res.frequencies_hz)} modes of {args.config} (about the {about} state):")
    for i, (f, k) in enumerate(zip(res.frequencies_hz, res.kinds, strict=True), 1):
        print(f"  {i:2d}  {f:9.3f} Hz  {k}")
    write_json(args.json, with_units({
        "frequencies_hz": res.frequencies_hz,
        "modes": [
            {"frequency_hz": f, "kind": k, "energy_fractions": dict(zip(MODE_KINDS, e, strict=True))}
            for f, k, e in zip(res.frequencies_hz, res.kinds, res.energy_fractions, strict=True)
        ],
        "about": about,
    }))
    out = plots_dir(args.plots)
    if out is not None:
        _plot_modes(out, st, q0, res)
    return 0


#: Smallest axis of one mode-shape component, as a fraction of the other's (through the span L):
#: a twist below 1e-3 of the bending slope's scale (or a displacement below 1e-3 of the twist's
#: over the span) is drawn flat, so round-off (1e-14 rad in a set of bending modes) never fills the axis.
AXIS_FLOOR = 1e-3


def mode_axes(displacements: Any, rotations: Any, span: float) -> tuple[float, float]:
    """The (displacement m, twist rad) half-ranges shared by every mode's panel: the largest value
    of each component over the modes, 10 % more, and at least AXIS_FLOOR of the other's scale."""
    length = span if span > 0 else 1.0
    d = max(float(np.abs(x[:, 1:3]).max()) for x in displacements)
    r = max(float(np.abs(x[:, 0]).max()) for x in rotations)
    disp = max(d, AXIS_FLOOR * r * length) * 1.1 or 1.0
    twist = max(r, AXIS_FLOOR * d / length) * 1.1 or 1.0
    return disp, twist


def _plot_modes(out: Path, st: Structure, q0: np.ndarray, res: Any) -> None:
    plt = _pyplot()
    s = st.beam.sections.node_arc_lengths
    m = len(res.frequencies_hz)  # every mode asked for
    cols = 1 if m <= 4 else 2
    rows = -(-m // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(7 * cols, 1.7 * rows + 0.9), sharex=True, squeeze=False)
    # Mass-normalized shapes in their own units, on axes fixed and shared by every mode: a
    # component that is round-off (a bending mode's 1e-9 rad twist) stays a flat line at zero
    # instead of being stretched into a shape by autoscaling.
    disp, twist = mode_axes(res.node_displacements[:m], res.node_rotations[:m], float(s[-1] - s[0]))
    handles = []
    for i in range(rows * cols):
        ax = axes[i % rows, i // rows]
        if i >= m:
            ax.set_visible(False)
            continue
        d, r = res.node_displacements[i], res.node_rotations[i]
        h1, = ax.plot(s, d[:, 1], color="C0", label="Uy chordwise (m)")
        h2, = ax.plot(s, d[:, 2], color="C1", label="Uz flapwise (m)")
        ax.set_ylim(-disp, disp)
        ax.set_ylabel("U (m)", fontsize=8)
        tw = ax.twinx()
        h3, = tw.plot(s, r[:, 0], "g--", label="twist (rad)")
        tw.set_ylim(-twist, twist)
        tw.set_ylabel("twist (rad)", color="g", fontsize=8)
        tw.tick_params(axis="y", labelcolor="g", labelsize=7)
        ax.tick_params(axis="y", labelsize=7)
        ax.set_title(f"mode {i + 1}: {res.frequencies_hz[i]:.2f} Hz, {res.kinds[i]}", fontsize=9, loc="left")
        ax.grid(alpha=0.3)
        handles = [h1, h2, h3]
    for c in range(cols):
        axes[-1, c].set_xlabel("arc length s (m)")
        if (rows - 1) + c * rows >= m:  # the last row's hidden panel: label the one above it
            axes[-2, c].set_xlabel("arc length s (m)")
            axes[-2, c].tick_params(labelbottom=True)
    fig.legend(handles, [h.get_label() for h in handles], loc="upper center", ncol=3, fontsize=9, frameon=False,
               title="mass-normalized mode shapes, one scale for every mode", title_fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.55 / fig.get_figheight()))
    fig.savefig(out / "mode_shapes.png", dpi=120)
    plt.close(fig)


# ------------------------------------------------------------------------------------ static
def _static(args: argparse.Namespace) -> int:
    from flexwing_ros.core.beam import BeamLoads, StaticSolver
    from flexwing_ros.core.beam.so3 import rotation_vector

    if args.steps < 1:
        raise UsageError("--steps must be >= 1")
    st = _structure(args.config)
    beam = st.beam
    n = beam.n_elements
    C0 = beam.kinematics(np.zeros(beam.n_dof)).rotations[-1]
    force = None if args.tip_force is None else np.asarray(args.tip_force, float)
    moment = None if args.tip_moment is None else np.asarray(args.tip_moment, float)
    if args.follower:
        # Given in B for the undeformed tip; expressed in the tip's G so that it turns with it.
        force = None if force is None else C0.T @ force
        moment = None if moment is None else C0.T @ moment
    tip_loads = BeamLoads.tip(n, force=force, moment=moment, follower=args.follower)
    solver = StaticSolver(beam)
    q = _equilibrium(st)
    x0 = st.undeformed_tip
    history = []
    shapes = []
    progress = Progress("static", args.steps)
    iterations = 0
    levels = []
    for k, f in enumerate(np.linspace(0.0, 1.0, args.steps + 1)[1:], 1):
        res = solver.solve(st.with_gravity(tip_loads.scaled(f)), q0=q)  # type: ignore[arg-type]
        q = res.q
        iterations += res.iterations
        levels.append(float(f))
        kin = beam.kinematics(q)
        history.append(kin.positions[-1] - x0)
        shapes.append(kin.positions)
        progress.update(k)
    progress.close()
    kin = beam.kinematics(q)
    tip_disp = kin.positions[-1] - x0
    rotvec = rotation_vector((kin.rotations[-1] @ C0.T)[None])[0]
    kind = "follower" if args.follower else "dead"
    print(f"static {kind} tip load on {args.config}: {args.steps} levels, {iterations} iterations, "
          f"{solver.factorizations} factorization")
    print(f"  tip displacement (m, B): [{tip_disp[0]:+.5f}, {tip_disp[1]:+.5f}, {tip_disp[2]:+.5f}]")
    print(f"  tip rotation vector (rad, B): [{rotvec[0]:+.5f}, {rotvec[1]:+.5f}, {rotvec[2]:+.5f}]")
    write_json(args.json, with_units({
        "tip_displacement": tip_disp,
        "tip_rotation_vector": rotvec,
        "iterations": iterations,
        "load_steps": levels,
        "tip_displacement_history": history,
        "load": {"force": args.tip_force, "moment": args.tip_moment, "follower": bool(args.follower)},
    }))
    out = plots_dir(args.plots)
    if out is not None:
        _plot_static(out, np.array(levels), np.array(history), shapes)
    return 0


def _plot_static(out: Path, levels: np.ndarray, history: np.ndarray, shapes: list[np.ndarray]) -> None:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for j, name in enumerate(("Ux", "Uy", "Uz")):
        ax.plot(levels, history[:, j], "o-", label=name)
    ax.set_xlabel("load factor")
    ax.set_ylabel("tip displacement (m)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "load_displacement.png", dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4))
    for k, p in enumerate(shapes):
        ax.plot(p[:, 0], p[:, 2], color=plt.cm.viridis(k / max(1, len(shapes) - 1)))
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Z (m)")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "deformed_shapes.png", dpi=120)
    plt.close(fig)


# ------------------------------------------------------------------------------------ transient
def _transient(args: argparse.Namespace) -> int:
    from flexwing_ros.core.beam import BeamLoads, NewmarkIntegrator

    cfg = load_config(args.config)
    dt = cfg.run.dt if args.dt is None else args.dt
    if not dt > 0 or not args.duration > 0 or not args.frequency >= 0:
        raise UsageError("--dt and --duration must be > 0 and --frequency >= 0")
    if not -1.0 / 3.0 <= args.alpha <= 0.0:
        raise UsageError("--alpha must lie in [-1/3, 0]")
    st = _structure(args.config)
    beam = st.beam
    n = beam.n_elements
    amp = np.asarray(args.tip_force_amplitude, float)
    integ = NewmarkIntegrator(beam, damping=st.damping, alpha=args.alpha)
    q0 = _equilibrium(st)
    x0 = beam.kinematics(q0).positions[-1]
    state = integ.initial_state(q0, loads=st.gravity)
    steps = int(round(args.duration / dt))
    t, tip, iters = [0.0], [x0 - x0], []
    progress = Progress("transient", steps)
    w = 2 * np.pi * args.frequency
    for k in range(steps):
        t1 = state.t + dt
        loads = st.with_gravity(BeamLoads.tip(n, force=amp * np.sin(w * t1)))
        res = integ.step(state, dt, loads)
        state = res.state
        iters.append(res.iterations)
        t.append(state.t)
        tip.append(beam.kinematics(state.q).positions[-1] - x0)
        progress.update(k + 1)
    progress.close()
    tip_arr = np.array(tip)
    print(f"transient on {args.config}: {steps} steps of {dt:g} s, {np.mean(iters):.2f} Newton iterations per step")
    print(f"  peak tip displacement (m): |Ux| {np.abs(tip_arr[:, 0]).max():.5f}, |Uz| {np.abs(tip_arr[:, 2]).max():.5f}")
    write_json(args.json, with_units({"t": t, "tip_displacement": tip_arr, "newton_iterations": iters}))
    out = plots_dir(args.plots)
    if out is not None:
        plt = _pyplot()
        fig, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
        for j, name in enumerate(("Ux", "Uy", "Uz")):
            axes[j].plot(t, tip_arr[:, j])
            axes[j].set_ylabel(f"{name} (m)")
            axes[j].grid(alpha=0.3)
        axes[-1].set_xlabel("t (s)")
        fig.tight_layout()
        fig.savefig(out / "tip_displacement.png", dpi=120)
        plt.close(fig)
    return 0


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
