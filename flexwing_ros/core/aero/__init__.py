"""Aerodynamics of the numerical core: the unsteady vortex lattice method (paper section 2.2).

Lattice geometry (:class:`VortexLattice`), Biot-Savart kernels on flat arrays, the steady solve
(:class:`SteadyVLM`), the unsteady solve with a fixed wake (:class:`UnsteadyVLM`, explicit
:class:`AeroState`), loads from the unsteady Bernoulli equation (:class:`AeroResult`) and gust
fields. See docs/uvlm.md.
"""

from __future__ import annotations

from typing import Any

#: where each public name lives; imported on first use, so that importing a light module of
#: this package (its settings) does not load the numerics (scipy, numba) of the others
_WHERE = {
    "HAVE_NUMBA": "biot_savart",
    "AeroResult": "solver",
    "AeroState": "solver",
    "AeroStep": "solver",
    "GustField": "gust",
    "Mirror": "settings",
    "OneMinusCosineGust": "gust",
    "SampledGust": "gust",
    "SharpEdgedGust": "gust",
    "SinusoidalGust": "gust",
    "SteadyVLM": "solver",
    "UVLMConfig": "settings",
    "UnsteadyVLM": "solver",
    "VortexLattice": "lattice",
    "grid_influence": "lattice",
    "grid_velocity_sum": "lattice",
    "mean_chord": "settings",
    "merge_starts": "solver",
    "trefftz_drag": "solver",
    "rectangular_grid": "wing",
    "ring_influence": "biot_savart",
    "segment_influence": "biot_savart",
    "segment_influence_numba": "biot_savart",
    "segment_influence_numpy": "biot_savart",
    "segment_velocity": "biot_savart",
    "segment_velocity_numba": "biot_savart",
    "segment_velocity_numpy": "biot_savart",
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
