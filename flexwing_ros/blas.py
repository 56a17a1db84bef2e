"""How many threads the BLAS/LAPACK and OpenMP libraries of a solver process may use.

Our dense linear algebra is small (a few hundred unknowns: the bound-lattice LU, the beam's
Cholesky and Newton solves). OpenBLAS splits even these over every core, and on a loaded 2-core
machine its spinning threads then fight the other processes of the graph (and each other): one
256 x 256 LU was seen to take 0.18 s instead of a millisecond. One thread per process is therefore
the default (``run.blas_threads``); the graph's parallelism comes from its processes, not BLAS.

The limit is applied with threadpoolctl to the libraries already loaded, so it works after numpy
has been imported (environment variables such as ``OPENBLAS_NUM_THREADS`` are read only when a
library loads). numpy and scipy ship separate OpenBLAS builds: both are loaded first so both are
limited.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

__all__ = ["DEFAULT_BLAS_THREADS", "blas_thread_counts", "blas_threads", "limit_blas_threads"]

#: Threads per solver process unless the config's ``run.blas_threads`` says otherwise.
DEFAULT_BLAS_THREADS = 1


def _load_libraries() -> None:
    import numpy  # noqa: F401 - loads numpy's OpenBLAS
    import scipy.linalg  # noqa: F401 - loads scipy's own OpenBLAS

    try:  # numba's OpenMP/TBB layer, if a kernel ever runs parallel; absent: nothing to limit
        import numba  # noqa: F401
    except ImportError:  # pragma: no cover - numba is a dependency
        pass


def limit_blas_threads(threads: int = DEFAULT_BLAS_THREADS) -> None:
    """Limit every BLAS and OpenMP library of this process to ``threads`` threads, for good.

    Raises:
        ValueError: ``threads`` is not a whole number >= 1.
    """
    from threadpoolctl import threadpool_limits

    threads = _checked(threads)
    _load_libraries()
    threadpool_limits(limits=threads)


@contextlib.contextmanager
def blas_threads(threads: int = DEFAULT_BLAS_THREADS) -> Iterator[None]:
    """Limit the BLAS and OpenMP threads for the ``with`` block, then restore the previous limits."""
    from threadpoolctl import threadpool_limits

    threads = _checked(threads)
    _load_libraries()
    with threadpool_limits(limits=threads):
        yield


def blas_thread_counts() -> dict[str, int]:
    """Threads each loaded BLAS/OpenMP library may use now, by library file name (for reports)."""
    from pathlib import Path

    from threadpoolctl import threadpool_info

    return {Path(info["filepath"]).name: int(info["num_threads"]) for info in threadpool_info()}


def _checked(threads: int) -> int:
    if isinstance(threads, bool) or int(threads) != threads or threads < 1:
        raise ValueError(f"BLAS threads must be a whole number >= 1, got {threads!r}")
    return int(threads)
