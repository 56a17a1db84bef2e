"""Aerodynamics of the numerical core: the unsteady vortex lattice method (paper section 2.2).

Lattice geometry (:class:`VortexLattice`), Biot-Savart kernels on flat arrays, the steady solve
(:class:`SteadyVLM`), the unsteady solve with a fixed wake (:class:`UnsteadyVLM`, explicit
:class:`AeroState`), loads from the unsteady Bernoulli equation (:class:`AeroResult`) and gust
fields. See docs/uvlm.md.
"""

from __future__ import annotations

from flexwing_ros.core._lazy import lazy_exports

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
__getattr__, __dir__ = lazy_exports(__name__, _WHERE, globals())
