"""The linearized coupled step (analyze flutter-linear --method state-space): the cost of its
Jacobian and eigenvalues against one plain step (printed, never asserted). A plain step continues
its trajectory and holds the Newton factor; each F(x) of the Jacobian starts afresh from a
perturbed state, so it factorizes, and is dearer.

Run: .venv/bin/python benchmarks/bench_step_map.py [--dt 0.002 0.001]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from flexwing_ros.assembly import build_model
from flexwing_ros.config import load_config
from flexwing_ros.core.aeroelastic import CoupledStepper, solve_static_aero
from flexwing_ros.core.aeroelastic.step_map import StepMap, discrete_modes

CONFIG = Path(__file__).resolve().parents[1] / "config" / "meng2021.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, nargs="+", default=[0.004, 0.002, 0.001])
    ap.add_argument("--speed", type=float, default=18.0)
    args = ap.parse_args()
    model = build_model(load_config(CONFIG))
    static = solve_static_aero(model, args.speed, tol=1e-11)
    print(f"meng2021 at {args.speed:g} m/s, 3 sub-iterations (one core)")
    print("   dt ms  states  step ms  F(x) ms  Jacobian s  eig s  F(x)/step  Jacobian/(2 n F)")
    for dt in args.dt:
        plain = CoupledStepper(model, args.speed, dt, subiterations=3)
        state = plain.initial_state(static.q)
        for _ in range(5):  # warm: the kernels' first calls and the held Newton factor
            state = plain.step(state).state
        t0 = time.perf_counter()
        for _ in range(50):
            state = plain.step(state).state
        step = (time.perf_counter() - t0) / 50
        stepper = CoupledStepper(model, args.speed, dt, subiterations=3)
        sm = StepMap(stepper, stepper.initial_state(static.q))
        t0 = time.perf_counter()
        for _ in range(20):
            sm(sm.x0)
        f = (time.perf_counter() - t0) / 20
        t0 = time.perf_counter()
        J = sm.jacobian()
        t1 = time.perf_counter()
        discrete_modes(J, sm)
        t2 = time.perf_counter()
        n = sm.layout.size
        print(f"  {dt * 1e3:6.2f}  {n:6d}  {step * 1e3:7.2f}  {f * 1e3:7.2f}  {t1 - t0:10.1f}  {t2 - t1:5.1f}  "
              f"{f / step:9.2f}  {(t1 - t0) / (2 * n * f):16.2f}")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
