"""The default unsteady step under each backend: with FLEXWING_NO_NUMBA=1 ``step_kernel="auto"``
takes the numpy engine, with numba the compiled step, and the two give the same numbers.

Tolerance: round-off of the two paths (test_aero_compiled_step.py: ~1e-15 of the field's scale
on gamma and the forces); 1e-12 of each field's largest entry here (dGamma/dt: of max|gamma| / dt).
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from flexwing_ros.core import _backend

PROBE = r'''
import json, math, sys
import numpy as np
from flexwing_ros.core.aero import SinusoidalGust, UnsteadyVLM, UVLMConfig, rectangular_grid
g0 = rectangular_grid(0.9, 0.1, 3, 6, elastic_axis=0.5, alpha=math.radians(3.0))
sol = UnsteadyVLM(UVLMConfig(wake_length_chords=4.0))
st = sol.initialize(g0, np.array([0.0, 14.0, 0.0]))
gust = SinusoidalGust(0.4, 5.0, 14.0, reference_y=-0.05)
for k in range(5):
    g = g0.copy()
    g[..., 2] += 2e-3 * math.sin(0.5 * k) * (g0[..., 0] / 0.9) ** 2
    gv = np.zeros_like(g)
    gv[..., 2] = 0.05 * math.cos(0.5 * k)
    st, r = sol.step(st, g, gv, gust=gust)
np.savez(sys.argv[1], gamma=r.gamma, forces=r.panel_forces, moments=r.panel_moments, wake=st.gamma_wake,
         dgdt=r.dgamma_dt, dt=st.dt)
print(json.dumps({"compiled": sol.compiled}))
'''


def _probe(python: str, path: Path, disable: bool):
    env = dict(os.environ)
    env.pop(_backend.ENV_VAR, None)
    if disable:
        env[_backend.ENV_VAR] = "1"
    done = subprocess.run([python, "-c", PROBE, str(path)], env=env, capture_output=True, text=True, check=True)
    with np.load(path) as data:
        return json.loads(done.stdout.strip().splitlines()[-1]), {k: data[k] for k in data.files}


def test_auto_step_is_the_reference_without_numba_and_compiled_with_it(python: str, tmp_path: Path) -> None:
    info, ref = _probe(python, tmp_path / "ref.npz", disable=True)
    assert info == {"compiled": False}
    try:
        import numba  # noqa: F401
    except ImportError:  # pragma: no cover - numba is a dependency
        pytest.skip("numba is not installed")
    info, got = _probe(python, tmp_path / "got.npz", disable=False)
    assert info == {"compiled": True}
    scale = {k: float(np.abs(r).max()) for k, r in ref.items()}
    scale["dgdt"] = scale["gamma"] / float(ref["dt"])  # a difference quotient: gamma's round-off over dt
    for key, r in ref.items():
        np.testing.assert_allclose(got[key], r, rtol=0, atol=1e-12 * scale[key], err_msg=key)
