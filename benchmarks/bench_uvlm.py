"""UVLM speed figures (printed, never asserted):
python benchmarks/bench_uvlm.py [--quick] [--wall] [--step] [--part].

1. influence-matrix build + LU factorization versus panel count, numpy and numba kernels;
2. one unsteady step versus wake length for the paper-sized lattices, geometry held (rigid wing:
   cached factorization and wake matrix) and deforming (the aeroelastic case: everything rebuilt),
   on the reference engine and the compiled step;
3. Biot-Savart throughput (segment-point interactions per second) of the loop the compiled step
   runs on the wake (core/aero/_step.py lattice_velocity, on unrelated segments and on a wake-like
   lattice; the older per-point kernel beside it),
   and the share of this machine's limit it reaches. The limit: the best double-precision flop
   rate a tight compiled loop reaches on one core (``peak_flops``: numba, fastmath, a degree-32
   Horner recurrence (contraction only, so it cannot be folded) evaluated for 4 and for 8
   independent arguments per element, the faster of the two over a 1024-element array
   that stays in L1, so it is all fused multiply-adds, vectorized and interleaved; 2 flops per
   FMA; best of several runs), divided by the flops of one interaction
   (:data:`FLOPS_PER_INTERACTION`, counting each square root and the division as one flop, though
   each costs several FMA slots: the limit is optimistic, the ratio conservative). The step's
   kernels are serial, so the limit is one core's;
4. AeroPart.solve per coupled step (mapping Eq. 56, UVLM step, Eq. 55 loads, transfer Eqs.
   57-58) on a deforming wing, compiled vs reference in one run: the default config
   (config/meng2021.yaml, with its sinusoidal gust) and SHARPy's cantilever lattices 4 x 32 and
   8 x 32 (0.9 m x 0.1 m, 10-chord wake, dt = c / (M V), 14 m/s, no gust).
"""

from __future__ import annotations

import math
import os
import sys
import time

import numpy as np

from flexwing_ros.core.aero import (
    HAVE_NUMBA,
    UnsteadyVLM,
    UVLMConfig,
    rectangular_grid,
    segment_velocity_numba,
    segment_velocity_numpy,
)
from flexwing_ros.core.aero.lattice import VortexLattice
from flexwing_ros.core.aero.solver import _Engine

QUICK = "--quick" in sys.argv
STEP_ONLY = "--step" in sys.argv
KERNELS = ["numpy"] + (["numba"] if HAVE_NUMBA else [])
SPAN, CHORD, SPEED = 0.9, 0.1, 14.0  # the paper's wing (config/meng2021.yaml) at the gust-test speed
#: Flops of one segment-point interaction computed from scratch: r1, r2, r0 (9), the cross
#: product (9), |r1 x r2|^2, |r1|^2, |r2|^2, |r0|^2 and the cut-off product (21), two square roots
#: (2), two dot products (10), the numerator (3), the denominator (3), one division (1), the
#: strength (1), the three accumulations (6): 65.
FLOPS_PER_INTERACTION = 65


#: "cpu" (default): process CPU time, which a busy shared machine inflates far less than wall
#: time (time slices spent waiting for a core are not counted); "--wall" switches to wall time.
CLOCK = time.perf_counter if "--wall" in sys.argv else time.process_time


def best_of(fn, repeat: int = 5, number: int = 1) -> float:
    """Best mean time of ``number`` calls over ``repeat`` trials, s (clock: :data:`CLOCK`)."""
    best = math.inf
    for _ in range(repeat):
        t0 = CLOCK()
        for _ in range(number):
            fn()
        best = min(best, (CLOCK() - t0) / number)
    return best


def wing(m: int, n: int) -> np.ndarray:
    return rectangular_grid(SPAN, CHORD, m, n, elastic_axis=0.5, alpha=math.radians(3.0))


def bench_influence() -> None:
    print("\n1. influence matrix build + LU factorization (bound lattice, no mirror)")
    print(f"{'M x N':>9} {'panels':>7} " + " ".join(f"{k + ' ms':>11}" for k in KERNELS))
    sizes = [(4, 8), (4, 16), (8, 16), (8, 32)] + ([] if QUICK else [(16, 32), (16, 64)])
    for m, n in sizes:
        lat = VortexLattice.from_grid(wing(m, n))
        row = []
        for kernel in KERNELS:
            eng = _Engine(UVLMConfig(kernel=kernel))

            def build(eng=eng):
                eng._key = None  # force the rebuild
                eng.system(lat, None, 1e-4)

            build()  # compile / warm
            row.append(best_of(build, repeat=3, number=3) * 1e3)
        print(f"{m:>4} x {n:<3} {m * n:>7} " + " ".join(f"{t:>11.3f}" for t in row))


def bench_step() -> None:
    print("\n2. one unsteady step (dt = chord panel / V), paper wing 0.9 m x 0.1 m at 14 m/s")
    print(f"{'M x N':>7} {'wake c':>7} {'rows':>5} {'kernel':>7} {'step':>9} {'merge':>6} {'held ms':>9} {'deforming ms':>13}")
    for m, n in [(4, 16), (8, 16)]:
        g0 = wing(m, n)
        for wake in (10.0, 20.0) if QUICK else (5.0, 10.0, 20.0, 40.0):
            variants = [("numpy", "reference", 0.0)]
            if HAVE_NUMBA:
                variants += [("numba", sk, r) for r in (0.0, 0.25) for sk in ("reference", "compiled")]
            for kernel, step_kernel, merge in variants:
                sol = UnsteadyVLM(UVLMConfig(kernel=kernel, wake_length_chords=wake, wake_merge_ratio=merge,
                                             step_kernel=step_kernel))
                st0 = sol.initialize(g0, np.array([0.0, SPEED, 0.0]))
                rows = st0.gamma_wake.shape[0] - 1
                gv = np.zeros_like(g0)
                state = [st0]

                def held():
                    state[0], _ = sol.step(state[0], g0, gv)

                grids = [g0 + 1e-4 * k * np.array([0.0, 0.0, 1.0]) * (g0[..., :1] / SPAN) ** 2 for k in range(8)]
                counter = [0]

                def deforming():
                    counter[0] += 1
                    state[0], _ = sol.step(state[0], grids[counter[0] % 8], gv)

                held()
                held()
                t_held = best_of(held, repeat=5, number=20)
                deforming()
                t_def = best_of(deforming, repeat=5, number=10)
                mark = "  <= 2 ms" if t_def <= 2e-3 else ""
                print(f"{m:>3} x {n:<3} {wake:>7.0f} {rows:>5} {kernel:>7} {step_kernel:>9} {merge:>6.2f} {t_held * 1e3:>9.3f}"
                      f" {t_def * 1e3:>13.3f}{mark}")


def machine_flops() -> float:
    """Measured double-precision flop rate of a large matrix product (all cores, BLAS), flop/s."""
    a = np.random.default_rng(0).normal(size=(1500, 1500))
    a @ a
    t = best_of(lambda: a @ a, repeat=3)
    return 2.0 * 1500**3 / t


if HAVE_NUMBA:
    from flexwing_ros.core._backend import njit

    @njit(cache=True, fastmath={"contract"}, error_model="numpy")
    def _horner4(x, out, reps, c, d):  # type: ignore[no-untyped-def]
        # Four independent degree-32 Horner chains per element (128 FMAs per element per rep).
        # Contraction only: no reassociation, so the compiler cannot fold the chains.
        for _ in range(reps):
            for i in range(x.shape[0]):
                xi = x[i]
                a0, a1, a2, a3 = xi, xi + 1.0, xi + 2.0, xi + 3.0
                for _k in range(32):
                    a0 = a0 * c + d
                    a1 = a1 * c + d
                    a2 = a2 * c + d
                    a3 = a3 * c + d
                out[i] = (a0 + a1) + (a2 + a3)
        return out

    @njit(cache=True, fastmath={"contract"}, error_model="numpy")
    def _horner8(x, out, reps, c, d):  # type: ignore[no-untyped-def]
        # Eight chains (256 FMAs per element per rep): more independent work to hide the latency.
        for _ in range(reps):
            for i in range(x.shape[0]):
                xi = x[i]
                a0, a1, a2, a3 = xi, xi + 1.0, xi + 2.0, xi + 3.0
                a4, a5, a6, a7 = xi + 4.0, xi + 5.0, xi + 6.0, xi + 7.0
                for _k in range(32):
                    a0 = a0 * c + d
                    a1 = a1 * c + d
                    a2 = a2 * c + d
                    a3 = a3 * c + d
                    a4 = a4 * c + d
                    a5 = a5 * c + d
                    a6 = a6 * c + d
                    a7 = a7 * c + d
                out[i] = ((a0 + a1) + (a2 + a3)) + ((a4 + a5) + (a6 + a7))
        return out


def peak_flops() -> float:
    """Best flop rate of the compiled FMA loops on one core (module doc, 3.), flop/s."""
    if not HAVE_NUMBA:
        return float("nan")
    x = np.random.default_rng(0).uniform(size=1024)
    out = np.empty_like(x)
    reps = 200
    best = 0.0
    for fn, chains in ((_horner4, 4), (_horner8, 8)):
        fn(x, out, 1, 0.999, 1e-3)
        t = best_of(lambda fn=fn: fn(x, out, reps, 0.999, 1e-3), repeat=7)
        best = max(best, 2.0 * chains * 32 * x.shape[0] * reps / t)
    return best


def bench_throughput() -> None:
    print("\n3. Biot-Savart throughput (segment-point interactions per second, one core)")
    rng = np.random.default_rng(1)
    p, s = 64, 5000
    pts = rng.normal(size=(p, 3))
    a = rng.normal(size=(s, 3)) + 5.0
    b = a + rng.normal(scale=0.1, size=(s, 3))
    g = rng.normal(size=s)
    peak = peak_flops()
    limit = peak / FLOPS_PER_INTERACTION
    print(f"machine: {os.cpu_count()} cores; compiled FMA loop, one core: {peak / 1e9:.1f} GFLOP/s"
          f" (BLAS matrix product, all cores: {machine_flops() / 1e9:.1f} GFLOP/s)")
    print(f"limit: {limit / 1e6:.0f} M interactions/s at {FLOPS_PER_INTERACTION} flops each")
    rows = [("numpy reference", lambda: segment_velocity_numpy(pts, a, b, g, 1e-6))]
    if HAVE_NUMBA:
        from flexwing_ros.core.aero import _step

        pt = np.ascontiguousarray(pts.T)
        v = np.zeros((3, p))
        # Unrelated segments: every end its own vertex (nothing shared).
        verts = np.ascontiguousarray(np.concatenate([a, b]).T)
        ia, ib = np.arange(s), np.arange(s, 2 * s)
        dist = np.empty((2 * s, p))
        rows.append(("older kernel (per point)", s, lambda: segment_velocity_numba(pts, a, b, g, 1e-6)))
        rows.append(("step, unrelated segments", s, lambda: _step.lattice_velocity(pt, verts, 2 * s, ia, ib, g, s,
                                                                                   1e-12, dist, v)))
        # A ring lattice like the merged wake (40 rows x 32 strips): each vertex shared by up to 4 segments.
        lw, lv, la, lb, lg = _wake_lattice(40, 32, rng)
        ldist = np.empty((lv.shape[1], p))
        rows.append(("step, wake lattice", la.shape[0], lambda: _step.lattice_velocity(
            pt, lv, lv.shape[1], la, lb, lg, la.shape[0], 1e-12, ldist, v)))
    for row in rows:
        name, n_seg, fn = row if len(row) == 3 else (row[0], s, row[1])
        fn()
        t = best_of(fn, repeat=7)
        rate = p * n_seg / t
        print(f"{name:>26}: {rate / 1e6:8.1f} M interactions/s  ({100 * rate / limit:5.1f} % of the limit)")
    print("  (the step's kernels share work: each segment's own terms once per segment and each vertex's"
          " distance once per point, so a lattice interaction costs ~39 flops after them, not 65)")


def _wake_lattice(rows: int, strips: int, rng: np.random.Generator):
    """Vertices (3, V) and segments (vertex indices, circulations) of a flat ring lattice 0.9 m wide
    behind a wing at y = 0.1..0.1 + rows * 0.03 m, in the solve kernel's order."""
    n1 = strips + 1
    x, y = np.meshgrid(np.linspace(0.0, SPAN, n1), 0.1 + 0.03 * np.arange(rows + 1))
    verts = np.ascontiguousarray(np.stack([x.ravel(), y.ravel(), np.full(x.size, 0.005)]))
    ends = [(r * n1 + j + 1, r * n1 + j) for r in range(rows + 1) for j in range(strips)]
    ends += [(r * n1 + j, (r + 1) * n1 + j) for r in range(rows) for j in range(n1)]
    e = np.array(ends)
    return rows, verts, np.ascontiguousarray(e[:, 0]), np.ascontiguousarray(e[:, 1]), rng.normal(size=len(ends))


def _kinematics(node_s: np.ndarray, t: float):
    """A bending, twisting wing (2 Hz): nodal kinematics in frame B."""
    from flexwing_ros.core.aeroelastic.coupling import WingKinematics

    x = node_s / node_s[-1]
    w = 2.0 * math.pi * 2.0
    pos = np.zeros((len(node_s), 3))
    pos[:, 0] = node_s
    pos[:, 2] = 0.02 * math.sin(w * t) * x**2
    vel = np.zeros_like(pos)
    vel[:, 2] = 0.02 * w * math.cos(w * t) * x**2
    th = math.radians(3.0) + 0.02 * math.sin(w * t) * x
    rot = np.zeros((len(node_s), 3, 3))
    rot[:, 0, 0] = 1.0
    rot[:, 1, 1], rot[:, 2, 1], rot[:, 1, 2], rot[:, 2, 2] = np.cos(th), np.sin(th), -np.sin(th), np.cos(th)
    om = np.zeros_like(pos)
    om[:, 0] = 0.02 * w * math.cos(w * t) * x
    return WingKinematics(t, pos, rot, vel, om)


def _part_step(layout, node_s, uvlm, dt: float, gust, steps: int) -> tuple[float, object]:
    from flexwing_ros.core.aeroelastic.coupling import AeroPart

    part = AeroPart(layout, node_s, uvlm, np.array([0.0, SPEED, 0.0]))
    kins = [_kinematics(node_s, k * dt) for k in range(steps + 1)]
    st0, _ = part.initialize(kins[0], dt)
    state = [st0]

    def run() -> None:
        s = st0
        for k in range(1, steps + 1):
            s, _ = part.solve(s, kins[k], gust)
        state[0] = s

    run()  # compile / warm
    return best_of(run, repeat=3 if QUICK else 5) / steps, part


def bench_aero_part() -> None:
    from dataclasses import replace

    from flexwing_ros.assembly.aeroelastic import build_model
    from flexwing_ros.config import load_config
    from flexwing_ros.core.aero import SinusoidalGust
    from flexwing_ros.core.aeroelastic.mapping import ChordwiseLayout

    print("\n4. AeroPart.solve per coupled step, deforming wing (compiled vs reference, one run)")
    print(f"{'case':>28} {'bound':>6} {'wake rows':>9} {'reference ms':>13} {'compiled ms':>12} {'speed-up':>9}"
          f" {'inversions':>10}")
    root = os.path.join(os.path.dirname(__file__), "..", "config", "meng2021.yaml")
    cfg = load_config(root)
    model = build_model(cfg)
    gust = SinusoidalGust(0.5, cfg.gust.frequency_hz, cfg.tunnel.speed, reference_y=-0.05)
    cases = [("default (meng2021, gust)", model.layout, model.node_s, model.uvlm, cfg.run.dt, gust, 100)]
    for m in (4, 8):
        uv = UVLMConfig(wake_length_chords=10.0, reference_chord=CHORD, reference_area=CHORD * SPAN)
        cases.append((f"SHARPy {m} x 32, 10 c wake", ChordwiseLayout.uniform(CHORD, 0.5, m),
                      np.linspace(0.0, SPAN, 33), uv, CHORD / (m * SPEED), None, 40))
    for name, lay, node_s, uv, dt, g, steps in cases:
        times = {}
        for sk in ("reference", "compiled"):
            if sk == "compiled" and not HAVE_NUMBA:
                times[sk] = (float("nan"), None)
                continue
            times[sk] = _part_step(lay, node_s, replace(uv, step_kernel=sk), dt, g, steps)
        t_ref, part = times["reference"]
        t_c, part_c = times["compiled"]
        m, n = part.layout.xi.shape[0] - 1, len(node_s) - 1
        rows = part.unsteady.initialize(part.grid(_kinematics(node_s, 0.0))[0], part.freestream, dt=dt).gamma_wake.shape[0]
        inv = "-" if part_c is None else f"{part_c.unsteady.factorizations}/{part_c.unsteady.compiled_solves}"
        print(f"{name:>28} {m * n:>6} {rows:>9} {t_ref * 1e3:>13.3f} {t_c * 1e3:>12.3f} {t_ref / t_c:>8.2f}x {inv:>10}")


if __name__ == "__main__":
    from flexwing_ros.blas import limit_blas_threads

    limit_blas_threads(1)  # as every solver process runs (run.blas_threads): no spinning BLAS threads
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"numba available: {HAVE_NUMBA}; load average {load:.1f} on {os.cpu_count()} cores;"
          f" times are {'wall' if CLOCK is time.perf_counter else 'process CPU'} seconds (best of several);"
          " BLAS limited to 1 thread")
    if "--part" in sys.argv:
        bench_aero_part()
        sys.exit(0)
    if not STEP_ONLY:
        bench_influence()
    bench_step()
    if not STEP_ONLY:
        bench_throughput()
        bench_aero_part()
