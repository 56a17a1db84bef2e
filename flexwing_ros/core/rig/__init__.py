"""Instrument models of the emulated test rig (paper sections 3.2-3.4): gust generator with its
servo, FBG interrogator, ADXL345 accelerometer, the strain-displacement transformation (SDT), and
the comparison of reconstructed shapes with the truth. Pure numerics; the nodes wrap these objects."""

from flexwing_ros.core.rig.adxl345 import Adxl345, Adxl345Sample, Adxl345Settings, Adxl345State, specific_force
from flexwing_ros.core.rig.compare import RunMetrics, compare_run, phase_lag, resample
from flexwing_ros.core.rig.fbg import FbgInterrogator, FbgSample, FbgSettings, FbgState
from flexwing_ros.core.rig.gust_generator import (
    GustGenerator,
    GustSample,
    GustSettings,
    GustState,
    ServoSettings,
    discrete_vortex_gust,
    gust_coefficient,
)

__all__ = [
    "Adxl345",
    "Adxl345Sample",
    "Adxl345Settings",
    "Adxl345State",
    "FbgInterrogator",
    "FbgSample",
    "FbgSettings",
    "FbgState",
    "GustGenerator",
    "GustSample",
    "GustSettings",
    "GustState",
    "RunMetrics",
    "ServoSettings",
    "compare_run",
    "discrete_vortex_gust",
    "gust_coefficient",
    "phase_lag",
    "resample",
    "specific_force",
]
