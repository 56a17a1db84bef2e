"""Config -> core objects: the one place where a config becomes a beam, a structure, a coupled
model, a tunnel run's initial condition, the rig's instruments and the transports' settings.

Nodes, analyses and commands build everything here, so a config means the same wing everywhere.
"""

from flexwing_ros.assembly.aeroelastic import build_model, initial_condition, uvlm_config
from flexwing_ros.assembly.rig import (
    adxl345,
    adxl345_settings,
    fbg_interrogator,
    fbg_settings,
    gust_amplitude,
    gust_generator,
    gust_settings,
    leading_edge_y,
    shape_sensing,
)
from flexwing_ros.assembly.structure import (
    Structure,
    beam_from_config,
    beam_sections,
    build_structure,
    damping_matrix,
    root_rotation,
    structural_model,
)
from flexwing_ros.assembly.transport import dds_settings

__all__ = [
    "Structure",
    "adxl345",
    "adxl345_settings",
    "beam_from_config",
    "beam_sections",
    "build_model",
    "build_structure",
    "damping_matrix",
    "dds_settings",
    "fbg_interrogator",
    "fbg_settings",
    "gust_amplitude",
    "gust_generator",
    "gust_settings",
    "initial_condition",
    "leading_edge_y",
    "root_rotation",
    "shape_sensing",
    "structural_model",
    "uvlm_config",
]
