"""FLEXWING_NO_NUMBA=1 makes every compiled kernel of the core run its numpy reference, and the
references give the compiled kernels' numbers to round-off (core/_backend.py is the one switch)."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from flexwing_ros.core import _backend

#: Runs in a child process (the switch is read once, at import). Prints what every kernel chose
#: and saves the results of one call of each kernel path to the .npz given as argv[1].
PROBE = r'''
import json, sys
import numpy as np
from flexwing_ros.core import _backend
from flexwing_ros.core.aero import biot_savart, SteadyVLM, UVLMConfig, rectangular_grid
from flexwing_ros.core.beam import BeamLoads, BeamSections, PointMass, StrainBeam, kinematics
from flexwing_ros.core.beam.so3 import expm
from flexwing_ros.core.rig import sdt

rng = np.random.default_rng(5)
out = {}
# Biot-Savart: the "auto" kernel on random points and segments, and a steady UVLM solve.
pts, a, b = rng.normal(size=(40, 3)), rng.normal(size=(30, 3)), rng.normal(size=(30, 3))
out["influence"] = biot_savart.segment_influence(pts, a, b, 1e-3)
out["velocity"] = biot_savart.segment_velocity(pts, a, b, rng.normal(size=30), 1e-3)
grid = rectangular_grid(2.0, 0.3, 4, 8)
res = SteadyVLM(UVLMConfig()).solve(grid, np.array([0.0, 10.0, 0.7]))
out["vlm_gamma"], out["vlm_force"] = res.gamma, res.force
# Beam: kinematics at nodes and inside elements, and one evaluation with the mass matrix.
n = 4
sec = BeamSections.uniform(1.0, n, EA=1e4, GA2=3e3, GA3=3e3, GJ=1.0, EI2=2.0, EI3=3.0, mass=0.8,
                           cg_offset=(0.02, -0.01), inertia=(1e-3, 2e-4, 5e-4),
                           point_masses=(PointMass(0.6, 0.1, [0.0, 0.02, 0.0], np.diag([1e-4, 1e-4, 1e-4])),),
                           initial_curvature=np.tile([0.1, -0.2, 0.3], (n, 1)))
beam = StrainBeam(sec)
q, qd, qdd = (rng.normal(size=beam.n_dof) * 0.3 for _ in range(3))
k = beam.kinematics_at(q, qd, qdd, np.array([0.1, 0.5, 0.93]), jacobians=True)
for f in ("positions", "rotations", "velocities", "angular_velocities", "accelerations",
          "angular_accelerations", "jac_position", "jac_rotation"):
    out["beam_" + f] = getattr(k, f)
ev = beam.evaluate(q, qd, qdd, BeamLoads(gravity=np.array([0.0, 0.0, -9.81])), mass_matrix=True)
for f, v in vars(ev).items():
    if isinstance(v, np.ndarray):
        out["eval_" + f] = v
# SDT: a non-planar rod (the rotation chain kernel).
pos, C = sdt.integrate_rod(rng.normal(size=(60, 3)), np.full(60, 0.015))
out["rod_positions"], out["rod_rotations"] = pos, C
np.savez(sys.argv[1], **out)
print(json.dumps({
    "backend": _backend.name(),
    "beam_compiled": kinematics.USE_COMPILED,
    "biot_savart_auto": biot_savart.resolve_kernel("auto"),
    "sdt_chain_is_reference": sdt._chain_rotations is sdt.chain_rotations_numpy,
}))
'''


def _probe(python: str, tmp_path: Path, name: str, disable: bool) -> tuple[dict[str, object], dict[str, np.ndarray]]:
    env = dict(os.environ)
    env.pop(_backend.ENV_VAR, None)
    if disable:
        env[_backend.ENV_VAR] = "1"
    path = tmp_path / f"{name}.npz"
    done = subprocess.run([python, "-c", PROBE, str(path)], env=env, capture_output=True, text=True, check=True)
    with np.load(path) as data:
        return json.loads(done.stdout.strip().splitlines()[-1]), {k: data[k] for k in data.files}


def test_no_numba_runs_every_numpy_reference_with_the_compiled_numbers(python: str, tmp_path: Path) -> None:
    ref_info, ref = _probe(python, tmp_path, "reference", disable=True)
    assert ref_info == {
        "backend": "numpy", "beam_compiled": False, "biot_savart_auto": "numpy", "sdt_chain_is_reference": True,
    }
    try:
        import numba  # noqa: F401
    except ImportError:  # pragma: no cover - numba is a dependency
        pytest.skip("numba is not installed: only the references exist")
    got_info, got = _probe(python, tmp_path, "compiled", disable=False)
    assert got_info == {
        "backend": "numba", "beam_compiled": True, "biot_savart_auto": "numba", "sdt_chain_is_reference": False,
    }
    assert sorted(got) == sorted(ref)
    for key, r in ref.items():
        # Round-off only: the kernels reorder sums and (Biot-Savart) fuse multiply-adds (measured
        # <= 7.4e-16 of the largest entry); bound 1e-12 of it.
        np.testing.assert_allclose(got[key], r, rtol=0, atol=1e-12 * max(1.0, float(np.abs(r).max())), err_msg=key)


def test_the_switch_is_read_from_the_environment(python: str) -> None:
    code = "from flexwing_ros.core import _backend; print(_backend.name(), _backend.why_not())"
    env = dict(os.environ, **{_backend.ENV_VAR: "1"})
    out = subprocess.run([python, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert out.split()[0] == "numpy" and "FLEXWING_NO_NUMBA is set" in out
    # An empty value leaves the compiled kernels on (when numba imports).
    env[_backend.ENV_VAR] = ""
    out = subprocess.run([python, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert out.split()[0] == ("numba" if _numba_importable() else "numpy")


def _numba_importable() -> bool:
    try:
        import numba  # noqa: F401
    except ImportError:  # pragma: no cover
        return False
    return True
