"""The high-altitude long-endurance (HALE) wing of Patil, Hodges & Cesnik (J. Aircraft 38(1), 2001).

Semi-span 16 m, chord 1 m, elastic axis and mass centre at mid-chord, m = 0.75 kg/m, torsional
inertia 0.1 kg m, GJ = 1e4 N m^2, flap EI = 2e4 N m^2, chordwise EI = 4e6 N m^2, air at 20 km
(rho = 0.0889 kg/m^3). The root is a symmetry plane (the full wing spans 32 m).
"""

from __future__ import annotations


import numpy as np

from flexwing_ros.assembly import root_rotation
from flexwing_ros.core.aero import UVLMConfig
from flexwing_ros.core.aeroelastic import AeroelasticModel, ChordwiseLayout
from flexwing_ros.core.beam import BeamSections, StrainBeam

#: Patil, Hodges & Cesnik 2001, Table 2 (linear, about the undeformed wing, strip theory with
#: finite-state inflow): flutter speed m/s, flutter frequency rad/s, divergence speed m/s.
PATIL_FLUTTER_SPEED = 32.21
PATIL_FLUTTER_OMEGA = 22.61
PATIL_DIVERGENCE_SPEED = 37.29


def hale_wing(*, elements: int = 16, panels: int = 4, alpha_deg: float = 0.0, wake_chords: float = 10.0) -> AeroelasticModel:
    span, chord = 16.0, 1.0
    sec = BeamSections.uniform(
        span, elements, EA=None, GA2=None, GA3=None, GJ=1.0e4, EI2=2.0e4, EI3=4.0e6, mass=0.75,
        inertia=(0.1, 0.0, 0.1), root_rotation=root_rotation(alpha_deg),
    )
    uvlm = UVLMConfig(density=0.0889, wake_length_chords=wake_chords, mirror_root=True, reference_chord=chord,
                      reference_area=span * chord)
    return AeroelasticModel(StrainBeam(sec), ChordwiseLayout.uniform(chord, 0.5, panels), uvlm, np.zeros(3), None, chord)
