"""The settings of the vortex lattice solvers: plain dataclasses, the one place their defaults live.

:class:`UVLMConfig` (with the symmetry plane :class:`Mirror` it holds and :func:`mean_chord`, its
default reference chord). :mod:`.solver` and :mod:`.lattice` import them from here and re-export
them. This module imports neither the kernels (numba) nor scipy, so the config
(:mod:`flexwing_ros.config`) can take its defaults from :class:`UVLMConfig` without loading the
numerics: ``test/test_config_defaults.py`` checks the import stays light. It does not load numpy
either (the config does not need it): the methods and the function that compute import it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Mirror:
    """A symmetry plane (through ``point`` with unit ``normal``) whose image lattice is added.

    The image of a vortex filament under a reflection carries the opposite circulation, so the
    image field at x is ``R v(R x)`` with R the reflection: influences are evaluated at the
    reflected points and the vectors reflected back.
    """

    normal: tuple[float, float, float] = (1.0, 0.0, 0.0)
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def matrix(self) -> FloatArray:
        """(3, 3) reflection matrix."""
        import numpy as np

        m = np.asarray(self.normal, dtype=np.float64)
        m = m / np.linalg.norm(m)
        return np.eye(3) - 2.0 * np.outer(m, m)

    def reflect_points(self, x: FloatArray) -> FloatArray:
        """Reflect points (..., 3) about the plane."""
        import numpy as np

        o = np.asarray(self.point, dtype=np.float64)
        return (x - o) @ self.matrix() + o


def mean_chord(grid: FloatArray) -> float:
    """Mean leading-to-trailing-edge distance over the grid's spanwise stations, m."""
    import numpy as np

    g = np.asarray(grid, dtype=np.float64)
    return float(np.mean(np.linalg.norm(g[-1] - g[0], axis=-1)))


@dataclass(frozen=True)
class UVLMConfig:
    """Settings shared by :class:`SteadyVLM` and :class:`UnsteadyVLM`.

    Attributes:
        density: air density rho, kg/m^3.
        wake_length_chords: fixed-wake length in reference chords (unsteady; the steady solve
            uses it too when ``steady_wake="finite"``).
        far_wake: "horseshoe" or "none" (see the module doc).
        steady_wake: "infinite" (horseshoe legs to 10^4 chords) or "finite" (a ring closed at
            ``wake_length_chords``) for :class:`SteadyVLM`.
        mirror_root: add the image wing about the root plane (``mirror``) for a half model on a wall.
        mirror: the symmetry plane; default the frame-B root plane X = 0.
        core_radius: vortex cut-off radius as a fraction of the reference chord.
        kernel: "auto" (numba when available), "numba" or "numpy".
        reference_area: S for the coefficients, m^2; None = the lattice's panel area.
        reference_chord: c for CM and the default dt, m; None = the mean root-to-tip chord.
        moment_point: (3,) point the moment is taken about, m (frame B: the root on the elastic axis).
        pitch_axis: (3,) axis of the pitching moment; frame B's -X makes nose-up positive.
        lift_axis: (3,) the "up" direction; lift is along its part perpendicular to the stream.
        dgamma_order: 2 (backward difference of second order when possible) or 1.
        wake_merge_ratio: > 0 evaluates the wake's velocity on a coarsened copy: consecutive
            rows are merged (mean circulation, i.e. the same doublet strength) into groups no
            longer than this fraction of their distance behind the trailing edge; the
            circulations still convect row by row. Default 0.25 (0 uses every row): it changes
            Theodorsen's lift by < 0.07 % and 0.02 deg and the gust lift by 0.2 % of its
            amplitude while cutting an 8 x 16, 20-chord step from 7 to 2.2 ms (docs/uvlm.md).
        step_kernel: how :class:`UnsteadyVLM` takes a step: "compiled" (the whole step in two
            numba kernels with a held inverse refined to 1e-13, :mod:`.aero._step`),
            "reference" (the numpy engine, factorizing every new geometry) or "auto" (compiled
            when ``kernel`` resolves to numba, so ``kernel="numpy"`` keeps the reference path).
    """

    density: float = 1.225
    wake_length_chords: float = 20.0
    far_wake: str = "horseshoe"
    steady_wake: str = "infinite"
    mirror_root: bool = False
    mirror: Mirror = field(default_factory=Mirror)
    core_radius: float = 1.0e-3
    kernel: str = "auto"
    reference_area: float | None = None
    reference_chord: float | None = None
    moment_point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pitch_axis: tuple[float, float, float] = (-1.0, 0.0, 0.0)
    lift_axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    dgamma_order: int = 2
    wake_merge_ratio: float = 0.25
    step_kernel: str = "auto"

    def __post_init__(self) -> None:
        if not self.density > 0.0:
            raise ValueError(f"`density` must be positive, got {self.density}")
        if not self.wake_length_chords > 0.0:
            raise ValueError(f"`wake_length_chords` must be positive, got {self.wake_length_chords}")
        if self.far_wake not in ("horseshoe", "none"):
            raise ValueError(f"`far_wake` must be 'horseshoe' or 'none', got {self.far_wake!r}")
        if self.steady_wake not in ("infinite", "finite"):
            raise ValueError(f"`steady_wake` must be 'infinite' or 'finite', got {self.steady_wake!r}")
        if not self.core_radius >= 0.0:
            raise ValueError(f"`core_radius` must be >= 0, got {self.core_radius}")
        if not (0.0 <= self.wake_merge_ratio <= 1.0):
            raise ValueError(f"`wake_merge_ratio` must be in [0, 1], got {self.wake_merge_ratio}")
        if self.dgamma_order not in (1, 2):
            raise ValueError(f"`dgamma_order` must be 1 or 2, got {self.dgamma_order}")
        if self.step_kernel not in ("auto", "compiled", "reference"):
            raise ValueError(f"`step_kernel` must be 'auto', 'compiled' or 'reference', got {self.step_kernel!r}")
        from flexwing_ros.core.aero.biot_savart import resolve_kernel  # here: the kernels load numba

        resolve_kernel(self.kernel)

    def chord(self, grid: FloatArray) -> float:
        """The reference chord c of ``grid``, m: ``reference_chord``, or the grid's mean chord."""
        return self.reference_chord or mean_chord(grid)

    def core(self, grid: FloatArray) -> float:
        """The vortex cut-off radius of ``grid``, m: ``core_radius`` times :meth:`chord`."""
        return self.core_radius * self.chord(grid)


__all__ = ["Mirror", "UVLMConfig", "mean_chord"]
