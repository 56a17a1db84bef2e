"""A colcon workspace set up as README's "With ROS 2" says finds both packages, in build order.

colcon (recursive crawl) stops descending at the first package it identifies, so msg_defs/flexwing_msgs
inside the repository is found through the workspace's symlink src/flexwing_msgs, which the README's
workspace steps create.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
COLCON = Path(sys.executable).parent / "colcon"

pytestmark = pytest.mark.skipif(not COLCON.exists(), reason="colcon is not installed (pip install -e '.[test]')")


def _colcon(ws: Path, *args: str) -> str:
    env = {**os.environ, "COLCON_HOME": str(ws / ".colcon")}  # no user defaults or metadata
    res = subprocess.run([str(COLCON), "--log-base", os.devnull, *args], cwd=ws, env=env,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    return res.stdout


def _workspace(tmp_path: Path, with_hint: bool) -> Path:
    ws = tmp_path / "ws"
    (ws / "src").mkdir(parents=True)
    (ws / "src" / "flexwing_ros").symlink_to(ROOT, target_is_directory=True)  # as a clone would be
    if with_hint:
        # README: ln -s flexwing_ros/msg_defs/flexwing_msgs src/flexwing_msgs
        (ws / "src" / "flexwing_msgs").symlink_to(Path("flexwing_ros") / "msg_defs" / "flexwing_msgs")
    return ws


def test_readme_says_how_the_workspace_finds_flexwing_msgs():
    readme = (ROOT / "README.md").read_text()
    assert "ln -s flexwing_ros/msg_defs/flexwing_msgs src/flexwing_msgs" in readme
    assert "colcon build" in readme


def test_colcon_lists_both_packages_and_orders_the_messages_first(tmp_path):
    ws = _workspace(tmp_path, with_hint=True)
    rows = [line.split("\t") for line in _colcon(ws, "list", "--topological-order").splitlines()]
    assert [(name, kind) for name, _path, kind in rows] == [
        ("flexwing_msgs", "(ros.ament_cmake)"), ("flexwing_ros", "(ros.ament_python)")]
    # colcon graph: flexwing_ros depends on flexwing_msgs (package.xml exec_depend)
    graph = _colcon(ws, "graph").splitlines()
    assert [line.split()[0] for line in graph] == ["flexwing_msgs", "flexwing_ros"]
    assert graph[0].split()[1] == "+*"
    deps = _colcon(ws, "info", "flexwing_ros")
    assert "flexwing_msgs" in deps and "ros2bag" in deps and "rosbag2_storage_mcap" in deps


def test_without_the_symlink_colcon_finds_only_flexwing_ros(tmp_path):
    # why the README's step is needed: colcon does not look inside a package for another one
    ws = _workspace(tmp_path, with_hint=False)
    assert _colcon(ws, "list", "--names-only").split() == ["flexwing_ros"]
    shutil.rmtree(ws)


def test_package_xml_declares_every_python_dependency():
    """Each install_requires entry is a rosdep key (python3-<name>, or <name>-pip where rosdep
    installs it with pip) or, where rosdep has none, a `pip:` comment; plus the live view's
    foxglove-sdk and the recorder of record:=true."""
    import re
    import xml.etree.ElementTree as ET

    text = (ROOT / "package.xml").read_text()
    root = ET.fromstring(text)
    deps = {e.text for e in root.iter("exec_depend")}
    assert {"ros2bag", "rosbag2_storage_mcap", "visualization_msgs", "tf2_msgs", "flexwing_msgs"} <= deps
    pip = set(re.findall(r"pip: ([A-Za-z0-9_.-]+)", text))
    setup = (ROOT / "setup.py").read_text()
    block = setup[setup.index("install_requires=["):setup.index("extras_require")]
    names = {re.split(r"[<>=!]", r)[0].lower() for r in re.findall(r'"([A-Za-z0-9_.-]+[<>=!][^"]*)"', block)}
    assert names, "no install_requires parsed"
    for name in names:
        key = name.replace("pyyaml", "yaml")
        assert f"python3-{key}" in deps or f"python3-{key}-pip" in deps or name in pip, name
    assert "foxglove-sdk" in pip
