"""The package's layers, enforced on the import statements of every module.

The order (each layer may import the layers to its left, never one to its right):

    core <- config <- assembly <- {nodes, analysis} <- tunnel_graph <- campaign <- commands <- cli

``nodes`` and ``analysis`` sit side by side and import neither each other. Infrastructure
(transport, msgs, convert, bag, errors, blas, stopping, outputs, names, cluster, the package's
``__init__``) may be
used by every layer above the core, imports only the core and other infrastructure, and the core
never imports it. The core imports no middleware or bag library either.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "flexwing_ros"
CORE = PACKAGE / "core"
MIDDLEWARE = ("rclpy", "rosbags", "mcap", "mcap_ros2", "cyclonedds")

#: layer rank of each top-level unit of the package (a module or a subpackage)
LAYERS = {
    "core": 0,
    "config": 1,
    "assembly": 2,
    "nodes": 3, "analysis": 3,
    "tunnel_graph": 4,
    "campaign": 5,
    "commands": 6, "cli": 7,
}
INFRASTRUCTURE = {
    "transport", "msgs", "_std_types", "convert", "bag", "errors", "blas", "stopping", "outputs", "names", "cluster",
    "__init__",
}

#: the core raises the package's error types: ``errors`` is a leaf (it imports nothing of the
#: package, checked below), so the core still depends on no other part of the house.
CORE_MAY_RAISE = {"errors"}

def _imports(path: Path, root: Path) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in ``path`` (``root`` is the package's parent)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.extend((node.lineno, alias.name) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against the package
                parts = path.relative_to(root).with_suffix("").parts[: -node.level]
                base = ".".join(parts)
                found.append((node.lineno, f"{base}.{node.module}" if node.module else base))
            elif node.module:
                if node.module == "flexwing_ros":  # from flexwing_ros import bag, assembly, __version__
                    found.extend((node.lineno, "flexwing_ros" if alias.name.startswith("__") else
                                  f"flexwing_ros.{alias.name}") for alias in node.names)
                else:
                    found.append((node.lineno, node.module))
        elif isinstance(node, ast.Call) and getattr(node.func, "id", "") == "__import__":
            if node.args and isinstance(node.args[0], ast.Constant):
                found.append((node.lineno, str(node.args[0].value)))
    return found


def _unit(dotted: str) -> str | None:
    """The top-level unit of a flexwing_ros module name (None outside the package)."""
    parts = dotted.split(".")
    if parts[0] != "flexwing_ros":
        return None
    return parts[1] if len(parts) > 1 else "__init__"


def _violations(package: Path) -> list[str]:
    """Every import of a module of ``package`` that breaks the layering."""
    root = package.parent
    bad = []
    for path in sorted(package.rglob("*.py")):
        rel = path.relative_to(package).with_suffix("").parts
        module = ".".join(rel)
        unit = rel[0] if len(rel) > 1 or rel[0] != "__init__" else "__init__"
        if unit not in LAYERS and unit not in INFRASTRUCTURE:
            bad.append(f"{module}: in no layer (add it to LAYERS or INFRASTRUCTURE)")
            continue
        for line, name in _imports(path, root):
            where = f"{path.relative_to(root)}:{line} imports {name}"
            if unit == "core" and name.split(".")[0] in MIDDLEWARE:
                bad.append(where)
                continue
            target = _unit(name)
            if target is None or target == unit:
                continue
            if target not in LAYERS and target not in INFRASTRUCTURE:
                bad.append(f"{where} (in no layer)")
                continue
            if target in INFRASTRUCTURE:
                if unit == "core" and target not in CORE_MAY_RAISE:
                    bad.append(f"{where} (the core uses no infrastructure)")
                continue
            if unit in INFRASTRUCTURE:
                if target != "core":
                    bad.append(f"{where} (infrastructure imports only the core and infrastructure)")
                continue
            mine, theirs = LAYERS[unit], LAYERS[target]
            if theirs > mine or (theirs == mine and target != unit):
                bad.append(f"{where} (layer {target} is above or beside {unit})")
    return bad


def test_the_package_keeps_its_layers():
    assert CORE.is_dir()
    assert _violations(PACKAGE) == []


def test_errors_is_a_leaf():
    """What the core may import of the infrastructure imports nothing of the package itself."""
    for unit in CORE_MAY_RAISE:
        assert [n for _, n in _imports(PACKAGE / f"{unit}.py", PACKAGE.parent) if _unit(n) is not None] == []


def test_the_scan_catches_a_violation(tmp_path):
    """The guard itself must be able to fail, for each kind of violation."""
    pkg = tmp_path / "flexwing_ros"
    for sub in ("core", "nodes", "analysis", "assembly", "campaign", "commands"):
        (pkg / sub).mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "core" / "bad.py").write_text(
        "import numpy\nfrom rosbags.typesys import Stores\nimport cyclonedds.domain\n"
        "from flexwing_ros import msgs\nfrom flexwing_ros.config import Config\nfrom flexwing_ros import errors\n")
    (pkg / "core" / "good.py").write_text("from flexwing_ros.core import bad\nfrom . import bad\n")
    (pkg / "assembly" / "up.py").write_text("from flexwing_ros.nodes.aero import AeroNode\n")
    (pkg / "nodes" / "side.py").write_text("from flexwing_ros.analysis import wing\nfrom flexwing_ros import assembly\n")
    (pkg / "analysis" / "up.py").write_text("from ..tunnel_graph import run_tunnel\nimport flexwing_ros.commands.common\n")
    (pkg / "campaign" / "up.py").write_text("from flexwing_ros.cli import main\nfrom flexwing_ros.tunnel_graph import x\n")
    (pkg / "msgs.py").write_text("from flexwing_ros.config import Config\nfrom flexwing_ros.core import beam\n")
    (pkg / "stray.py").write_text("")
    found = _violations(pkg)
    assert len(found) == 11, found
    assert sum("rosbags" in v or "cyclonedds" in v for v in found) == 2
    assert any("core/bad.py:4" in v and "no infrastructure" in v for v in found)
    assert any("core/bad.py:5" in v for v in found)
    assert any("assembly/up.py" in v for v in found)
    assert any("nodes/side.py:1" in v for v in found)
    assert sum("analysis/up.py" in v for v in found) == 2
    assert any("campaign/up.py:1" in v for v in found)
    assert any("msgs.py:1" in v for v in found)
    assert any(v.startswith("stray") for v in found)


@pytest.mark.parametrize("module", ["flexwing_ros.core", "flexwing_ros.config", "flexwing_ros.errors"])
def test_core_and_config_import_without_middleware(module, python):
    import subprocess

    code = (
        f"import sys, {module}\n"
        "bad = [m for m in ('rclpy', 'rosbags', 'mcap', 'cyclonedds') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([python, "-c", code], check=True)
