"""The rig core and the SDT import numerics only (docs/architecture.md: core/ is pure numerics; numba
compiles kernels, as in the beam and UVLM cores)."""

from __future__ import annotations

import ast
from pathlib import Path

import flexwing_ros

# os: only for FLEXWING_NO_NUMBA, read as the beam kernels read it
ALLOWED = {"numpy", "scipy", "numba", "os", "logging", "dataclasses", "functools", "math", "typing", "collections", "__future__"}


def test_rig_core_imports_only_numerics() -> None:
    root = Path(flexwing_ros.__file__).parent / "core"
    files = sorted((root / "rig").glob("*.py"))  # the SDT lives in core/rig/sdt.py
    assert len(files) >= 5
    for f in files:
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""] if node.level == 0 else []
            else:
                continue
            for name in names:
                inside = name.startswith(("flexwing_ros.core", "flexwing_ros.errors"))
                assert inside or name.split(".")[0] in ALLOWED, f"{f.name} imports {name}"
    src = "".join(f.read_text() for f in files)
    assert "print(" not in src  # the core logs, never prints
