"""Speed of the strain-based beam. Prints figures; asserts nothing.

* static tip-load sweep: 25 elements, 16 load levels to PL^2/EI = 1.2 (the paper's Fig. 13 case),
  time per level and iterations;
* one dynamic step (Newmark + Newton) at 16 and 25 elements: iterations and time;
* scaling of one model evaluation and one dynamic step with the element count 8..128, with the
  fitted exponent t ~ N^p;
* the structure node's half of a coupled step: ``StructurePart.step`` on the
  config/meng2021.yaml beam (64 DOFs) and on SHARPy's flexible wing (32 elements, six strains,
  192 DOFs) under held follower loads and gravity, the whole step compiled (``core/beam/_step.py``)
  against the numpy reference, with the nodal kinematics the node publishes, and one evaluation
  with and without the mass matrix.

Targets on the 2-core machine: < 5 ms per static load level at 25 elements, < 2 ms per dynamic
step at 16 elements. Times are process CPU times (``time.process_time``, BLAS single-threaded), so
that other jobs sharing the machine do not inflate them; ``--wall`` reports wall-clock times.
Run: ``.venv/bin/python benchmarks/bench_beam.py [--numpy] [--wall]``.
"""

from __future__ import annotations

import os

# The matrices here are small (n <= 512): multi-threaded BLAS only adds synchronisation, and on a
# shared 2-core machine it makes timings erratic. Set before numpy loads BLAS.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from flexwing_ros.core.beam import BeamLoads, BeamSections, NewmarkIntegrator, StaticSolver, StrainBeam  # noqa: E402
from flexwing_ros.core.beam import kinematics as kin  # noqa: E402

E, B, H, L = 210e9, 0.035, 0.0015, 0.9


def ruler(n: int) -> StrainBeam:
    """The paper's steel ruler with EA active and rigid shear: 4 DOFs per element."""
    m = 7750 * B * H
    return StrainBeam(BeamSections.uniform(
        L, n, EA=E * B * H, GA2=None, GA3=None, GJ=E / 2.6 * B * H**3 / 3, EI2=E * B * H**3 / 12,
        EI3=E * H * B**3 / 12, mass=m, inertia=(m * (B**2 + H**2) / 12, m * H**2 / 12, m * B**2 / 12),
    ))


clock = time.process_time


def best_of(f, repeat: int = 5, number: int = 1) -> float:  # type: ignore[no-untyped-def]
    best = np.inf
    for _ in range(repeat):
        t = clock()
        for _ in range(number):
            f()
        best = min(best, (clock() - t) / number)
    return best


def static_sweep() -> None:
    n = 25
    beam = ruler(n)
    solver = StaticSolver(beam)
    loads = BeamLoads.tip(n, force=[0.0, 0.0, 3.0])
    solver.solve(loads, steps=2)  # warm-up (compilation)
    t = clock()
    res = solver.solve(loads, steps=16)
    dt = clock() - t
    its = [s.iterations for s in res.load_steps]
    print(f"static sweep, {n} elements ({beam.n_dof} DOFs), 16 levels to 3 N: "
          f"{1e3 * dt / 16:.2f} ms per level, iterations per level {its}, "
          f"{res.factorizations} factorization (target < 5 ms per level)")
    t = clock()
    res1 = solver.solve(loads, steps=1)
    print(f"  the same load in one level: {1e3 * (clock() - t):.2f} ms, {res1.iterations} iterations")


def dynamic_step(n: int, steps: int = 200) -> tuple[float, float]:
    beam = ruler(n)
    integ = NewmarkIntegrator(beam)
    st = integ.initial_state(np.zeros(beam.n_dof))
    dt = 0.002
    # Warm up, then a sinusoidal tip force of 1 N at 1 Hz (the paper's Figs. 15-16 case).
    for k in range(5):
        st = integ.step(st, dt, BeamLoads.tip(n, force=[0, 0, np.sin(2 * np.pi * (k + 1) * dt)])).state
    its = []
    t = clock()
    for _ in range(steps):
        r = integ.step(st, dt, BeamLoads.tip(n, force=[0, 0, np.sin(2 * np.pi * st.t + 2 * np.pi * dt)]))
        st = r.state
        its.append(r.iterations)
    return (clock() - t) / steps, float(np.mean(its))


def scaling() -> None:
    ns = np.array([8, 16, 32, 64, 128])
    t_eval, t_step = [], []
    for n in ns:
        beam = ruler(int(n))
        rng = np.random.default_rng(0)
        q, qd, qdd = (1e-2 * rng.normal(size=beam.n_dof) for _ in range(3))
        loads = BeamLoads.tip(int(n), force=[0, 0, 1.0])
        beam.evaluate(q, qd, qdd, loads, mass_matrix=True)
        t_eval.append(best_of(lambda b=beam, x=(q, qd, qdd), f=loads: b.evaluate(*x, f), number=20))
        t_step.append(dynamic_step(int(n), steps=40 if n > 32 else 100)[0])
    pe = np.polyfit(np.log(ns), np.log(t_eval), 1)[0]
    ps = np.polyfit(np.log(ns), np.log(t_step), 1)[0]
    print("scaling with element count (residual evaluation / full dynamic step):")
    for n, a, b in zip(ns, t_eval, t_step, strict=True):
        print(f"  N = {n:4d}: {1e3 * a:7.3f} ms / {1e3 * b:7.3f} ms")
    print(f"  fitted exponent: evaluation N^{pe:.2f}, dynamic step N^{ps:.2f}")
    print("  (at large N the step is dominated by the mass matrix, O(N^3): n^2 entries from 3N stations)")


def compiled_vs_numpy() -> None:
    """Ratio of the numpy reference to the compiled kernels (one evaluation, one step, N = 16)."""
    if not kin._kernels.AVAILABLE:
        print("compiled kernels unavailable (numba not installed)")
        return
    beam = ruler(16)
    rng = np.random.default_rng(0)
    q, qd, qdd = (1e-2 * rng.normal(size=beam.n_dof) for _ in range(3))
    loads = BeamLoads.tip(16, force=[0, 0, 1.0])
    out = {}
    for flag in (True, False):
        kin.USE_COMPILED = flag
        beam.evaluate(q, qd, qdd, loads, mass_matrix=True)
        out[flag] = (best_of(lambda: beam.evaluate(q, qd, qdd, loads), number=20), dynamic_step(16, 50)[0])
    kin.USE_COMPILED = True
    print(f"numpy reference / compiled, 16 elements: evaluation {1e3 * out[False][0]:.3f} / {1e3 * out[True][0]:.3f} ms "
          f"(x{out[False][0] / out[True][0]:.1f}), dynamic step {1e3 * out[False][1]:.2f} / {1e3 * out[True][1]:.2f} ms "
          f"(x{out[False][1] / out[True][1]:.1f})")


def _meng_part():  # type: ignore[no-untyped-def]
    from pathlib import Path

    from flexwing_ros.assembly.structure import structural_model
    from flexwing_ros.config import load_config

    s = structural_model(load_config(Path(__file__).resolve().parents[1] / "config" / "meng2021.yaml"))
    return s.beam, s.structure_part()


def _sharpy_part():  # type: ignore[no-untyped-def]
    from flexwing_ros.core.aeroelastic.coupling import StructurePart
    from flexwing_ros.core.beam import PointMass

    m = 0.5569
    beam = StrainBeam(BeamSections.uniform(
        0.9, 32, EA=1.1025e7, GA2=3.544e6, GA3=3.544e6, GJ=3.103, EI2=2.067, EI3=1125.5, mass=m,
        inertia=(m * 0.1**2 / 12, 1e-6, m * 0.1**2 / 12), point_masses=(PointMass(0.9, 0.062),),
    ))
    return beam, StructurePart(beam, None, np.array([0.0, 0.0, -9.81]))


def structure_step() -> None:
    """StructurePart.step (+ the nodal kinematics to publish) compiled whole vs the numpy reference."""
    from flexwing_ros.core.aeroelastic.coupling import AeroLoads

    print("structure node's half of a coupled step, held follower loads + gravity (target <= 0.30 ms on meng2021):")
    flags = (True, False) if kin._kernels.AVAILABLE else (False,)
    for name, make, dt in (("meng2021 (16 el, 64 DOFs)", _meng_part, 0.002),
                           ("SHARPy wing (32 el, 192 DOFs)", _sharpy_part, 0.9 / 32 / 14.0)):
        beam, part = make()
        nn = beam.n_elements + 1
        # The tunnel's regime: from the static equilibrium under lift and gravity, loads varying
        # by 10 % at 2 Hz (a gust), so that most steps take one Newton iteration.
        lift = np.zeros((nn, 3))
        lift[:, 2] = 0.5 / nn  # 0.5 N of lift spread over the nodes, following the sections
        gravity = BeamLoads(gravity=part.gravity)
        q_eq = StaticSolver(beam).solve(BeamLoads(follower_forces=lift) + gravity, steps=4).q
        rot = beam.kinematics(q_eq).rotations

        def loads_at(t: float) -> AeroLoads:
            f = lift * (1.0 + 0.1 * np.sin(4 * np.pi * t))
            return AeroLoads(t, np.einsum("kij,kj->ki", rot, f), np.zeros((nn, 3)), rot, 0.0, 0.0, np.zeros(3))

        row = []
        # compiled with the iteration matrix built every step (hold_rate 0: as before the held
        # factor) and held across steps (the default), then the numpy reference (held)
        hold = part.integrator.hold_rate
        runs = [(True, 0.0), (True, hold), (False, hold)] if len(flags) == 2 else [(False, hold)]
        for flag, rate in runs:
            kin.USE_COMPILED = flag
            part.integrator.hold_rate = rate
            st = part.initial_state(q_eq, None, loads_at(0.0))
            for _ in range(5):  # warm-up (compilation)
                st = part.step(st, loads_at(st.t), dt).state
            its: list[int] = []
            state = [st]
            loads = loads_at(st.t)

            def one() -> None:
                r = part.step(state[0], loads_at(state[0].t), dt)
                k = r.kinematics if r.kinematics is not None else beam.kinematics(r.state.q, r.state.qd, r.state.qdd)
                assert k is not None
                state[0] = r.state
                its.append(r.iterations)

            f0 = part.integrator.factorizations
            t_step = best_of(one, repeat=5, number=100 if flag else 10)
            per_step = (part.integrator.factorizations - f0) / len(its)
            bl = loads.beam_loads(part.gravity)
            q, qd, qdd = st.q, st.qd, st.qdd
            t_res = best_of(lambda: beam.evaluate(q, qd, qdd, bl), number=100 if flag else 10)
            t_mass = best_of(lambda: beam.evaluate(q, qd, qdd, bl, mass_matrix=True), number=100 if flag else 10)
            row.append((t_step, float(np.mean(its)), t_res, t_mass))
            label = ("compiled, factor every step" if rate == 0.0 else "compiled, factor held") if flag else "numpy, factor held"
            print(f"  {name}, {label}: step + kinematics {1e3 * t_step:.3f} ms ({row[-1][1]:.2f} Newton iterations, "
                  f"{per_step:.3f} factorizations per step), evaluate {1e3 * t_res:.3f} ms, "
                  f"with mass matrix {1e3 * t_mass:.3f} ms")
        part.integrator.hold_rate = hold
        if len(row) == 3:
            print(f"    factor every step / held: x{row[0][0] / row[1][0]:.2f}; numpy / compiled (held): step "
                  f"x{row[2][0] / row[1][0]:.1f}, evaluate x{row[2][2] / row[1][2]:.1f}, "
                  f"with mass matrix x{row[2][3] / row[1][3]:.1f}")
    kin.USE_COMPILED = kin._kernels.AVAILABLE


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--numpy", action="store_true", help="use the numpy reference kernels, not numba")
    ap.add_argument("--wall", action="store_true", help="wall-clock instead of process CPU time")
    ap.add_argument("--structure", action="store_true", help="only the structure step figures")
    args = ap.parse_args()
    global clock
    if args.wall:
        clock = time.perf_counter
    if args.numpy:
        kin.USE_COMPILED = False
    print(f"kernels: {'compiled (numba)' if kin.USE_COMPILED else 'numpy reference'}; "
          f"{'wall-clock' if args.wall else 'process CPU'} times; load {os.getloadavg()[0]:.2f}")
    if args.structure:
        structure_step()
        return
    static_sweep()
    for n in (16, 25):
        t, it = dynamic_step(n)
        print(f"dynamic step, {n} elements ({4 * n} DOFs), dt = 2 ms: {1e3 * t:.2f} ms, "
              f"{it:.2f} Newton iterations on average" + (" (target < 2 ms)" if n == 16 else ""))
    scaling()
    if not args.numpy:
        compiled_vs_numpy()
    structure_step()


if __name__ == "__main__":
    main()
