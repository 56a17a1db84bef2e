"""The coupled aeroelastic model: beam, lattice layout, UVLM settings, gravity, damping.

A plain container of the pieces the static, time-domain and flutter solvers share. It is built from
flat parameters here (the core knows nothing of the config file); ``flexwing_ros.assembly``
builds it from a :class:`flexwing_ros.config.Config`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from flexwing_ros.core.aero import UVLMConfig
from flexwing_ros.core.beam import StrainBeam

from .coupling import AeroPart, StructurePart
from .mapping import ChordwiseLayout

Array = NDArray[np.float64]

#: Unit free-stream direction in frame B: the tunnel blows along +Y (leading edge to trailing edge).
STREAM_DIRECTION = np.array([0.0, 1.0, 0.0])


@dataclass(frozen=True, eq=False)
class AeroelasticModel:
    """Everything that defines the coupled wing except the flight condition.

    Attributes:
        beam: the strain-based beam (its root rotation carries the root angle of attack).
        layout: chordwise grid lines relative to the elastic axis.
        uvlm: UVLM settings (density, wake length, mirror, core).
        gravity: (3,) gravitational acceleration in B, m/s^2.
        damping: (n, n) structural damping matrix (None = undamped).
        chord: reference chord, m.
    """

    beam: StrainBeam
    layout: ChordwiseLayout
    uvlm: UVLMConfig
    gravity: Array = field(default_factory=lambda: np.zeros(3))
    damping: Array | None = None
    chord: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "gravity", np.asarray(self.gravity, float).reshape(3))

    @property
    def node_s(self) -> Array:
        return self.beam.sections.node_arc_lengths

    @property
    def span(self) -> float:
        return self.beam.sections.length

    def aero_part(self, speed: float) -> AeroPart:
        """The aerodynamic half at free-stream ``speed`` (m/s, along +Y)."""
        if not speed > 0:
            raise ValueError(f"`speed` must be > 0, got {speed}")
        return AeroPart(self.layout, self.node_s, self.uvlm, speed * STREAM_DIRECTION)

    def structure_part(self, alpha: float = 0.0) -> StructurePart:
        """The structural half (Newmark / HHT-alpha)."""
        return StructurePart(self.beam, self.damping, self.gravity, alpha)

    def with_gravity(self, gravity: Array) -> AeroelasticModel:
        return replace(self, gravity=np.asarray(gravity, float))


__all__ = ["STREAM_DIRECTION", "AeroelasticModel"]
