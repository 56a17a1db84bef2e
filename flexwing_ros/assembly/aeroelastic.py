"""From a config to the coupled aeroelastic model and a tunnel run's
initial condition.

The beam comes from ``wing`` through :func:`flexwing_ros.assembly.structure.build_structure`
(sections, point masses, root angle of attack as the root rotation, damping), the lattice from
``aero``. The root angle of attack is a nose-up rotation of the root section about the spar (frame
B's X): it raises the leading edge toward +Z, so C_BG(root) has columns G1 = X,
G2 = (0, cos a, -sin a), G3 = (0, sin a, cos a).

The initial condition of a tunnel run is by default the paper's: the static aeroelastic
equilibrium at the starting speed (with gravity), so the run starts from rest in its steady state;
a structural-only config starts from the static deflection under gravity. With
``run.initial_state: undeformed`` it is the undeformed wing at rest (an impulsive start).
"""

from __future__ import annotations

import numpy as np

from flexwing_ros.assembly.fields import shared_fields
from flexwing_ros.assembly.structure import Structure, build_structure
from flexwing_ros.config import Config, tunnel_speed
from flexwing_ros.core.aero import UVLMConfig
from flexwing_ros.core.aeroelastic.coupling import AeroLoads
from flexwing_ros.core.aeroelastic.mapping import ChordwiseLayout
from flexwing_ros.core.aeroelastic.model import AeroelasticModel
from flexwing_ros.core.beam import BeamState, StaticSolver
from flexwing_ros.errors import UsageError


def uvlm_config(cfg: Config) -> UVLMConfig:
    """The UVLM settings of ``cfg.aero`` (reference area span x chord, reference chord the chord)."""
    aero, wing = cfg.aero, cfg.wing
    if aero is None:
        raise UsageError("this analysis needs an `aero` section in the config")
    return UVLMConfig(**shared_fields(aero, UVLMConfig), reference_chord=wing.chord, reference_area=wing.chord * wing.span)


def build_model(cfg: Config, *, root_alpha_deg: float | None = None, elements: int | None = None) -> AeroelasticModel:
    """The coupled model of ``cfg`` (needs an ``aero`` section).

    Raises:
        UsageError: no ``aero`` section, or a lattice the coupling does not support.
    """
    if cfg.aero is None:
        raise UsageError("this analysis needs an `aero` section in the config")
    wing = cfg.wing
    n = wing.elements if elements is None else int(elements)
    if cfg.aero.spanwise_panels not in (None, n):
        raise UsageError("aero.spanwise_panels must be null or equal wing.elements: the lattice strips coincide "
                         "with the beam elements (the paper's mapping)")
    structure = build_structure(wing, root_alpha_deg=root_alpha_deg, elements=n)
    uvlm = uvlm_config(cfg)
    layout = ChordwiseLayout.uniform(wing.chord, wing.elastic_axis, cfg.aero.chordwise_panels)
    return AeroelasticModel(structure.beam, layout, uvlm, structure.gravity_vector, structure.damping, wing.chord)


def initial_condition(cfg: Config, model: Structure) -> BeamState:
    """The state a tunnel run starts from (at rest, t = 0), with consistent accelerations.

    ``run.initial_state: undeformed``: the undeformed wing, under gravity and the loads of the
    UVLM at rest (zero: no circulation yet), so the accelerations at t = 0 are gravity's alone.
    """
    beam = model.beam
    speed = tunnel_speed(cfg.tunnel, 0.0) if cfg.tunnel is not None else 0.0
    part = model.structure_part()
    n_nodes = beam.n_elements + 1
    if cfg.run.initial_state == "undeformed":
        return part.initial_state(np.zeros(beam.n_dof), None, AeroLoads.zero(n_nodes), 0.0)
    if cfg.aero is not None and speed > 0.0 and not cfg.wing.rigid:
        from flexwing_ros.core.aeroelastic.static import solve_static_aero

        eq = solve_static_aero(build_model(cfg), speed)
        return part.initial_state(eq.q, None, eq.loads, 0.0)
    gravity = model.gravity
    if gravity is not None and not cfg.wing.rigid:
        q = StaticSolver(beam).solve(gravity).q
    else:
        q = np.zeros(beam.n_dof)
    return part.initial_state(q, None, AeroLoads.zero(n_nodes), 0.0)


__all__ = ["build_model", "initial_condition", "uvlm_config"]
