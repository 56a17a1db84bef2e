"""ROS 2 packaging of the nodes: console scripts, launch file, package.xml."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _launch_nodes() -> tuple[str, ...]:
    tree = ast.parse((ROOT / "launch" / "tunnel.launch.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "NODES":
            return tuple(ast.literal_eval(node.value))
    raise AssertionError("launch file lists no NODES")


def test_every_node_has_a_console_script_and_a_launch_entry():
    setup = (ROOT / "setup.py").read_text()
    nodes = _launch_nodes()
    assert set(nodes) == {"tunnel", "gust_generator", "aero", "structure", "fbg_interrogator", "adxl345", "sdt",
                         "viz"}
    for name in nodes:
        assert f'"{name}"' in setup
        module = importlib.import_module(f"flexwing_ros.nodes.{name}")
        assert callable(module.main)
        assert (Path(sys.executable).parent / f"flexwing_{name}").exists()


def test_console_script_without_rclpy_says_what_to_do():
    from flexwing_ros.transport.ros import rclpy_available

    if rclpy_available():
        pytest.skip("rclpy is importable here: the console script would spin a real ROS 2 node")
    exe = Path(sys.executable).parent / "flexwing_structure"
    res = subprocess.run([str(exe), "--ros-args", "-p", "config:=config/meng2021.yaml"], capture_output=True,
                         text=True, cwd=ROOT)
    assert res.returncode == 2 and "flexwing run CONFIG --transport dds" in res.stderr
    assert "Traceback" not in res.stderr


def test_launch_file_compiles():
    compile((ROOT / "launch" / "tunnel.launch.py").read_text(), "tunnel.launch.py", "exec")


def test_ros_parameter_parsing():
    from flexwing_ros.nodes.common import ros_parameters

    assert ros_parameters(["--ros-args", "-p", "config:=a.yaml", "-p", "rate:=2.5", "-p", "flag:=true"]) == {
        "config": "a.yaml", "rate": 2.5, "flag": True}
