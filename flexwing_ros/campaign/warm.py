"""Warm a Dask worker before it takes cases: the package imported, the compiled kernels loaded.

A fresh worker process pays about 1.5 s before its first case can start stepping: importing the
package, numba and the solvers, and loading the compiled step kernels from numba's cache. Paid
inside the first case, that time counts against the case and skews the progress line's ETA; paid
at worker start (a Dask preload, which runs before the worker joins the scheduler), every case
runs warm, and a worker that replaces a dead one is warm before it takes the retried case.

The embedded LocalCluster preloads this module. For workers you start yourself::

    dask worker tcp://HOST:8786 --nthreads 1 --preload flexwing_ros.campaign.warm

Warming is a short tunnel run of the default config (two steps, no bag, nothing printed), so it
loads what a run's set-up and steps load. It changes no result: the kernels are pure, and every
case builds its own models and random streams from its own config and seed. A warm-up that fails
is logged and ignored: the first case then pays the import, as without it.
"""

from __future__ import annotations

import contextlib
import io
import logging
import time
from typing import Any

log = logging.getLogger(__name__)


def warm() -> float:
    """Import and load what a case needs; returns the seconds it took."""
    t0 = time.perf_counter()
    from flexwing_ros.config import DEFAULT_CONFIG, load_config
    from flexwing_ros.tunnel_graph import run_tunnel

    cfg = load_config(DEFAULT_CONFIG)
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        run_tunnel(cfg, None, transport="inproc", duration=2 * cfg.run.dt)  # two steps, no bag
    return time.perf_counter() - t0


def dask_setup(worker: Any = None) -> None:
    """The Dask preload hook: warm this worker (best effort)."""
    try:
        took = warm()
    except Exception as exc:  # noqa: BLE001 - a warm-up is an optimization; the cases still run cold
        log.warning("flexwing worker warm-up failed (%s: %s); its first case will import and load instead",
                    type(exc).__name__, exc)
        return
    log.info("flexwing worker warmed in %.2f s", took)
