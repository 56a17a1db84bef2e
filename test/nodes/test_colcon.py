"""A colcon workspace set up as README's "With ROS 2" says finds both packages, in build order.

colcon's recursive crawl (colcon_recursive_crawl/package_discovery/recursive_crawl.py, discover():
`if result: descs.add(result); del dirnames[:]`) stops descending at the first directory a
package identification extension identifies, and colcon-ros identifies any directory whose
package.xml parses (colcon_ros/package_identification/ros.py). The repository's root is that
package, so nothing the repository ships below its root (a colcon.pkg only names or types the
directory it sits in; COLCON_IGNORE or AMENT_IGNORE drop the whole subtree) can make the crawl
reach msg_defs/flexwing_msgs. The repository therefore ships one command, `make -C
src/flexwing_ros ws`, which links the message package beside it; these tests run it on a copy of
the tree, as a clone has it.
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


def _clone(tmp_path: Path, name: str = "flexwing_ros") -> Path:
    """ws/src/<name> holding the repository's tracked files as they are in this tree (what a
    clone of this revision holds, with any uncommitted edits), not a link to it."""
    ws = tmp_path / "ws"
    dest = ws / "src" / name
    files = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-z"], capture_output=True, check=True)
    for rel in files.stdout.decode().split("\0"):
        if rel and (ROOT / rel).is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / rel, dest / rel)
    return ws


def _make_ws(ws: Path, name: str = "flexwing_ros") -> subprocess.CompletedProcess:
    return subprocess.run(["make", "-s", "-C", f"src/{name}", "ws"], cwd=ws, capture_output=True,
                          text=True, timeout=60)


def test_readme_gives_the_one_workspace_command():
    readme = (ROOT / "README.md").read_text()
    block = readme[readme.index("**Workspace.**"):]
    steps = block[block.index("```sh"):block.index("\ncolcon build\n")]
    assert "git clone <this repository> src/flexwing_ros" in steps
    assert "make -C src/flexwing_ros ws" in steps
    assert "ln -s" not in steps  # the command is the only step


@pytest.mark.skipif(shutil.which("make") is None or shutil.which("git") is None, reason="needs make and git")
def test_colcon_lists_both_packages_and_orders_the_messages_first(tmp_path):
    ws = _clone(tmp_path)
    res = _make_ws(ws)
    assert res.returncode == 0, res.stdout + res.stderr
    link = ws / "src" / "flexwing_msgs"
    assert link.is_symlink() and os.readlink(link) == "flexwing_ros/msg_defs/flexwing_msgs"
    again = _make_ws(ws)  # running it twice is harmless
    assert again.returncode == 0 and "already linked" in again.stdout, again.stdout + again.stderr
    rows = [line.split("\t") for line in _colcon(ws, "list", "--topological-order").splitlines()]
    assert [(name, kind) for name, _path, kind in rows] == [
        ("flexwing_msgs", "(ros.ament_cmake)"), ("flexwing_ros", "(ros.ament_python)")]
    # colcon graph: flexwing_ros depends on flexwing_msgs (package.xml exec_depend)
    graph = _colcon(ws, "graph").splitlines()
    assert [line.split()[0] for line in graph] == ["flexwing_msgs", "flexwing_ros"]
    assert graph[0].split()[1] == "+*"
    deps = _colcon(ws, "info", "flexwing_ros")
    assert "flexwing_msgs" in deps and "ros2bag" in deps and "rosbag2_storage_mcap" in deps


@pytest.mark.skipif(shutil.which("make") is None or shutil.which("git") is None, reason="needs make and git")
def test_the_workspace_command_works_under_another_clone_name_and_refuses_to_clobber(tmp_path):
    ws = _clone(tmp_path, "wing")
    (ws / "src" / "flexwing_msgs").mkdir()  # something else is already there
    res = _make_ws(ws, "wing")
    assert res.returncode == 2 and "move it away" in res.stdout, res.stdout + res.stderr
    (ws / "src" / "flexwing_msgs").rmdir()
    assert _make_ws(ws, "wing").returncode == 0
    assert _colcon(ws, "list", "--names-only", "--topological-order").split() == ["flexwing_msgs", "flexwing_ros"]
    # outside a workspace's src/ it links nothing
    out = tmp_path / "elsewhere"
    (ws / "src" / "wing").rename(out)
    res = subprocess.run(["make", "-s", "-C", str(out), "ws"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and "src/" in res.stdout
    assert not (tmp_path / "flexwing_msgs").exists()


@pytest.mark.skipif(shutil.which("git") is None, reason="needs git")
def test_without_the_command_colcon_finds_only_flexwing_ros(tmp_path):
    # why the command is needed: colcon does not look inside a package for another one
    ws = _clone(tmp_path)
    assert _colcon(ws, "list", "--names-only").split() == ["flexwing_ros"]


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
