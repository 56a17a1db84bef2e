"""Instrument models of the emulated test rig (paper sections 3.2-3.4): gust generator with its
servo, FBG interrogator, ADXL345 accelerometer, the strain-displacement transformation (SDT), and
the comparison of reconstructed shapes with the truth. Pure numerics; the nodes wrap these objects."""

from __future__ import annotations

from typing import Any

#: where each public name lives; imported on first use, so that importing a light module of
#: this package (its settings) does not load the numerics (scipy, numba) of the others
_WHERE = {
    "Adxl345": "adxl345",
    "Adxl345Sample": "adxl345",
    "Adxl345Settings": "settings",
    "Adxl345State": "adxl345",
    "FbgInterrogator": "fbg",
    "FbgSample": "fbg",
    "FbgSettings": "settings",
    "FbgState": "fbg",
    "GustGenerator": "gust_generator",
    "GustSample": "gust_generator",
    "GustSettings": "settings",
    "GustState": "gust_generator",
    "RunMetrics": "compare",
    "ServoSettings": "settings",
    "compare_run": "compare",
    "discrete_vortex_gust": "gust_generator",
    "gust_coefficient": "gust_generator",
    "phase_lag": "compare",
    "resample": "compare",
    "specific_force": "adxl345",
}

__all__ = sorted(_WHERE)


def _load(module: str) -> Any:
    """The submodule ``module`` of this package, imported (the import system's own call: the rig's
    core imports numerics and the standard library's basics only, test/rig/test_rig_boundaries.py)."""
    return __import__(f"{__name__}.{module}", fromlist=["__name__"])


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:  # a submodule (``import flexwing_ros.core.X`` used to load them all) or nothing
        if not name.startswith("__"):
            try:
                return _load(name)
            except ModuleNotFoundError as exc:
                if exc.name != f"{__name__}.{name}":
                    raise
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(_load(module), name)
    globals()[name] = value  # the next access is a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))
