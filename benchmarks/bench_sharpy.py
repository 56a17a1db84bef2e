"""SHARPy's flexible cantilever: flexwing's coupled step timed beside SHARPy 2.4's, in one run.

Usage::

    python benchmarks/bench_sharpy.py [--steps N] [--sharpy-steps N] [--panels 4 8]
        [--sharpy-python PATH | --no-sharpy] [--baseline REV] [--json FILE]

The wing (benchmarks/sharpy_wing.yaml): 0.9 m span, 0.10 m chord, 32 elements, EA
1.1025e7, GA 3.544e6 (both shear directions), GJ 3.103, EI 2.067 / 1125.5, 0.5569 kg/m, a 62 g
tip mass, a 10-chord wake, 14 m/s, 3 deg, gravity along the span, dt = (c / M) / V for M = 4 and
8 chordwise panels (4x32 and 8x32 lattices, 40 and 80 wake rows).

What is timed, each in its own subprocess with one BLAS/OpenMP thread (OPENBLAS_NUM_THREADS=1 and
friends; SHARPy's UVLM with ``num_cores`` 1), so every figure is a one-core figure:

* flexwing (the work tree): ``CoupledStepper.step`` -- the path ``flexwing analyze`` uses --
  from the static aeroelastic equilibrium, ``--steps`` steps after ``--warmup`` (JIT compile,
  caches); median and mean ms per step. Run twice: with the config's far-wake merging (the
  default, ``aero.wake_merge_ratio``) and with ``wake_merge_ratio: 0`` (every wake row evaluated,
  like SHARPy).
* ``--baseline REV``: the same measurement on REV (e.g. fbdd1b4) checked out in a temporary git
  worktree, run by this same script (``--worker``) with that tree on the path; the speed-up of the
  work tree over REV is printed.
* SHARPy (``--sharpy-python``, default /work/sharpy-venv/bin/python when it exists):
  benchmarks/sharpy_driver.py writes the equivalent case in SHARPy's input format and runs
  BeamLoader, AerogridLoader, StaticCoupled, DynamicCoupled (NonLinearDynamicPrescribedStep +
  StepUvlm, fixed wake, ``convection_scheme`` 0); the wall time between consecutive steps
  (set-up and the static solve excluded), the first ``--sharpy-warmup`` steps dropped; median.

Known differences between the two models (printed too):

* SHARPy's beam is geometrically exact in displacements and rotations, with 3-node elements; ours
  is strain-based. SHARPy gets 16 quadratic elements (33 nodes) so that its lattice has the same
  32 strips as ours (its lattice has one strip per node interval); ours has the issue's 32 linear
  strain elements. ``--sharpy-elements 32`` gives SHARPy 32 elements (64 strips).
* The coupling: ours is loosely coupled (one structural Newton solve and one UVLM solve per step,
  the paper's scheme); SHARPy's DynamicCoupled iterates structure and aero to convergence
  (``--sharpy-coupling strong``, its default and how its cases run) or, with ``loose``, makes one
  pass per step (``fsi_substeps`` 1), like ours.
* Far-wake merging: ours merges far-wake rows for the induced velocities by default (< 0.1 % on
  Theodorsen's lift, docs/uvlm.md); the ``merge 0`` rows evaluate every row, as SHARPy does.
* Damping: ours has 1 % modal damping (the meng2021 config); SHARPy's Newmark has a small
  numerical damping (``newmark_damp`` 1e-4). Neither changes the cost of a step.

Figures are printed, never asserted. Without SHARPy the flexwing figures are printed alone, with how
to install SHARPy.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WING = ROOT / "benchmarks" / "sharpy_wing.yaml"
DRIVER = ROOT / "benchmarks" / "sharpy_driver.py"
DEFAULT_SHARPY = Path("/work/sharpy-venv/bin/python")
ONE_THREAD = {k: "1" for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")}

DIFFERENCES = (
    "SHARPy: geometrically exact displacement-rotation beam, 3-node elements (its lattice strips = node intervals); "
    "ours: strain-based beam, one strip per element",
    "coupling: ours loose (one structure + one UVLM solve per step); SHARPy 'strong' iterates the two to "
    "convergence (its default), 'loose' makes one pass (fsi_substeps 1)",
    "wake: both fixed (frozen) wakes of 10 chords; ours merges far-wake rows by default, 'merge 0' evaluates every row "
    "like SHARPy",
)


# ------------------------------------------------------------------------------------ flexwing (worker)
def wing_dict(panels: int, merge: float | None) -> dict:
    """The config of the wing with M chordwise panels, dt = (c / M) / V, and the wake merging."""
    import yaml

    data = yaml.safe_load(WING.read_text())
    data["aero"]["chordwise_panels"] = int(panels)
    data["run"]["dt"] = data["wing"]["chord"] / panels / data["tunnel"]["speed"]
    if merge is not None:
        data["aero"]["wake_merge_ratio"] = float(merge)
    return data


def time_flexwing(panels: int, merge: float | None, steps: int, warmup: int) -> dict:
    """ms per coupled step of the flexwing on sys.path (this tree, or a baseline's)."""
    from flexwing_ros.assembly import build_model
    from flexwing_ros.config import config_from_dict
    from flexwing_ros.core.aeroelastic import CoupledStepper, solve_static_aero

    cfg = config_from_dict(wing_dict(panels, merge), source=str(WING))
    model = build_model(cfg)
    speed, dt = cfg.tunnel.speed, cfg.run.dt
    t0 = time.perf_counter()
    static = solve_static_aero(model, speed)
    t_static = time.perf_counter() - t0
    st = CoupledStepper(model, speed, dt)
    s = st.initial_state(static.q)
    for _ in range(warmup):
        s = st.step(s).state
    per: list[float] = []
    cpu: list[float] = []
    newton = 0
    for _ in range(steps):
        a, c = time.perf_counter(), time.process_time()
        out = st.step(s)
        per.append(time.perf_counter() - a)
        cpu.append(time.process_time() - c)
        s = out.state
        newton += out.newton_iterations
    return {"panels": panels, "merge": cfg.aero.wake_merge_ratio, "dt": dt,
            "lattice": [int(model.layout.xi.size - 1), int(model.beam.n_elements)],
            "wake_rows": int(s.aero.gamma_wake.shape[0]), "static_s": t_static,
            "median_ms": 1e3 * statistics.median(per), "mean_ms": 1e3 * statistics.fmean(per),
            "cpu_median_ms": 1e3 * statistics.median(cpu),
            "newton_per_step": newton / steps, "tip_uz": float(static.tip_displacement[2])}


def worker(args: argparse.Namespace) -> int:
    sys.path.insert(0, str(args.flexwing_root))
    out = [time_flexwing(m, merge, args.steps, args.warmup) for m in args.panels for merge in (None, 0.0)]
    print(json.dumps(out))
    return 0


def run_worker(root: Path, args: argparse.Namespace) -> list[dict]:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", "--flexwing-root", str(root),
           "--steps", str(args.steps), "--warmup", str(args.warmup), "--panels", *map(str, args.panels)]
    env = {**os.environ, **ONE_THREAD, "PYTHONPATH": str(root)}
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=root)
    if r.returncode != 0:
        raise RuntimeError(f"flexwing worker at {root} failed:\n{r.stderr[-3000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


# ------------------------------------------------------------------------------------ baseline
def baseline_tree(rev: str, where: Path) -> Path:
    path = where / f"baseline-{rev}"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--force", str(path), rev],
                   check=True, capture_output=True, text=True)
    return path


def drop_tree(path: Path) -> None:
    subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(path)], capture_output=True)
    shutil.rmtree(path, ignore_errors=True)
    subprocess.run(["git", "-C", str(ROOT), "worktree", "prune"], capture_output=True)


# ------------------------------------------------------------------------------------ SHARPy
def sharpy_params(panels: int, steps: int, elements: int, coupling: str) -> dict:
    d = wing_dict(panels, None)
    w, sec = d["wing"], d["wing"]["section"]
    tip = w["point_masses"][0]
    return {"span": w["span"], "chord": w["chord"], "elastic_axis": w["elastic_axis"], "elements": elements,
            "EA": sec["EA"], "GA": sec["GA_flap"], "GJ": sec["GJ"], "EI_flap": sec["EI_flap"],
            "EI_chord": sec["EI_chord"], "mass": sec["mass"], "I_torsion": sec["inertia"], "I_flap": 1e-7,
            "tip_mass": tip["mass"], "tip_inertia": [tip["inertia"][1], tip["inertia"][0], tip["inertia"][2]],
            "chordwise": panels, "wake_chords": d["aero"]["wake_length_chords"], "speed": d["tunnel"]["speed"],
            "dt": d["run"]["dt"], "density": d["aero"]["density"], "alpha_deg": w["root_alpha_deg"],
            "steps": steps, "coupling": coupling}


def run_sharpy(python: Path, panels: int, args: argparse.Namespace) -> dict:
    p = sharpy_params(panels, args.sharpy_steps + args.sharpy_warmup, args.sharpy_elements, args.sharpy_coupling)
    env = {**os.environ, **ONE_THREAD}
    env.pop("PYTHONPATH", None)
    with tempfile.TemporaryDirectory(prefix="flexwing-sharpy-run-") as cwd:
        r = subprocess.run([str(python), str(DRIVER), json.dumps(p)], env=env, capture_output=True, text=True, cwd=cwd)
    if r.returncode != 0:
        raise RuntimeError(f"SHARPy run failed ({python}):\n{(r.stderr or r.stdout)[-3000:]}")
    doc = json.loads(r.stdout.strip().splitlines()[-1])
    per = doc["per_step_s"][args.sharpy_warmup:]
    cpu = doc["cpu_per_step_s"][args.sharpy_warmup:]
    if not per:
        raise RuntimeError(f"SHARPy ran {doc['steps']} steps: too few to time")
    return {"panels": panels, "median_s": statistics.median(per), "mean_s": statistics.fmean(per),
            "cpu_median_s": statistics.median(cpu),
            "steps": len(per), "version": doc["version"], "elements": args.sharpy_elements,
            "coupling": args.sharpy_coupling, "tip_z_static_end": doc.get("tip_z_static_end")}


# ------------------------------------------------------------------------------------ report
def machine_line() -> str:
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return (f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200, help="timed flexwing steps per case (default 200)")
    ap.add_argument("--warmup", type=int, default=10, help="flexwing steps before timing (default 10)")
    ap.add_argument("--panels", type=int, nargs="+", default=[4, 8], help="chordwise panels (default 4 8)")
    ap.add_argument("--sharpy-python", type=Path, default=DEFAULT_SHARPY if DEFAULT_SHARPY.exists() else None)
    ap.add_argument("--no-sharpy", action="store_true", help="time flexwing only")
    ap.add_argument("--sharpy-steps", type=int, default=12, help="timed SHARPy steps per case (default 12)")
    ap.add_argument("--sharpy-warmup", type=int, default=3, help="first SHARPy steps dropped (default 3)")
    ap.add_argument("--sharpy-elements", type=int, default=16,
                    help="SHARPy's 3-node elements (default 16: the same 32 lattice strips as ours)")
    ap.add_argument("--sharpy-coupling", choices=("strong", "loose"), default="strong")
    ap.add_argument("--baseline", metavar="REV", default=None, help="also time flexwing at git REV (e.g. fbdd1b4)")
    ap.add_argument("--json", type=Path, default=None, help="write the figures here")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--flexwing-root", type=Path, default=ROOT, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        return worker(args)

    print("SHARPy's flexible cantilever (benchmarks/sharpy_wing.yaml), one thread per solver process")
    print("  " + machine_line())
    ours = run_worker(ROOT, args)
    base = None
    if args.baseline:
        with tempfile.TemporaryDirectory(prefix="flexwing-baseline-") as tmp:
            tree = baseline_tree(args.baseline, Path(tmp))
            try:
                base = run_worker(tree, args)
            finally:
                drop_tree(tree)
    sharpy: dict[int, dict] = {}
    sharpy_note = None
    if args.no_sharpy or args.sharpy_python is None:
        sharpy_note = ("SHARPy not timed: `make sharpy-venv` installs SHARPy 2.4 from PyPI into /work/sharpy-venv "
                       "(outside the repo), or pass --sharpy-python")
    else:
        try:
            for m in args.panels:
                sharpy[m] = run_sharpy(args.sharpy_python, m, args)
        except (RuntimeError, OSError, ValueError) as exc:
            sharpy_note = f"SHARPy not timed: {exc}"

    print(f"  flexwing: {args.steps} steps after {args.warmup} warm-up; per coupled step, median wall ms [median CPU ms]")
    hdr = f"  {'lattice':>8} {'wake':>5} {'merge':>6} {'work tree':>17}"
    if base:
        hdr += f" {args.baseline:>17} {'speed-up':>9}"
    if sharpy:
        hdr += f" {'SHARPy s':>15} {'SHARPy/ours':>14}"
    print(hdr)
    rows = []
    for i, r in enumerate(ours):
        label = f"{r['lattice'][0]}x{r['lattice'][1]}"
        line = f"  {label:>8} {r['wake_rows']:>5} {r['merge']:>6.3g} {r['median_ms']:>8.2f} [{r['cpu_median_ms']:6.2f}]"
        row = {"label": label, "merge": r["merge"], "ms": r["median_ms"], "cpu_ms": r["cpu_median_ms"]}
        if base:
            b = base[i]
            row.update(baseline_ms=b["median_ms"], baseline_cpu_ms=b["cpu_median_ms"],
                       speedup_vs_baseline=b["median_ms"] / r["median_ms"],
                       cpu_speedup_vs_baseline=b["cpu_median_ms"] / r["cpu_median_ms"])
            line += (f" {b['median_ms']:>8.2f} [{b['cpu_median_ms']:6.2f}] {row['speedup_vs_baseline']:>5.2f}x"
                     f"[{row['cpu_speedup_vs_baseline']:.2f}]")
        s = sharpy.get(r["panels"])
        if s is not None:
            row.update(sharpy_s=s["median_s"], sharpy_cpu_s=s["cpu_median_s"],
                       sharpy_over_ours=s["median_s"] * 1e3 / r["median_ms"],
                       sharpy_over_ours_cpu=s["cpu_median_s"] * 1e3 / r["cpu_median_ms"])
            line += (f" {s['median_s']:>7.3f} [{s['cpu_median_s']:5.3f}] {row['sharpy_over_ours']:>6.0f}x"
                     f"[{row['sharpy_over_ours_cpu']:.0f}x]")
            if base:
                row["sharpy_over_baseline"] = s["median_s"] * 1e3 / b["median_ms"]
                row["sharpy_over_baseline_cpu"] = s["cpu_median_s"] * 1e3 / b["cpu_median_ms"]
        rows.append(row)
        print(line)
    if base and sharpy:
        for row in rows:
            if "sharpy_over_baseline" in row:
                print(f"  {row['label']} merge {row['merge']:g}: SHARPy / {args.baseline} = "
                      f"{row['sharpy_over_baseline']:.0f}x wall [{row['sharpy_over_baseline_cpu']:.0f}x CPU]")
    for s in sharpy.values():
        print(f"  SHARPy {s['version']}: {s['panels']}x{2 * s['elements']} lattice, {s['elements']} 3-node elements, "
              f"{s['coupling']} coupling, {s['steps']} steps timed: median {s['median_s']:.3f} s, "
              f"mean {s['mean_s']:.3f} s, median CPU {s['cpu_median_s']:.3f} s per step")
        if s.get("tip_z_static_end"):
            ours_tip = next(r["tip_uz"] for r in ours if r["panels"] == s["panels"])
            print(f"    static tip flap displacement: SHARPy {s['tip_z_static_end'][0]:.4f} m, ours {ours_tip:.4f} m "
                  f"(same wing, two models); SHARPy's at the last step {s['tip_z_static_end'][1]:.4f} m")
    if sharpy_note:
        print("  " + sharpy_note)
    print("  differences between the two models:")
    for d in DIFFERENCES:
        print("   - " + d)
    print("  " + machine_line())
    if args.json is not None:
        args.json.write_text(json.dumps({"ours": ours, "baseline": base, "baseline_rev": args.baseline,
                                         "sharpy": list(sharpy.values()), "rows": rows, "note": sharpy_note,
                                         "machine": machine_line()}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
