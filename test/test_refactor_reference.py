"""The same config and seed give the same bag as the reference (test/data/reference_small_bag:
test/nodes/small.yaml, seed 3, inproc), first recorded before the "one house" refactor.

Regenerated once since, when the beam's Newton iteration matrix came to be held from step to step
(core/beam/dynamic.py): the converged states moved within the Newton tolerance (tol 1e-8 of the
force scale) of the old ones, as a modified Newton with another matrix must. Against the old
reference: strains by 1e-9 of their largest value, strain rates by 3e-7 and strain accelerations
by 3e-6 (the same change of q times gamma/(beta dt) = 1e3 and 1/(beta dt^2) = 1e6), positions and
loads by 2e-9; the Newton iteration counts went from 2 to 3 on some steps.

Every message of every topic is compared field by field: integers, strings and bools (stamps,
frame ids, sequence numbers, flags) exactly, floats to round-off. Bytes cannot be compared across
machines: another BLAS kernel (OPENBLAS_CORETYPE) sums the solver's dot products in another
order, which changes the last bits of every float, and the implicit time stepping and Newton
iterations carry such differences from step to step.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from flexwing_ros.bag import read_messages
from flexwing_ros.config import config_from_dict, load_config, to_dict

HERE = Path(__file__).resolve().parent
REFERENCE = HERE / "data" / "reference_small_bag"
SMALL = HERE / "nodes" / "small.yaml"

# Float tolerance. Round-off of one step is ~1e-16 relative; the beam's stiffness spans EA 1e7 to
# GJ 3 (a condition number ~1e7 in the Newton solves) and 20 coupled steps accumulate it, so
# another BLAS kernel moves a value by at most ~1e-10 of its field's magnitude. A change of physics
# (a default, a damping ratio, a panel count) moves the response by 1e-4 or more. rtol 1e-9 with
# an atol of 1e-9 x the largest magnitude the field takes in the reference bag (a component that
# passes through zero is judged against the field's size, not against itself) sits between them.
RTOL = 1e-9
ATOL_SCALE = 1e-9

# Solver diagnostics whose value is round-off itself, not physics: the Newton residual left after
# convergence (BeamState.residual, 1e-11 to 5e-9 here, below the solver's tol 1e-10 x the force
# scale) is what the last correction could not remove, so another BLAS kernel changes it in its
# leading digits (seen: 5e-16 to 5e-15 under Prescott). It is judged against the size it takes in
# the reference (atol = 1 x the field's largest magnitude: the same converged order); the Newton
# iteration count, compared exactly, and every state field pin the solver's path.
DIAGNOSTICS = {("/wing/state", "residual")}


def _leaves(msg: Any, prefix: str = "") -> list[tuple[str, Any]]:
    """(field path, value) of every leaf of a decoded message, in field order."""
    fields = getattr(msg, "__dataclass_fields__", None)
    if fields is None:
        return [(prefix, msg)]
    out: list[tuple[str, Any]] = []
    for name in fields:
        value = getattr(msg, name)
        path = f"{prefix}.{name}" if prefix else name
        if isinstance(value, (list, tuple)) and value and hasattr(value[0], "__dataclass_fields__"):
            out.append((f"{path}#len", len(value)))
            for i, item in enumerate(value):
                out.extend(_leaves(item, f"{path}[{i}]"))
        else:
            out.extend(_leaves(value, path) if hasattr(value, "__dataclass_fields__") else [(path, value)])
    return out


def _is_float(value: Any) -> bool:
    if isinstance(value, np.ndarray):
        return value.dtype.kind == "f"
    if isinstance(value, (list, tuple)):
        return any(isinstance(v, float) for v in value)
    return isinstance(value, float)


def _read(bag: Path) -> dict[str, list[tuple[int, list[tuple[str, Any]]]]]:
    topics: dict[str, list[tuple[int, list[tuple[str, Any]]]]] = {}
    for m in read_messages(bag):
        topics.setdefault(m.topic, []).append((m.timestamp_ns, _leaves(m.decode())))
    return topics


#: Topics drawn for viewers from the others (docs/graph.md, the wing in 3-D), newer than the
#: reference bag: they are left out of the comparison, which proves that drawing them changes
#: nothing else. test/nodes/test_viz.py checks their contents against the recorded state.
VIEW_TOPICS = ("/aero/lattice", "/tf", "/tf_static", "/wing/markers")


def compare_bags(ref: Path, new: Path) -> list[str]:
    """Every difference between two bags beyond round-off (empty: the same run)."""
    a, b = _read(ref), _read(new)
    for topic in VIEW_TOPICS:
        if topic not in a:
            b.pop(topic, None)
    problems: list[str] = []
    if sorted(a) != sorted(b):
        problems.append(f"topics differ: {sorted(a)} against {sorted(b)}")
    for topic in sorted(set(a) & set(b)):
        ma, mb = a[topic], b[topic]
        if len(ma) != len(mb):
            problems.append(f"{topic}: {len(ma)} messages against {len(mb)}")
            continue
        scale: dict[str, float] = {}  # per field: the largest magnitude in the reference
        for _, leaves in ma:
            for path, value in leaves:
                if _is_float(value):
                    arr = np.abs(np.asarray(value, float))
                    scale[path] = max(scale.get(path, 0.0), float(arr.max()) if arr.size else 0.0)
        for i, ((ta, la), (tb, lb)) in enumerate(zip(ma, mb)):
            if ta != tb:
                problems.append(f"{topic}[{i}]: stamp {ta} against {tb}")
            if [p for p, _ in la] != [p for p, _ in lb]:
                problems.append(f"{topic}[{i}]: fields differ")
                continue
            for (path, va), (_, vb) in zip(la, lb):
                if _is_float(va) or _is_float(vb):
                    xa, xb = np.asarray(va, float), np.asarray(vb, float)
                    diagnostic = (topic, path) in DIAGNOSTICS
                    atol = (1.0 if diagnostic else ATOL_SCALE) * scale.get(path, 0.0)
                    ok = xa.shape == xb.shape and bool(np.all(np.isnan(xa) == np.isnan(xb))) and np.allclose(
                        xa, xb, rtol=0.0 if diagnostic else RTOL, atol=atol, equal_nan=True)
                    if not ok:
                        worst = float(np.max(np.abs(xa - xb))) if xa.shape == xb.shape else math.inf
                        problems.append(f"{topic}[{i}].{path}: differs by {worst:.3g} (atol {atol:.3g})")
                else:
                    same = (np.array_equal(va, vb) if isinstance(va, np.ndarray) or isinstance(vb, np.ndarray)
                            else va == vb)
                    if not same:
                        problems.append(f"{topic}[{i}].{path}: {va!r} against {vb!r}")
    return problems


def _record(cfg: Any, out: Path) -> Path:
    from flexwing_ros.tunnel_graph import run_tunnel

    run_tunnel(cfg, out, transport="inproc")
    return out


@pytest.fixture(scope="module")
def reference() -> Path:
    assert (REFERENCE / "metadata.yaml").is_file(), "the reference bag is missing"
    return REFERENCE


def test_the_small_config_records_the_reference_bag(reference, tmp_path):
    new = _record(load_config(SMALL), tmp_path / "now")
    assert compare_bags(reference, new) == []


def test_the_comparison_fails_for_another_damping_ratio(reference, tmp_path):
    """The guard can fail: 1.01 % modal damping instead of 1 % is another run."""
    data = to_dict(load_config(SMALL))
    assert data["wing"]["damping"]["modal_ratio"] == 0.01
    data["wing"]["damping"]["modal_ratio"] = 0.0101
    new = _record(config_from_dict(data), tmp_path / "damped")
    problems = compare_bags(reference, new)
    assert problems, "a 1 % change of the damping ratio went unnoticed"
    assert any("/wing/state" in p for p in problems)
