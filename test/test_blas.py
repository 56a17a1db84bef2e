"""One BLAS thread per solver process by default (``run.blas_threads``): inproc, dds, analyses."""

from __future__ import annotations

import dataclasses
import functools
import json
import os
import subprocess
from pathlib import Path

import pytest
from threadpoolctl import threadpool_limits

from flexwing_ros.blas import blas_thread_counts, blas_threads, limit_blas_threads

HERE = Path(__file__).resolve().parent
SMALL = HERE / "nodes" / "small.yaml"


def _probe_lines(path: Path) -> list[dict[str, int]]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def _two_libraries(counts: dict[str, int]) -> None:
    # numpy and scipy each ship their own OpenBLAS: a limit that reaches only one is no limit
    assert sum("openblas" in name for name in counts) >= 2, counts


def test_limit_reaches_scipy_even_before_it_is_imported(python):
    """A fresh process, numpy loaded, scipy not yet: both libraries end at 1 thread."""
    code = (
        "import json, numpy\n"
        "from flexwing_ros.blas import limit_blas_threads, blas_thread_counts\n"
        "limit_blas_threads(1)\n"
        "import scipy.linalg\n"
        "print(json.dumps(blas_thread_counts()))\n"
    )
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    out = subprocess.run([python, "-c", code], check=True, capture_output=True, text=True, env=env).stdout
    counts = json.loads(out)
    _two_libraries(counts)
    assert set(counts.values()) == {1}, counts


def test_context_restores_the_previous_limit():
    with threadpool_limits(limits=2):
        with blas_threads(1):
            assert set(blas_thread_counts().values()) == {1}
        assert set(blas_thread_counts().values()) == {2}


@pytest.mark.parametrize("bad", [0, -1, 1.5, True])
def test_bad_thread_counts_are_refused(bad):
    with pytest.raises(ValueError, match="whole number >= 1"):
        limit_blas_threads(bad)


def _small_cfg(threads: int):
    from flexwing_ros.config import load_config

    cfg = load_config(SMALL)
    return dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, duration=0.01, blas_threads=threads))


@pytest.mark.parametrize("threads", [1, 2])
def test_inproc_graph_runs_with_the_configured_threads(tmp_path, threads):
    """The whole inproc graph runs under ``run.blas_threads``, whatever the process had before."""
    from blas_probe import BlasProbe  # test/ is on the path (pytest prepends it)

    from flexwing_ros.tunnel_graph import run_tunnel

    out = tmp_path / "probe.jsonl"
    with threadpool_limits(limits=3 - threads):  # start from the other value: the run must change it
        run_tunnel(_small_cfg(threads), tmp_path / "bag", transport="inproc",
                   extra_factories=[functools.partial(BlasProbe, out=str(out))])
    (counts,) = _probe_lines(out)
    _two_libraries(counts)
    assert set(counts.values()) == {threads}, counts


@pytest.mark.slow
def test_every_dds_node_process_has_one_blas_thread(tmp_path, dds_domain):
    """Each dds child limits its own BLAS: the limit is applied after the fork, in the child."""
    from blas_probe import BlasProbe

    from flexwing_ros.tunnel_graph import run_tunnel

    out = tmp_path / "probe.jsonl"
    run_tunnel(_small_cfg(1), tmp_path / "bag", transport="dds",
               extra_factories=[functools.partial(BlasProbe, out=str(out))])
    (counts,) = _probe_lines(out)
    _two_libraries(counts)
    assert set(counts.values()) == {1}, counts


def test_analyses_run_with_one_blas_thread(run_cli, tmp_path, monkeypatch):
    """`flexwing analyze ...` limits its process before it solves anything."""
    from flexwing_ros.core import beam  # the analysis imports its solver from here when it runs

    seen: list[dict[str, int]] = []
    original = beam.modal_analysis

    def spy(*args, **kwargs):
        seen.append(blas_thread_counts())
        return original(*args, **kwargs)

    monkeypatch.setattr(beam, "modal_analysis", spy)
    with threadpool_limits(limits=2):
        code, _, err = run_cli("analyze", "modal", SMALL, "--json", tmp_path / "m.json")
    assert code == 0, err
    assert seen and set(seen[0].values()) == {1}, seen
