"""Instrument models of the emulated test rig (paper sections 3.2-3.4): gust generator with its
servo, FBG interrogator, ADXL345 accelerometer, the strain-displacement transformation (SDT), and
the comparison of reconstructed shapes with the truth. Pure numerics; the nodes wrap these objects."""

from __future__ import annotations

from flexwing_ros.core._lazy import lazy_exports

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
__getattr__, __dir__ = lazy_exports(__name__, _WHERE, globals())
