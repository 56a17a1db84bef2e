"""The Dask cluster every parallel command runs on: an embedded LocalCluster on loopback, or a
scheduler the user started.

The embedded cluster has one worker process per core (or ``workers``), one thread per worker and
one BLAS thread in each (the solvers' dense systems are small: more threads only fight over the
cores). Each worker warms itself before it joins (``flexwing_ros.campaign.warm``, a Dask preload:
the package imported and the compiled kernels loaded), so no case pays that. A worker holds only the task it runs (worker saturation 1), so a worker that dies under a
task is never counted against the tasks queued behind it; a task under which workers died twice
fails (``allowed-failures`` 1: one retry).
"""

from __future__ import annotations

import contextlib
import importlib.util
import logging
import os
from collections.abc import Iterator
from typing import Any

from flexwing_ros.errors import UsageError

#: A worker may die under a task once; the second death fails it.
ALLOWED_WORKER_DEATHS = 1
#: A task no worker can run for this long fails (every worker died and none came back: a nanny
#: gives up on a worker that cannot start, e.g. on a machine too loaded to import in time) rather
#: than waiting for ever.
NO_WORKERS_TIMEOUT = "600s"
#: Dask settings of the embedded cluster, whose defaults are for interactive use with a dashboard:
#: - no statistical profiler in the workers (it samples the case's stack every 10 ms, holding the
#:   GIL the case needs; only the dashboard shows it, and it needs bokeh);
#: - the event-loop health tick every second instead of every 20 ms (it only logs a stall);
#: - the memory monitors (worker and nanny) every second instead of every 100 ms: a worker above
#:   its memory limit is still restarted, a second later;
#: - the system monitor (the dashboard's CPU and I/O plots) every 5 s instead of 0.5 s;
#: - no work stealing: with a saturation of 1 a worker holds only the case it runs, so no worker
#:   has queued cases for another to steal.
#: A scheduler the user started keeps its own settings.
QUIET = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.scheduler.work-stealing": False,
}
#: the preload that warms each embedded worker (workers a user starts take it with --preload)
WARM_PRELOAD = "flexwing_ros.campaign.warm"
ONE_THREAD_ENV = {k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")}


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def dashboard_address() -> str | None:
    """The dashboard on a free loopback port when bokeh (which it needs) is installed, else none."""
    return "127.0.0.1:0" if importlib.util.find_spec("bokeh") is not None else None


@contextlib.contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[tuple[Any, dict[str, Any]]]:
    """A connected ``distributed.Client`` and what to report of it (scheduler, workers, dashboard).

    Raises:
        UsageError: the scheduler at ``scheduler`` cannot be reached.
    """
    import dask
    from distributed import Client, LocalCluster

    logging.getLogger("distributed").setLevel(logging.ERROR)
    settings = {"distributed.scheduler.allowed-failures": ALLOWED_WORKER_DEATHS,
                "distributed.scheduler.worker-saturation": 1.0,
                "distributed.scheduler.no-workers-timeout": NO_WORKERS_TIMEOUT}
    # read as the scheduler, nannies and workers start (a nanny passes its settings on to the
    # worker it restarts), so they hold after the block
    with dask.config.set({**settings, **(QUIET if scheduler is None else {})}):
        if scheduler is None:
            n = workers or default_workers()
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                                   dashboard_address=dashboard_address(), silence_logs=logging.ERROR,
                                   env=dict(ONE_THREAD_ENV), preload=[WARM_PRELOAD])
            try:
                client = Client(cluster)
            except BaseException:
                cluster.close()
                raise
            info: dict[str, Any] = {"scheduler": "LocalCluster", "workers": n}
            if dashboard_address() is not None:
                info["dashboard"] = client.dashboard_link
        else:
            cluster = None
            try:
                client = Client(scheduler, timeout=10)
            except (OSError, TimeoutError) as exc:
                raise UsageError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
            info = {"scheduler": scheduler, "workers": len(client.scheduler_info().get("workers", {}))}
            if client.dashboard_link:
                info["dashboard"] = client.dashboard_link
    try:
        yield client, info
    finally:
        # Closing while futures are cancelled (a campaign stopped by SIGINT/SIGTERM) makes
        # in-flight comms fail inside tornado's and asyncio's callbacks, which log them with a
        # traceback: shutdown noise, not the user's results, so it is kept off the terminal.
        with _quiet(TEARDOWN_LOGGERS):
            client.close()
            if cluster is not None:
                cluster.close()


#: loggers that report the failed callbacks of a cluster being torn down
TEARDOWN_LOGGERS = ("tornado.application", "asyncio", "distributed")


@contextlib.contextmanager
def _quiet(names: tuple[str, ...]) -> Iterator[None]:
    """Only CRITICAL records from the loggers ``names`` inside the block; their levels restored after."""
    loggers = [logging.getLogger(n) for n in names]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)
