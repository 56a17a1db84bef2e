"""What `flexwing run` loads before its first step: only what the run uses (start-up time is
measured by benchmarks/bench_startup.py, never asserted here)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from flexwing_ros import assembly
from flexwing_ros.assembly import structure as structure_module
from flexwing_ros.config import load_config

# Loaded by none of the default run's nodes: the analyses, scipy.integrate (only the Theodorsen
# gust model's sheet integral), rosbags' whole Jazzy store, coverage (numba loads
# it only for a coverage run).
NOT_LOADED = ("flexwing_ros.analysis.aeroelastic", "flexwing_ros.core.aeroelastic.linear", "scipy.integrate",
              "rosbags.typesys.stores.ros2_jazzy", "coverage")

_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if not k.startswith("COV_CORE")}  # no pytest-cov in the child


def test_the_run_path_loads_only_what_the_default_run_uses():
    code = ("import sys; from flexwing_ros import cli, assembly; from flexwing_ros.config import load_config; "
            "from flexwing_ros.tunnel_graph import node_classes, preflight; cli.build_parser(); "
            "cfg = load_config('config/meng2021.yaml'); preflight(cfg); node_classes(cfg); "
            f"print(' '.join(m for m in {NOT_LOADED!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=_ROOT,
                         env=_env())
    assert out.stdout.split() == []


def test_each_node_building_the_structure_solves_the_modal_damping_once(monkeypatch):
    cfg = load_config("config/meng2021.yaml")
    assert cfg.wing.damping.modal_ratio is not None
    calls = []
    real = structure_module.damping_matrix
    monkeypatch.setattr(structure_module, "damping_matrix", lambda *a, **k: calls.append(1) or real(*a, **k))
    monkeypatch.setattr(structure_module, "_DAMPING", {})
    first = assembly.build_structure(cfg.wing)
    second = assembly.build_structure(cfg.wing)
    assert len(calls) == 1
    np.testing.assert_array_equal(first.damping, second.damping)  # the same matrix, bit for bit
    assert first.damping is not second.damping  # each structure owns its copy
    assembly.build_structure(cfg.wing, root_alpha_deg=cfg.wing.root_alpha_deg + 1.0)  # another beam: solved again
    assert len(calls) == 2


def test_a_run_loads_one_signature_of_the_load_transfer_kernel(tmp_path):
    # the initial static equilibrium and the time steps pass it the same array types: one cached
    # kernel to load on every start, one to compile on a fresh clone (in a fresh process: a
    # kernel's signatures accumulate over whatever else a test process ran). The nodes' set-up
    # loads every signature the cache holds (load_step_kernels: the suite's other calls leave
    # more there), so it is off here: what is counted is what the run's own calls need.
    code = ("import sys; from flexwing_ros.core import _backend; from flexwing_ros.config import load_config; "
            "from flexwing_ros.tunnel_graph import run_tunnel; from flexwing_ros.core.aeroelastic import mapping; "
            "from flexwing_ros.core.aeroelastic import coupling; coupling.load_step_kernels = lambda **halves: 0; "
            "cfg = load_config('config/meng2021.yaml'); "
            f"run_tunnel(cfg, {str(tmp_path / 'bag')!r}, duration=2 * cfg.run.dt); "
            "print(len(mapping.transfer_loads_kernel.signatures) if _backend.HAVE_NUMBA else 1)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=_ROOT,
                         env=_env())
    assert out.stdout.split()[-1] == "1"


def test_a_run_imports_no_scipy_interpolate_nor_the_bag_reader_and_generates_no_rosbags_serializers(tmp_path):
    # scipy.interpolate (and the optimize, special, spatial it pulls in) cost more than a run's
    # whole set-up: the SDT's spline is our own. rosbags generates sixteen (de)serializers for a
    # type on its first get_msgdef; the graph asks most types only for their fields and encodes
    # with msgs' own serializers, so a run should make rosbags generate none. The recorder is our
    # own writer: rosbags' reader package (every storage plugin, sqlite3) loads only to read.
    code = ("import sys; from flexwing_ros.config import load_config; from flexwing_ros.tunnel_graph import run_tunnel; "
            "from flexwing_ros import msgs; cfg = load_config('config/meng2021.yaml'); "
            f"run_tunnel(cfg, {str(tmp_path / 'bag')!r}, duration=2 * cfg.run.dt); "
            "print('scipy.interpolate' in sys.modules, len(msgs.TYPESTORE.cache), 'rosbags.rosbag2' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=_ROOT,
                         env=_env())
    assert out.stdout.split()[-3:] == ["False", "0", "False"]


def test_the_lazy_msgdefs_are_rosbags_own():
    from rosbags.typesys import Stores, get_typestore, get_types_from_msg

    from flexwing_ros import msgs

    plain = get_typestore(Stores.ROS2_JAZZY)
    for name in msgs.CUSTOM_TYPES:
        plain.register(get_types_from_msg((msgs.MSG_DIR / f"{name.rsplit('/', 1)[1]}.msg").read_text(), name))
    for typename in (*msgs.CUSTOM_TYPES, msgs.T_CLOCK, msgs.T_IMU, msgs.T_TF, msgs.T_MARKERS, msgs.T_POINT):
        lazy, full = msgs.TYPESTORE.get_msgdef(typename), plain.get_msgdef(typename)
        assert lazy.name == full.name and lazy.fields == full.fields and lazy.size_cdr == full.size_cdr
        msg = msgs.make(typename)
        data = bytes(msgs.TYPESTORE.serialize_cdr(msg, typename))  # rosbags' generated code, through the lazy msgdef
        assert data == bytes(plain.serialize_cdr(plain.deserialize_cdr(data, typename), typename))


#: Runs the default tunnel test past the gust's start in a child process and prints every compiled
#: kernel that numba loaded (or compiled) once the graph had started: the nodes load their step
#: kernels in their set-up, so a paced run's first steps do not stall on them.
LOADED_AFTER_START = r'''
import sys
from dataclasses import replace
from numba.core import dispatcher
from flexwing_ros.config import load_config
from flexwing_ros.nodes import tunnel
from flexwing_ros.tunnel_graph import run_tunnel

started, late = [], []
real_compile, real_on_state = dispatcher.Dispatcher.compile, tunnel.TunnelNode.on_state

def compile(self, sig):
    if started:
        late.append(self.py_func.__module__ + "." + self.py_func.__name__)
    return real_compile(self, sig)

def on_state(self, msg):
    started.append(1)  # state 0 reaches the tunnel once every node is set up and started
    return real_on_state(self, msg)

dispatcher.Dispatcher.compile, tunnel.TunnelNode.on_state = compile, on_state
cfg = load_config("config/meng2021.yaml")
run_tunnel(replace(cfg, run=replace(cfg.run, duration=cfg.tunnel.settle_time + 0.1)), None)
print(" ".join(late) or "none")
'''


def test_the_nodes_load_their_compiled_kernels_before_the_first_step():
    from flexwing_ros.core import _backend

    if not _backend.HAVE_NUMBA:
        pytest.skip(f"the compiled kernels are off ({_backend.why_not()})")
    out = subprocess.run([sys.executable, "-c", LOADED_AFTER_START], capture_output=True, text=True, cwd=_ROOT,
                         env=_env(), timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split()[-1:] == ["none"], out.stdout  # the kernels loaded (or compiled) during the steps
