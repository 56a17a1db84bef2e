"""Small coupled wings for the aeroelastic tests (fast: few elements and panels, short wakes)."""

from __future__ import annotations


import numpy as np

from flexwing_ros.assembly import root_rotation
from flexwing_ros.core.aero import UVLMConfig
from flexwing_ros.core.aeroelastic import AeroelasticModel, ChordwiseLayout
from flexwing_ros.core.beam import BeamSections, PointMass, StrainBeam, modal_damping_matrix


def tunnel_wing(
    *,
    elements: int = 6,
    panels: int = 2,
    alpha_deg: float = 3.0,
    gravity: bool = False,
    density: float = 1.225,
    wake_chords: float = 5.0,
    stiffness_scale: float = 1.0,
    damping_ratio: float | None = None,
    tip_mass: bool = True,
) -> AeroelasticModel:
    """A coarse model of the tunnel wing (the spar of Meng et al. 2021, span 0.9 m, chord 0.1 m)."""
    span, chord = 0.9, 0.1
    pms = (PointMass(s=span, mass=0.062, inertia=np.diag([2.07e-4, 1e-6, 2.07e-4])),) if tip_mass else ()
    sec = BeamSections.uniform(
        span, elements, EA=1.1e7, GA2=None, GA3=None, GJ=3.09 * stiffness_scale, EI2=2.07 * stiffness_scale,
        EI3=1125.0 * stiffness_scale, mass=0.55, inertia=(1.6e-4, 0.0, 1.6e-4), point_masses=pms,
        root_rotation=root_rotation(alpha_deg),
    )
    beam = StrainBeam(sec)
    damping = None if damping_ratio is None else modal_damping_matrix(beam, damping_ratio)
    uvlm = UVLMConfig(density=density, wake_length_chords=wake_chords, reference_chord=chord,
                      reference_area=span * chord)
    g = np.array([9.81, 0.0, 0.0]) if gravity else np.zeros(3)
    return AeroelasticModel(beam, ChordwiseLayout.uniform(chord, 0.5, panels), uvlm, g, damping, chord)
