"""Coupled-step cost of the meng2021 gust case and the real-time factor (printed, never asserted).

Usage: ``python benchmarks/bench_aeroelastic.py [CONFIG] [--steps N] [--flutter-json FILE]``

Prints the wall time per coupled step broken down into structure (Newmark-Newton), aero (UVLM
step and load transfer) and mapping (beam kinematics to the lattice), the real-time factor
(simulated seconds per wall second) at the config's dt, and, when given the JSON of a finished
``flexwing analyze flutter`` run, the wall time of that whole nonlinear flutter search.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from flexwing_ros.assembly import gust_amplitude  # noqa: E402
from flexwing_ros.assembly import build_model  # noqa: E402
from flexwing_ros.config import load_config  # noqa: E402
from flexwing_ros.core.aero import SinusoidalGust  # noqa: E402
from flexwing_ros.core.aeroelastic import CoupledStepper, solve_static_aero  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default=str(ROOT / "config" / "meng2021.yaml"))
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--flutter-json", type=Path, default=None)
    args = ap.parse_args()
    cfg = load_config(args.config)
    model = build_model(cfg)
    speed = cfg.tunnel.speed if cfg.tunnel is not None and cfg.tunnel.speed else 14.0
    f = cfg.gust.frequency_hz if cfg.gust is not None else 2.0
    try:
        w = gust_amplitude(cfg, speed, f)
    except Exception:  # noqa: BLE001 - the rig's blade model may be absent: use a nominal gust
        w = 0.5
    dt = cfg.run.dt
    t0 = time.perf_counter()
    static = solve_static_aero(model, speed)
    t_static = time.perf_counter() - t0
    gust = SinusoidalGust(amplitude=w, frequency_hz=f, convection_speed=speed, reference_y=float(model.layout.xi[0]),
                          start_time=0.0)
    st = CoupledStepper(model, speed, dt, gust=gust)
    s = st.initial_state(static.q)
    for _ in range(5):  # warm-up (JIT compilation of the kernels, caches)
        s = st.step(s).state
    tot = {"structure": 0.0, "aero": 0.0, "mapping": 0.0}
    newton = 0
    t0 = time.perf_counter()
    for _ in range(args.steps):
        out = st.step(s)
        s = out.state
        newton += out.newton_iterations
        for k, v in out.timings.items():
            tot[k] += v
    wall = time.perf_counter() - t0
    n = args.steps
    per = wall / n
    m, nn = model.layout.xi.size - 1, model.beam.n_elements
    wake_rows = s.aero.gamma_wake.shape[0]
    print(f"meng2021 gust case: {cfg.name}, {speed:g} m/s, {f:g} Hz gust of {w:.3f} m/s, dt = {dt:g} s")
    print(f"  beam: {nn} elements, {model.beam.n_dof} DOF; lattice {m} x {nn} panels, wake {wake_rows} rows")
    print(f"  static aeroelastic equilibrium: {t_static * 1e3:.0f} ms ({static.iterations} iterations)")
    print(f"  per coupled step: {per * 1e3:.2f} ms  (structure {tot['structure'] / n * 1e3:.2f} ms, "
          f"aero {tot['aero'] / n * 1e3:.2f} ms, mapping {tot['mapping'] / n * 1e3:.3f} ms, "
          f"other {(wall - sum(tot.values())) / n * 1e3:.3f} ms)")
    print(f"  shares: structure {tot['structure'] / wall:.0%}, aero {tot['aero'] / wall:.0%}, "
          f"mapping {tot['mapping'] / wall:.1%}; Newton iterations per step {newton / n:.2f}")
    print(f"  real-time factor: {dt / per:.3f} (simulated s per wall s)")
    if args.flutter_json is not None and args.flutter_json.exists():
        doc = json.loads(args.flutter_json.read_text())
        wt = doc.get("search_wall_time", doc.get("wall_time", math.nan))
        print(f"  nonlinear flutter search ({len(doc['probes'])} probes, {doc['settings']['duration']:g} s each): "
              f"{wt:.0f} s wall = {wt / 60:.1f} min")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
