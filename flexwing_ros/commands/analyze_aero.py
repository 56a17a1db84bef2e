"""``flexwing analyze aero CONFIG --speed V --alpha-deg A [--unsteady S] --json F [--plots DIR]``.

The config's wing taken rigid and undeformed (span, chord, elastic axis, root angle of attack) on
the config's lattice (aero: chordwise_panels, spanwise_panels or one strip per beam element,
wake_length_chords, mirror_root, core_radius), in frame B: the steady vortex-lattice loads and,
with ``--unsteady S``, an impulsive start followed for S seconds with the fixed wake.
"""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from flexwing_ros.commands.common import Progress, add_output_args
from flexwing_ros.commands.units import with_units
from flexwing_ros.outputs import plots_dir, write_json
from flexwing_ros.config import Config, load_config, tunnel_speed
from flexwing_ros.errors import ConfigError, UsageError

if TYPE_CHECKING:  # the solver loads when the analysis runs: `flexwing run` does not pay for it
    from flexwing_ros.core.aero import UVLMConfig


def register(analyses: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``analyze aero``."""
    p = analyses.add_parser("aero", help="steady (and impulsive-start) UVLM loads of the rigid wing")
    p.add_argument("config", metavar="CONFIG", help="YAML config file")
    p.add_argument("--speed", type=float, metavar="V", help="free-stream speed, m/s (default: the tunnel's at t = 0)")
    p.add_argument("--alpha-deg", type=float, metavar="A", help="root angle of attack, deg (default: wing.root_alpha_deg)")
    p.add_argument("--unsteady", type=float, metavar="S", help="also follow an impulsive start for S seconds")
    p.add_argument("--dt", type=float, metavar="DT", help="unsteady time step, s (default: chord panel / V)")
    add_output_args(p)
    p.set_defaults(func=run)


def build_case(cfg: Config, speed: float, alpha_deg: float) -> tuple[np.ndarray, np.ndarray, UVLMConfig]:
    """Grid (M+1, N+1, 3), free stream (3,) and solver settings of the rigid wing in frame B."""
    from flexwing_ros.core.aero import rectangular_grid

    if cfg.aero is None:
        raise ConfigError("analyze aero needs an 'aero' section", "aero")
    wing, aero = cfg.wing, cfg.aero
    n = aero.spanwise_panels or wing.elements
    grid = rectangular_grid(wing.span, wing.chord, aero.chordwise_panels, n, elastic_axis=wing.elastic_axis, alpha=math.radians(alpha_deg))
    from flexwing_ros.assembly import uvlm_config

    return grid, np.array([0.0, speed, 0.0]), uvlm_config(cfg)


def run(args: argparse.Namespace) -> int:
    """Solve, print a summary, write the JSON and the figures."""
    from flexwing_ros.core.aero import SteadyVLM

    cfg = load_config(args.config)
    if cfg.aero is None:
        raise ConfigError(f"{args.config}: analyze aero needs an 'aero' section", "aero")
    speed = args.speed if args.speed is not None else (tunnel_speed(cfg.tunnel, 0.0) if cfg.tunnel else None)
    if speed is None or not (speed > 0.0 and math.isfinite(speed)):
        raise UsageError(f"--speed must be a positive speed in m/s (got {speed})")
    alpha_deg = args.alpha_deg if args.alpha_deg is not None else cfg.wing.root_alpha_deg
    if not (-90.0 < alpha_deg < 90.0):
        raise UsageError(f"--alpha-deg must lie in (-90, 90), got {alpha_deg}")
    if args.unsteady is not None and not args.unsteady > 0.0:
        raise UsageError(f"--unsteady must be a positive duration in s, got {args.unsteady}")
    if args.dt is not None and not args.dt > 0.0:
        raise UsageError(f"--dt must be positive, got {args.dt}")
    grid, v_inf, solver_cfg = build_case(cfg, speed, alpha_deg)
    res = SteadyVLM(solver_cfg).solve(grid, v_inf)
    stations = 0.5 * (grid[0, 1:, 0] + grid[0, :-1, 0])
    out: dict[str, Any] = {
        "CL": res.CL,
        "CDi": res.CDi,
        "CDi_trefftz": res.CDi_trefftz,
        "CM": res.CM,
        "lift": res.lift,
        "drag": res.drag,
        "spanwise_cl": res.spanwise_cl,
        "spanwise_stations": stations,
        "speed": speed,
        "alpha_deg": alpha_deg,
        "density": solver_cfg.density,
        "panels": list(res.gamma.shape),
        "mirror_root": solver_cfg.mirror_root,
        "reference_area": res.reference_area,
        "reference_chord": res.reference_chord,
        "moment_reference": "root elastic axis (frame B origin), nose-up positive",
    }
    print(
        f"steady UVLM, {res.gamma.shape[0]} x {res.gamma.shape[1]} panels{' + root image' if solver_cfg.mirror_root else ''}, "
        f"V = {speed:g} m/s, alpha = {alpha_deg:g} deg: CL = {res.CL:.4f}, CDi = {res.CDi:.5f} "
        f"(Trefftz {res.CDi_trefftz:.5f}), CM = {res.CM:.4f}, lift = {res.lift:.4g} N"
    )
    history = None
    if args.unsteady is not None:
        history = _impulsive_start(grid, v_inf, solver_cfg, args.unsteady, args.dt)
        out["unsteady"] = history
        print(
            f"impulsive start: {len(history['t'])} steps of {history['dt']:.4g} s, CL({history['t'][-1]:.3g} s) = "
            f"{history['CL'][-1]:.4f} ({100 * history['CL'][-1] / res.CL:.1f} % of steady)"
        )
    write_json(args.json, with_units(out))
    directory = plots_dir(args.plots)
    if directory is not None:
        _plots(directory, grid, v_inf, solver_cfg, stations, res.spanwise_cl, history)
    return 0


def _impulsive_start(grid: np.ndarray, v_inf: np.ndarray, cfg: UVLMConfig, duration: float, dt: float | None) -> dict[str, Any]:
    from flexwing_ros.core.aero import UnsteadyVLM

    sol = UnsteadyVLM(cfg)
    st = sol.initialize(grid, v_inf, dt=dt, steady=False)
    steps = max(1, int(round(duration / st.dt)))
    progress = Progress("unsteady", steps)
    t, cl, cm = [], [], []
    for k in range(steps):
        st, r = sol.step(st, grid)
        t.append(r.t)
        cl.append(r.CL)
        cm.append(r.CM)
        progress.update(k + 1)
    progress.close()
    return {"dt": st.dt, "t": t, "CL": cl, "CM": cm, "wake_rows": int(st.gamma_wake.shape[0])}


def _plots(directory, grid, v_inf, cfg, stations, spanwise_cl, history) -> None:  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from flexwing_ros.core.aero import UnsteadyVLM

    sol = UnsteadyVLM(cfg)
    wake = sol.initialize(grid, v_inf, steady=False).wake_grid
    if cfg.far_wake == "horseshoe":
        wake = wake[:-1]  # the far row reaches 10^4 chords: not drawn
    fig, (top, side) = plt.subplots(2, 1, figsize=(8, 7))
    for g, colour, lw in ((grid, "k", 0.8), (wake[:: max(1, len(wake) // 40)], "0.6", 0.4)):
        for row in g:
            top.plot(row[:, 0], row[:, 1], colour, lw=lw)
        for col in g.transpose(1, 0, 2):
            top.plot(col[:, 0], col[:, 1], colour, lw=lw)
    top.set_xlabel("X, span (m)")
    top.set_ylabel("Y, downstream (m)")
    top.set_title("lattice (black) and fixed wake (grey, every few rows), frame B")
    top.invert_yaxis()
    side.plot(grid[:, 0, 1], grid[:, 0, 2], "k.-", label="root chord")
    side.plot(wake[:, 0, 1], wake[:, 0, 2], "0.6", label="wake")
    side.set_xlabel("Y (m)")
    side.set_ylabel("Z (m)")
    side.legend()
    fig.tight_layout()
    fig.savefig(directory / "aero_lattice.png", dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(stations, spanwise_cl, "o-")
    ax.set_xlabel("span station X (m)")
    ax.set_ylabel("sectional lift coefficient")
    ax.set_title("steady spanwise loading")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(directory / "aero_spanwise_cl.png", dpi=120)
    plt.close(fig)
    if history is not None:
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(history["t"], history["CL"])
        ax.set_xlabel("t (s)")
        ax.set_ylabel("CL")
        ax.set_title("impulsive start")
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        fig.savefig(directory / "aero_unsteady_cl.png", dpi=120)
        plt.close(fig)
