"""Workers of the embedded cluster are warm before they take a case (flexwing_ros.campaign.warm)."""

from __future__ import annotations

import logging

import pytest

from flexwing_ros.campaign import warm


def _kernels_loaded() -> dict[str, int]:
    """In the worker: how many compiled signatures the coupled step's kernels hold."""
    from flexwing_ros.core.aero import _step as aero_step
    from flexwing_ros.core.beam import _step as beam_step

    return {"uvlm": len(aero_step.solve_kernel.signatures), "newmark": len(beam_step.newmark_kernel.signatures)}


@pytest.mark.slow
def test_embedded_workers_load_the_step_kernels_before_their_first_case():
    from flexwing_ros.cluster import dask_client

    with dask_client(workers=1) as (client, _):
        loaded = client.run(_kernels_loaded)  # runs beside the worker's tasks: no case has run
    (counts,) = loaded.values()
    assert counts["uvlm"] >= 1 and counts["newmark"] >= 1


def test_a_failed_warm_up_is_logged_and_the_worker_starts(monkeypatch, caplog):
    def broken() -> float:
        raise OSError("no space left on device")

    monkeypatch.setattr(warm, "warm", broken)
    with caplog.at_level(logging.WARNING, logger=warm.__name__):
        assert warm.dask_setup(None) is None
    assert "warm-up failed (OSError: no space left on device)" in caplog.text


def test_the_cluster_teardown_keeps_its_callback_tracebacks_off_the_terminal(monkeypatch, caplog):
    """A campaign stopped by SIGTERM closes the client while comms are in flight; tornado then logs
    each failed callback with a traceback (a CI run showed one under load). dask_client's teardown
    keeps those loggers to CRITICAL while it closes, and restores their levels after."""
    import distributed

    from flexwing_ros import cluster

    close = distributed.Client.close
    ours: list = []

    def noisy_close(self, *args, **kwargs):
        if self in ours:  # only this cluster's client (another test's, collected now, closes too)
            logging.getLogger("tornado.application").error("Exception in callback", exc_info=RuntimeError("comm closed"))
        return close(self, *args, **kwargs)

    monkeypatch.setattr(distributed.Client, "close", noisy_close)
    with caplog.at_level(logging.WARNING):
        with cluster.dask_client(workers=1) as (client, _):
            ours.append(client)
            logging.getLogger("tornado.application").error("a real error while running")
            before = {n: logging.getLogger(n).level for n in cluster.TEARDOWN_LOGGERS}  # as the run left them
    messages = [r.getMessage() for r in caplog.records if r.name == "tornado.application"]
    assert messages == ["a real error while running"]  # the teardown's is kept quiet, the run's is not
    assert {n: logging.getLogger(n).level for n in cluster.TEARDOWN_LOGGERS} == before
