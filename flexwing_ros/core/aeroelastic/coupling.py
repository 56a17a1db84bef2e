"""The beam-UVLM coupling: the aerodynamic half and the structural half of a coupled step.

The paper's section 2.4 couples the strain-based beam and the UVLM loosely: at the start of step n
the UVLM computes the loads on the wing as it is at t_n (positions and velocities of the lattice
from the beam by Eq. 56), they are transferred to the beam nodes (Eqs. 57-58), and the implicit
Newmark scheme advances the beam to t_(n+1) with those loads held constant. The two halves are
kept apart here so that an aero node and a structure node can each run one of them:

* :class:`AeroPart` turns the wing's nodal kinematics (positions, rotations C_BG, velocities and
  angular velocities, frame B) into nodal forces and moments (:class:`AeroLoads`);
* :class:`StructurePart` turns :class:`AeroLoads` into the beam state at the next time.

Both are stateless objects (configuration); the state is passed in and returned (explicit state).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from flexwing_ros.core.aero import AeroResult, AeroState, SteadyVLM, UnsteadyVLM, UVLMConfig
from flexwing_ros.core.beam import BeamLoads, BeamState, NewmarkIntegrator, StrainBeam
from flexwing_ros.core.beam import StepResult as BeamStepResult
from flexwing_ros.core.beam import kinematics as kin_mod
from flexwing_ros.core.beam.kinematics import BeamKinematics
from flexwing_ros.errors import ConvergenceError

from .mapping import (
    ChordwiseLayout,
    StripTransfer,
    surface_grid,
    surface_grid_kernel,
    transfer_loads,
    transfer_loads_kernel,
)

Array = NDArray[np.float64]
Gust = object  # any callable velocity(points (K, 3), t) -> (K, 3), m/s (see core.aero.gust)
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class WingKinematics:
    """What the aerodynamics needs of the wing: nodal kinematics in frame B.

    Attributes:
        t: time, s.
        positions: (N+1, 3) node positions on the elastic axis, m.
        rotations: (N+1, 3, 3) C_BG of the node sections.
        velocities: (N+1, 3) node velocities, m/s.
        angular_velocities: (N+1, 3) section angular velocities, rad/s.
    """

    t: float
    positions: Array
    rotations: Array
    velocities: Array
    angular_velocities: Array

    @classmethod
    def of_beam(cls, beam: StrainBeam, q: Array, qd: Array | None = None, t: float = 0.0) -> WingKinematics:
        """Nodal kinematics of the strain-based beam at strains q and rates qd (None = at rest)."""
        k = beam.kinematics(q, qd)
        n = k.positions.shape[0]
        vel = np.zeros((n, 3)) if qd is None else k.velocities
        om = np.zeros((n, 3)) if qd is None else k.angular_velocities
        return cls(float(t), k.positions, k.rotations, vel, om)


@dataclass(frozen=True)
class AeroLoads:
    """Aerodynamic loads at the beam nodes, from one UVLM solve.

    Attributes:
        t: time of the solve, s.
        forces: (N+1, 3) nodal forces in B, N. moments: (N+1, 3) nodal moments in B, N m.
        rotations: (N+1, 3, 3) the nodes' C_BG at the solve (to express the loads as followers).
        lift: total lift, N. CL: lift coefficient. force: (3,) total force in B, N.
        result: the full UVLM result (panel loads), or None when the loads were not computed here.
    """

    t: float
    forces: Array
    moments: Array
    rotations: Array
    lift: float
    CL: float
    force: Array
    result: AeroResult | None = None

    def beam_loads(self, gravity: Array | None = None) -> BeamLoads:
        """The loads as follower loads fixed in each node's frame G, plus ``gravity`` (3,), m/s^2.

        The aerodynamic forces follow the surface (the paper applies them as follower loads): held
        over a Newmark step they rotate with the sections instead of staying fixed in space.
        """
        Ct = np.swapaxes(self.rotations, 1, 2)
        return BeamLoads(
            follower_forces=np.einsum("kij,kj->ki", Ct, self.forces),
            follower_moments=np.einsum("kij,kj->ki", Ct, self.moments),
            gravity=None if gravity is None else np.asarray(gravity, float),
        )

    @classmethod
    def zero(cls, n_nodes: int, t: float = 0.0) -> AeroLoads:
        """No aerodynamic load (wind off)."""
        z = np.zeros((n_nodes, 3))
        return cls(t, z, z.copy(), np.broadcast_to(np.eye(3), (n_nodes, 3, 3)).copy(), 0.0, 0.0, np.zeros(3))


class AeroPart:
    """The aerodynamic half of a coupled step: nodal kinematics in, nodal loads out.

    Args:
        layout: chordwise grid lines relative to the elastic axis.
        node_s: (N+1,) arc lengths of the beam nodes, m; the spanwise lattice stations coincide with
            the nodes (one strip per element, the paper's mapping).
        config: UVLM settings.
        freestream: (3,) free-stream velocity in B, m/s (the tunnel blows along +Y).

    With the compiled step (``config.step_kernel``, see docs/uvlm.md) the mapping (Eq. 56) and the
    load transfer (Eqs. 57-58) run as compiled kernels too (mapping.surface_grid_kernel,
    transfer_loads_kernel); otherwise the numpy references.
    """

    def __init__(self, layout: ChordwiseLayout, node_s: Array, config: UVLMConfig, freestream: Array) -> None:
        self.layout = layout
        self.node_s = np.asarray(node_s, float)
        self.config = config
        self.freestream = np.asarray(freestream, float)
        if self.freestream.shape != (3,) or not np.linalg.norm(self.freestream) > 0:
            raise ValueError("`freestream` must be a non-zero 3-vector")
        self.transfer = StripTransfer.build(self.node_s, self.node_s)
        self.steady = SteadyVLM(config)
        self.unsteady = UnsteadyVLM(config)
        #: the compiled mapping and transfer run with the compiled step (the numpy ones otherwise)
        self.compiled = self.unsteady.compiled
        self._xi = np.ascontiguousarray(layout.xi, dtype=np.float64)

    @property
    def speed(self) -> float:
        return float(np.linalg.norm(self.freestream))

    def grid(self, kin: WingKinematics) -> tuple[Array, Array]:
        """Lattice grid (M+1, N+1, 3) and its velocity, frame B (Eq. 56)."""
        if self.compiled:
            pos = np.ascontiguousarray(kin.positions, dtype=np.float64)
            vel = np.zeros_like(pos) if kin.velocities is None else np.ascontiguousarray(kin.velocities, dtype=np.float64)
            om = (np.zeros_like(pos) if kin.angular_velocities is None
                  else np.ascontiguousarray(kin.angular_velocities, dtype=np.float64))
            out = surface_grid_kernel(pos, np.ascontiguousarray(kin.rotations, dtype=np.float64), self._xi, vel, om)
            return out[0], out[1]
        return surface_grid(kin.positions, kin.rotations, self.layout, kin.velocities, kin.angular_velocities)

    def _loads(self, res: AeroResult, kin: WingKinematics) -> AeroLoads:
        if self.compiled:
            out = transfer_loads_kernel(
                res.panel_forces, res.panel_points, np.ascontiguousarray(kin.positions, dtype=np.float64),
                # the steady solve's couples are a strided view: contiguous, the kernel has one signature
                self.transfer.element, self.transfer.weight, np.ascontiguousarray(res.panel_moments),
            )
            f, m = out[0], out[1]
        else:
            f, m = transfer_loads(res.panel_forces, res.panel_points, kin.positions, self.transfer, res.panel_moments)
        return AeroLoads(kin.t, f, m, kin.rotations, res.lift, res.CL, res.force, res)

    def steady_loads(self, kin: WingKinematics, *, moving: bool = False) -> AeroLoads:
        """Steady VLM loads of the wing as it is (``moving``: include the grid velocity)."""
        grid, vel = self.grid(kin)
        res = self.steady.solve(grid, self.freestream, vel if moving else None, t=kin.t)
        return self._loads(res, kin)

    def initialize(self, kin: WingKinematics, dt: float, *, steady: bool = True) -> tuple[AeroState, AeroLoads]:
        """Unsteady state at ``kin.t`` and its loads: started from the steady solution (``steady``),
        or from rest (an empty wake, all circulations zero: the loads at ``kin.t`` are zero and the
        flow starts impulsively, the first :meth:`solve` being the UVLM's first step from rest)."""
        grid, _ = self.grid(kin)
        state = self.unsteady.initialize(grid, self.freestream, dt=dt, t=kin.t, steady=steady)
        if not steady:
            return state, self._loads(self.unsteady.rest_loads(state, grid), kin)
        return state, self.steady_loads(kin)

    def solve(self, state: AeroState, kin: WingKinematics, gust: Gust | None = None) -> tuple[AeroState, AeroLoads]:
        """One UVLM step from ``state`` (at t_(n-1)) to the wing ``kin`` at t_n: the loads at t_n."""
        grid, vel = self.grid(kin)
        # The wake rows are |V| dt long as set at initialize: the step is always state.dt.
        new, res = self.unsteady.step(state, grid, vel, gust=gust, t=kin.t)  # type: ignore[arg-type]
        return new, self._loads(res, kin)


class StructurePart:
    """The structural half of a coupled step: the beam advanced by Newmark under held loads.

    Args:
        beam: the strain-based beam.
        damping: (n, n) structural damping matrix, or None.
        gravity: (3,) gravitational acceleration in B, m/s^2, or None.
        alpha: HHT parameter of the integrator (0: average acceleration, the paper's Newmark).
        tol: Newton tolerance of the Newmark step (relative scaled force residual). 1e-8 is far
            below the loose coupling's O(dt) splitting error, and reachable with the frozen
            iteration matrix when the follower aerodynamic loads are large (1e-10 is not, always).
        max_iterations: Newton iterations per step.

    Attributes:
        max_retries: how many times a failed step is retried as two half steps (2; 0 makes a
            failure raise at once, for callers that need the one-step map itself).
    """

    def __init__(self, beam: StrainBeam, damping: Array | None = None, gravity: Array | None = None,
                 alpha: float = 0.0, tol: float = 1e-8, max_iterations: int = 40) -> None:
        self.max_retries = 2
        self.beam = beam
        self.gravity = None if gravity is None else np.asarray(gravity, float)
        self.integrator = NewmarkIntegrator(beam, damping=damping, alpha=alpha, tol=tol, max_iterations=max_iterations)

    def kinematics(self, state: BeamState, nodes: BeamKinematics | None = None) -> WingKinematics:
        """The wing's nodal kinematics at ``state``; ``nodes``: the beam's own at that state (a
        StepResult's, from the step's last evaluation), used instead of running the recursion again."""
        if nodes is None:
            return WingKinematics.of_beam(self.beam, state.q, state.qd, state.t)
        return WingKinematics(float(state.t), nodes.positions, nodes.rotations, nodes.velocities,
                              nodes.angular_velocities)

    def initial_state(self, q: Array, qd: Array | None, loads: AeroLoads, t: float = 0.0) -> BeamState:
        """Consistent accelerations at (q, qd) under the loads."""
        return self.integrator.initial_state(q, qd, loads.beam_loads(self.gravity), t)

    def step(self, state: BeamState, loads: AeroLoads, dt: float, *, _depth: int = 0) -> BeamStepResult:
        """Newmark from state.t to state.t + dt with ``loads`` held (the paper's loose coupling).

        A step whose Newton iteration fails (large-amplitude motion: the iteration matrix is frozen
        at the predictor) is retried as two half steps under the same loads, twice at most; the
        converged result is the Newmark solution at the finer step.

        Raises:
            ConvergenceError: the quarter steps failed too.
        """
        # the compiled step packs the follower loads itself (no BeamLoads in between)
        bl = _FollowerPack(loads, self.gravity) if kin_mod.USE_COMPILED else loads.beam_loads(self.gravity)
        try:
            return self.integrator.step(state, dt, bl)
        except ConvergenceError:
            if _depth >= self.max_retries:
                raise
            log.debug("Newmark step at t = %.6g s failed; retrying as two half steps", state.t)
            a = self.step(state, loads, 0.5 * dt, _depth=_depth + 1)
            b = self.step(a.state, loads, 0.5 * dt, _depth=_depth + 1)
            return BeamStepResult(b.state, b.converged, a.iterations + b.iterations, b.residual, b.kinematics,
                                  b.strains, b.energies)


class _FollowerPack:
    """AeroLoads.beam_loads(gravity) for the compiled step: packed into the beam's workspace by a
    kernel (StrainBeam.pack_follower), the same loads without building a BeamLoads."""

    __slots__ = ("loads", "gravity")

    def __init__(self, loads: AeroLoads, gravity: Array | None) -> None:
        self.loads = loads
        self.gravity = gravity

    def pack(self, beam: StrainBeam) -> bool:
        a = self.loads
        return beam.pack_follower(a.forces, a.moments, a.rotations, self.gravity)


def load_step_kernels(aero: bool = True, structure: bool = True) -> int:
    """Load a coupled step's compiled kernels from numba's cache now (``_backend.load_cached``):
    with ``aero``, the UVLM step, the mapping and load transfer and the quaternions of the state
    messages (the aero node's half); with ``structure``, the beam's Newmark step and its follower
    loads. A node calls this in its set-up, so that its first steps load nothing (a run paced to
    the wall clock would fall behind by ~0.1 s); returns how many signatures were loaded. The
    kernels the set-up itself calls (the beam's evaluation, the steady loads) are not listed: the
    initial equilibrium loads the signature the run uses, and the cache may hold other large
    variants (tests' calls) that no step needs."""
    from flexwing_ros.core._backend import load_cached
    from flexwing_ros.core.aero import _step as aero_step
    from flexwing_ros.core.beam import _kernels as beam_kernels
    from flexwing_ros.core.beam import _step as beam_step

    kernels = []
    if aero:
        kernels += [aero_step.geometry_kernel, aero_step.solve_kernel, surface_grid_kernel, transfer_loads_kernel,
                    beam_kernels.rotations_kernel]
    if structure:
        kernels += [beam_step.newmark_kernel, beam_step.pack_follower_kernel]
    return load_cached(*kernels)


__all__ = ["AeroLoads", "AeroPart", "StructurePart", "WingKinematics", "load_step_kernels"]
