"""The one switch between the compiled (numba) kernels and their numpy references.

Every compiled kernel of the core (the beam's per-point kinematics in :mod:`.beam._kernels`, the
Biot-Savart kernels of :mod:`.aero.biot_savart`, the rotation chain of :mod:`.rig.sdt`) asks this
module whether to compile. Numba is used when it imports and the environment variable
``FLEXWING_NO_NUMBA`` is unset or empty; otherwise every kernel runs its numpy reference, which
gives the same numbers to round-off (``test/test_backend.py`` runs the kernels both ways).

The variable is read once, at import: set it before the first ``import flexwing_ros.core``.
"""

from __future__ import annotations

import os
import sys
from typing import Any, Callable

#: The environment variable that selects the numpy references.
ENV_VAR = "FLEXWING_NO_NUMBA"

#: True when ``FLEXWING_NO_NUMBA`` asked for the numpy references.
DISABLED: bool = bool(os.environ.get(ENV_VAR))

numba: Any
try:  # pragma: no cover - exercised by whichever environment runs the tests
    if DISABLED:
        raise ImportError(f"disabled by {ENV_VAR}")
    # numba imports `coverage` (a tenth of a second) only to report jitted lines to a running
    # coverage measurement (NUMBA_JIT_COVERAGE); with none running, it is kept out of the import.
    _hide_coverage = "coverage" not in sys.modules and not os.environ.get("NUMBA_JIT_COVERAGE")
    if _hide_coverage:
        sys.modules["coverage"] = None  # type: ignore[assignment]  # `import coverage` raises ImportError
    try:
        import numba
    finally:
        if _hide_coverage and sys.modules.get("coverage", 0) is None:
            del sys.modules["coverage"]  # a later `import coverage` (pytest-cov) imports it as usual

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - numba is a dependency; the numpy path is the reference
    numba = None
    HAVE_NUMBA = False


def name() -> str:
    """``"numba"`` when the compiled kernels are in use, else ``"numpy"``."""
    return "numba" if HAVE_NUMBA else "numpy"


def why_not() -> str:
    """Why the compiled kernels are off (for error messages); empty when they are on."""
    if HAVE_NUMBA:
        return ""
    return f"{ENV_VAR} is set" if DISABLED else "numba is not installed"


def njit(*args: Any, **kwargs: Any) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """``numba.njit(*args, **kwargs)`` when compiling, else a decorator that returns the function
    unchanged (the kernel then runs as plain Python on numpy arrays)."""
    if HAVE_NUMBA:
        return numba.njit(*args, **kwargs)  # type: ignore[no-any-return]

    def keep(f: Callable[..., Any]) -> Callable[..., Any]:
        return f

    return keep


#: The kernels whose cache index this process has read (load_cached).
_CACHE_READ: set[Any] = set()


def load_cached(*kernels: Any) -> int:
    """Load, now, the machine code numba's on-disk cache holds for each compiled kernel (every
    signature an earlier run or ``make warm`` compiled for this CPU and this source), without
    calling it; returns how many were loaded.

    A cached kernel is otherwise loaded at its first call, tens of milliseconds (the beam's Newmark
    kernel ~65 ms): at the first steps of a run, which a run paced to the wall clock
    (``run.realtime_factor``) cannot absorb. The nodes call this in their set-up for the kernels
    their steps call. Numba keeps no public API for the cache's index: where its internals
    differ from what this reads, nothing is loaded here and the first call loads as before
    (``test/test_startup.py`` checks that no kernel loads once a run's graph has started).
    """
    if not HAVE_NUMBA:
        return 0
    loaded = 0
    for kernel in kernels:
        if kernel in _CACHE_READ:  # once per process: the index is a file read and an unpickling
            continue
        _CACHE_READ.add(kernel)
        try:
            cache = kernel._cache
            index = cache._cache_file._load_index()  # {(signature, codegen magic, code hashes): file}
            codegen = kernel.targetctx.codegen()
        except AttributeError:  # not a caching dispatcher, or another numba
            continue
        for key in list(index):
            sig = key[0]
            # only what is on disk for this source and this CPU: anything else would be compiled
            if sig not in kernel.overloads and cache._index_key(sig, codegen) == key:
                kernel.compile(sig)
                loaded += 1
    return loaded


__all__ = ["DISABLED", "ENV_VAR", "HAVE_NUMBA", "load_cached", "name", "njit", "why_not"]
