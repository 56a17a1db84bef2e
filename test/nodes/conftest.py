"""Fixtures of the node-graph tests: a small, fast tunnel config."""

from __future__ import annotations

from pathlib import Path

import pytest

from flexwing_ros.config import load_config

SMALL = Path(__file__).resolve().parent / "small.yaml"


@pytest.fixture(scope="session")
def small_cfg():
    """8 elements, 2 chordwise panels, a 4-chord wake, 0.04 s: a whole graph in a few seconds."""
    return load_config(SMALL)


@pytest.fixture(scope="session")
def small_run(small_cfg, tmp_path_factory):
    """One inproc run of the small config, shared by the read-only tests."""
    from flexwing_ros.tunnel_graph import run_tunnel

    out = tmp_path_factory.mktemp("runs") / "small"
    summary = run_tunnel(small_cfg, out, transport="inproc")
    return out, summary
