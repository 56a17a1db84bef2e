"""From a config's ``wing:`` section to the strain-based beam.

The mapping, in the beam's conventions (frame B, local frame G, strains
[gamma1, gamma2, gamma3, kappa1, kappa2, kappa3]):

* stiffness diag(EA, GA_chord, GA_flap, GJ, EI_flap, EI_chord); a null EA or GA makes that strain
  rigid (not a DOF);
* the mass centre sits ``(cg - elastic_axis) * chord`` downstream of the elastic axis along G2
  (cg null: on the axis);
* the sectional inertia per length: I11 = ``inertia`` (torsional, about the mass centre); the
  section is thin and spread along G2 (chordwise), so by the perpendicular-axis theorem I33 = I11
  and I22 = 0 (the spar's own m h^2 / 12 ~ 1e-7 kg m is negligible);
* sections given as a table are sampled at each element's mid-span;
* point masses: arc length ``s * span``, offset (span_offset, chord_offset, 0) in G, principal
  inertias diag(Ixx, Iyy, Izz) in G;
* the root rotation is the root angle of attack: a rotation by ``-alpha`` about X, which raises the
  leading edge (at -Y) toward +Z;
* gravity (m/s^2 in B) acts on every mass;
* damping ``modal_ratio`` or ``rayleigh`` becomes a constant matrix built about the undeformed
  state (or about a given state, for the linear flutter analysis).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from flexwing_ros.config import Config, WingConfig, section_at
from flexwing_ros.core.aeroelastic.coupling import StructurePart
from flexwing_ros.core.beam import (
    BeamLoads,
    BeamSections,
    PointMass,
    StrainBeam,
    modal_damping_matrix,
    rayleigh_damping_matrix,
)
from flexwing_ros.core.beam.so3 import expm
from flexwing_ros.errors import ConfigError

FloatArray = NDArray[np.float64]


def root_rotation(alpha_deg: float) -> FloatArray:
    """C_BG of the root section at the root angle of attack (positive: leading edge up, +Z)."""
    return expm(np.array([-np.deg2rad(alpha_deg), 0.0, 0.0]))


def beam_sections(wing: WingConfig, *, root_alpha_deg: float | None = None, elements: int | None = None) -> BeamSections:
    """The per-element properties of the wing's beam (``root_alpha_deg`` and ``elements`` override
    the config's, e.g. for a sweep of angle of attack or a convergence study)."""
    n = wing.elements if elements is None else int(elements)
    lengths = np.full(n, wing.span / n)
    mid = (np.arange(n) + 0.5) / n
    rows = [section_at(wing, float(s)) for s in mid]
    stiffness = np.zeros((n, 6, 6))
    active = np.ones((n, 6), bool)
    mass = np.empty(n)
    cg = np.zeros((n, 2))
    inertia = np.zeros((n, 3, 3))
    for i, r in enumerate(rows):
        diag = [r.EA, r.GA_chord, r.GA_flap, r.GJ, r.EI_flap, r.EI_chord]
        active[i] = [d is not None for d in diag]
        stiffness[i] = np.diag([1.0 if d is None else float(d) for d in diag])
        mass[i] = r.mass
        if r.cg is not None:
            cg[i, 0] = (r.cg - wing.elastic_axis) * wing.chord
        inertia[i] = np.diag([r.inertia, 0.0, r.inertia])
    if np.any(active != active[0]):
        raise ConfigError("every section row must make the same strains rigid (EA, GA null or not)", "wing.section")
    pms = tuple(
        PointMass(
            s=p.s * wing.span, mass=p.mass, offset=np.array([p.span_offset, p.chord_offset, 0.0]),
            inertia=np.diag(np.asarray(p.inertia, float)),
        )
        for p in wing.point_masses
    )
    return BeamSections(
        lengths=lengths, stiffness=stiffness, mass=mass, cg_offset=cg, inertia=inertia, active=active,
        point_masses=pms, root_rotation=root_rotation(wing.root_alpha_deg if root_alpha_deg is None else root_alpha_deg),
    )


def beam_from_config(cfg: Config) -> StrainBeam:
    """The strain-based beam of ``cfg.wing``."""
    return StrainBeam(beam_sections(cfg.wing))


def damping_matrix(wing: WingConfig, beam: StrainBeam, q0: FloatArray | None = None) -> FloatArray | None:
    """The structural damping matrix of ``wing.damping`` about q0 (default undeformed; None when undamped)."""
    d = wing.damping
    if d.modal_ratio is not None:
        return modal_damping_matrix(beam, d.modal_ratio, q0)
    if d.rayleigh is not None:
        return rayleigh_damping_matrix(beam, d.rayleigh[0], d.rayleigh[1], q0)
    return None


@dataclass(frozen=True, eq=False)
class Structure:
    """The structural model of a config: the beam, its damping and gravity (what the structure
    needs, with or without air).

    Attributes:
        beam: the strain-based beam.
        damping: (n, n) constant damping matrix, or None (undamped).
        gravity_vector: (3,) gravitational acceleration in B, m/s^2.
    """

    beam: StrainBeam
    damping: FloatArray | None
    gravity_vector: FloatArray

    @property
    def gravity(self) -> BeamLoads | None:
        """The gravity loads (None when the config's gravity is zero)."""
        return BeamLoads(gravity=self.gravity_vector) if np.any(self.gravity_vector != 0) else None

    def with_gravity(self, loads: BeamLoads | None) -> BeamLoads | None:
        """``loads`` plus gravity (either may be None)."""
        gravity = self.gravity
        if gravity is None:
            return loads
        return gravity if loads is None else loads + gravity

    @property
    def undeformed_tip(self) -> FloatArray:
        """(3,) tip position of the undeformed beam in B, m."""
        return self.beam.kinematics(np.zeros(self.beam.n_dof)).positions[-1]

    def structure_part(self, alpha: float = 0.0) -> StructurePart:
        """The structural half of the coupled step."""
        return StructurePart(self.beam, self.damping, self.gravity_vector, alpha)


def build_structure(wing: WingConfig, *, root_alpha_deg: float | None = None, elements: int | None = None) -> Structure:
    """Beam, damping and gravity of a config's ``wing:`` section (overrides as in :func:`beam_sections`)."""
    beam = StrainBeam(beam_sections(wing, root_alpha_deg=root_alpha_deg, elements=elements))
    key = (wing, root_alpha_deg, elements)
    if key not in _DAMPING:  # a run builds the structure once per node: the modal damping's solve once
        if len(_DAMPING) >= 16:
            _DAMPING.clear()
        _DAMPING[key] = damping_matrix(wing, beam)
    damping = _DAMPING[key]
    return Structure(beam, None if damping is None else damping.copy(), np.asarray(wing.gravity, dtype=float))


#: The damping matrix of each (wing, root angle, elements) built so far (a pure function of them).
_DAMPING: dict[tuple[WingConfig, float | None, int | None], FloatArray | None] = {}


def structural_model(cfg: Config) -> Structure:
    """:func:`build_structure` of ``cfg.wing``: the structure every node and analysis uses."""
    return build_structure(cfg.wing)


__all__ = [
    "Structure",
    "beam_from_config",
    "beam_sections",
    "build_structure",
    "damping_matrix",
    "root_rotation",
    "structural_model",
]
