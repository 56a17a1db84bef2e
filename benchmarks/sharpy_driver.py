"""SHARPy side of ``bench_sharpy.py``: one dynamic coupled run of the flexible cantilever, timed per step.

Runs in SHARPy's own interpreter (``/work/sharpy-venv/bin/python benchmarks/sharpy_driver.py
'<json>'``), never imports flexwing_ros, and prints one JSON line ``{"per_step_s": [...], ...}``
on its last stdout line (wall and CPU time of each step but the first). Nothing of SHARPy is vendored: the case is written in SHARPy's public
input format (``.fem.h5``, ``.aero.h5``, ``.sharpy``) from the numbers given on the command line.

The case, in SHARPy's terms: a clamped beam along +y of quadratic (3-node) elements, with
diagonal 6x6 stiffness (EA, GA, GA, GJ, EI_flap, EI_chord) and mass (m, m, m, I_x, I_y, I_z)
matrices, a lumped tip mass, a flat-plate lattice of M chordwise panels and one panel per
structural node interval (so ``elements`` quadratic elements give 2 x elements strips), a fixed
(``convection_scheme`` 0) straight wake of ``wake_chords`` x M rows, the root pitched by the
angle of attack through the beam orientation, gravity along the span toward the tip (the hung
wing). Flow: BeamLoader, AerogridLoader, StaticCoupled (the equilibrium the transient starts
from, like ours), then DynamicCoupled (NonLinearDynamicPrescribedStep + StepUvlm).

The per-step wall time is taken between consecutive ``StepUvlm.add_step`` calls (DynamicCoupled
calls it once at the end of every time step), so the loaders and the static solve are excluded.
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
import time


def write_case(route: str, name: str, p: dict) -> str:
    import configobj
    import h5py
    import numpy as np

    ne = int(p["elements"])
    nn = 2 * ne + 1
    span, chord = float(p["span"]), float(p["chord"])
    y = np.linspace(0.0, span, nn)
    coords = np.column_stack((np.zeros(nn), y, np.zeros(nn)))
    conn = np.zeros((ne, 3), dtype=int)
    for e in range(ne):
        conn[e] = (2 * e, 2 * e + 2, 2 * e + 1)  # SHARPy's node order: ends first, then the middle
    stiff = np.zeros((1, 6, 6))
    stiff[0] = np.diag([p["EA"], p["GA"], p["GA"], p["GJ"], p["EI_flap"], p["EI_chord"]])
    mass = np.zeros((1, 6, 6))
    m = float(p["mass"])
    mass[0] = np.diag([m, m, m, p["I_torsion"], p["I_flap"], p["I_torsion"] + p["I_flap"]])
    bc = np.zeros(nn, dtype=int)
    bc[0], bc[-1] = 1, -1  # clamped root, free tip
    frame = np.zeros((ne, 3, 3))
    frame[:, :, 0] = -1.0  # the local y axis toward the leading edge (-x) on a wing along +y
    with h5py.File(os.path.join(route, name + ".fem.h5"), "w") as f:
        f["coordinates"] = coords
        f["connectivities"] = conn
        f["num_node_elem"] = 3
        f["num_node"] = nn
        f["num_elem"] = ne
        f["stiffness_db"] = stiff
        f["elem_stiffness"] = np.zeros(ne, dtype=int)
        f["mass_db"] = mass
        f["elem_mass"] = np.zeros(ne, dtype=int)
        f["frame_of_reference_delta"] = frame
        f["structural_twist"] = np.zeros((ne, 3))
        f["boundary_conditions"] = bc
        f["beam_number"] = np.zeros(ne, dtype=int)
        f["app_forces"] = np.zeros((nn, 6))
        f["lumped_mass"] = np.array([p["tip_mass"]])
        f["lumped_mass_nodes"] = np.array([nn - 1], dtype=int)
        f["lumped_mass_inertia"] = np.array([np.diag(p["tip_inertia"])])
        f["lumped_mass_position"] = np.zeros((1, 3))
    M = int(p["chordwise"])
    with h5py.File(os.path.join(route, name + ".aero.h5"), "w") as f:
        g = f.create_group("airfoils")
        g["0"] = np.column_stack((np.linspace(0.0, 1.0, 11), np.zeros(11)))  # flat plate camber line
        f["chord"] = np.full((ne, 3), chord)
        f["twist"] = np.zeros((ne, 3))
        f["sweep"] = np.zeros((ne, 3))
        f["airfoil_distribution"] = np.zeros((ne, 3), dtype=int)
        f["surface_distribution"] = np.zeros(ne, dtype=int)
        f["surface_m"] = np.array([M], dtype=int)
        f["m_distribution"] = "uniform".encode("ascii")
        f["aero_node"] = np.ones(nn, dtype=bool)
        f["elastic_axis"] = np.full((ne, 3), p["elastic_axis"])
        f["control_surface"] = np.full((ne, 3), -1, dtype=int)
        f["control_surface_type"] = np.zeros(0, dtype=int)
        f["control_surface_deflection"] = np.zeros(0)
        f["control_surface_chord"] = np.zeros(0, dtype=int)

    V, dt, rho = float(p["speed"]), float(p["dt"]), float(p["density"])
    a = math.radians(float(p["alpha_deg"]))
    quat = [math.cos(a / 2), 0.0, math.sin(a / 2), 0.0]  # pitch about the span axis y
    mstar = int(round(float(p["wake_chords"]) * M))
    flow_field = {"u_inf": V, "u_inf_direction": [1.0, 0.0, 0.0]}
    gravity = {"gravity_on": True, "gravity": 9.81, "gravity_dir": [0.0, -1.0, 0.0]}
    static_struct = {"print_info": False, "max_iterations": 150, "num_load_steps": 1, "delta_curved": 1e-1,
                     "min_delta": 1e-8, **gravity}
    dyn_struct = {"print_info": False, "max_iterations": 950, "delta_curved": 1e-1, "min_delta": 1e-8,
                  "newmark_damp": 1e-4, "num_steps": int(p["steps"]), "dt": dt, **gravity}
    step_uvlm = {"print_info": False, "num_cores": 1, "convection_scheme": 0, "n_time_steps": int(p["steps"]),
                 "dt": dt, "rho": rho, "velocity_field_generator": "SteadyVelocityField",
                 "velocity_field_input": flow_field, "gamma_dot_filtering": 0}
    coupling = {"loose": {"fsi_substeps": 1, "minimum_steps": 0},
                "strong": {"fsi_substeps": 70, "minimum_steps": 1}}[p["coupling"]]
    cfg = configobj.ConfigObj()
    cfg.filename = os.path.join(route, name + ".sharpy")
    cfg["SHARPy"] = {"case": name, "route": route, "flow": ["BeamLoader", "AerogridLoader", "StaticCoupled",
                                                            "DynamicCoupled"],
                     "write_screen": "off", "write_log": "off", "log_folder": route + "/output/"}
    cfg["BeamLoader"] = {"unsteady": True, "orientation": quat}
    cfg["AerogridLoader"] = {"unsteady": True, "aligned_grid": True, "mstar": mstar, "freestream_dir": [1.0, 0.0, 0.0],
                             "wake_shape_generator": "StraightWake",
                             "wake_shape_generator_input": {"u_inf": V, "u_inf_direction": [1.0, 0.0, 0.0], "dt": dt}}
    cfg["StaticCoupled"] = {"print_info": False, "max_iter": 100, "n_load_steps": 1, "tolerance": 1e-6,
                            "relaxation_factor": 0.0, "structural_solver": "NonLinearStatic",
                            "structural_solver_settings": static_struct, "aero_solver": "StaticUvlm",
                            "aero_solver_settings": {"print_info": False, "horseshoe": False, "num_cores": 1,
                                                     "n_rollup": 0, "rollup_dt": dt, "rho": rho,
                                                     "velocity_field_generator": "SteadyVelocityField",
                                                     "velocity_field_input": flow_field}}
    cfg["DynamicCoupled"] = {"print_info": False, "structural_solver": "NonLinearDynamicPrescribedStep",
                             "structural_solver_settings": dyn_struct, "aero_solver": "StepUvlm",
                             "aero_solver_settings": step_uvlm, "fsi_tolerance": 1e-6, "relaxation_factor": 0.0,
                             "dynamic_relaxation": False, "n_time_steps": int(p["steps"]), "dt": dt,
                             "include_unsteady_force_contribution": True, **coupling}
    cfg.write()
    return cfg.filename


def _stub_vtk() -> None:
    """SHARPy's solver registry imports its modal utilities, which import mayavi's ``tvtk`` at module
    level for VTK output only. Mayavi (VTK) is not needed by a run that writes no VTK files, so when
    it is absent a placeholder module stands in for the import; any real use would fail loudly."""
    try:
        import tvtk.api  # noqa: F401
    except ImportError:
        import types

        api = types.ModuleType("tvtk.api")
        api.tvtk = None  # type: ignore[attr-defined]
        api.write_data = None  # type: ignore[attr-defined]
        pkg = types.ModuleType("tvtk")
        pkg.api = api  # type: ignore[attr-defined]
        sys.modules.update({"tvtk": pkg, "tvtk.api": api})


def main() -> int:
    p = json.loads(sys.argv[1])
    _stub_vtk()
    import sharpy.sharpy_main
    from sharpy.solvers.stepuvlm import StepUvlm

    stamps: list[tuple[float, float]] = []
    original = StepUvlm.add_step

    def stamped(self):  # type: ignore[no-untyped-def]
        out = original(self)
        stamps.append((time.perf_counter(), time.process_time()))
        return out

    StepUvlm.add_step = stamped
    with tempfile.TemporaryDirectory(prefix="flexwing-sharpy-") as route:
        path = write_case(route, "cantilever", p)
        t0 = time.perf_counter()
        sys.argv = ["sharpy", path]
        data = sharpy.sharpy_main.main(["sharpy", path])
        wall = time.perf_counter() - t0
    steps = data.structure.timestep_info
    # tip flap displacement (z, frame A) of the static equilibrium and at the end: the same wing as ours?
    tip = [float(steps[0].pos[-1, 2]), float(steps[-1].pos[-1, 2])]
    per = [b[0] - a[0] for a, b in zip(stamps, stamps[1:])]
    cpu = [b[1] - a[1] for a, b in zip(stamps, stamps[1:])]
    import sharpy.version as sv

    print(json.dumps({"per_step_s": per, "cpu_per_step_s": cpu, "steps": len(stamps), "total_wall_s": wall, "tip_z_static_end": tip,
                      "version": getattr(sv, "__version__", "?")}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
