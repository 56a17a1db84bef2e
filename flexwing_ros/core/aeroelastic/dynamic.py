"""Time-domain aeroelastic stepping: the paper's loosely coupled scheme (section 2.4, Fig. 5).

The coupled state at t_n holds the beam state (q, qd, qdd), the UVLM state (bound and wake
circulations) and the aerodynamic loads at t_n. One step:

1. structure half (:class:`~.coupling.StructurePart`): implicit Newmark with Newton-Raphson from
   t_n to t_(n+1) under the loads of t_n, held constant (the paper keeps the matrices and the
   unsteady load unchanged within a step);
2. aero half (:class:`~.coupling.AeroPart`): the lattice moved to the beam at t_(n+1) (Eq. 56),
   one UVLM step (wake convected one row, the Kutta row shed), the loads at t_(n+1) transferred to
   the nodes (Eqs. 57-58).

With ``subiterations = k > 0`` a predictor-corrector repeats the structural step up to k times under
the loads computed on the predicted wing at t_(n+1) (the UVLM state is explicit, so re-solving from
t_n costs nothing but the solve): the coupling then converges toward the strongly coupled
(monolithic) solution, which removes the one-step lag of the loose scheme.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from flexwing_ros.core.aero import AeroState
from flexwing_ros.core.beam import BeamState
from flexwing_ros.core.beam import StepResult as BeamStepResult
from flexwing_ros.errors import ConvergenceError

from .coupling import AeroLoads, AeroPart, Gust, StructurePart, WingKinematics
from .model import AeroelasticModel

Array = NDArray[np.float64]
log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class CoupledState:
    """Explicit state of the coupled wing at time t.

    Attributes:
        beam: strains, rates and accelerations at t.
        aero: UVLM state after the solve at t.
        loads: aerodynamic loads at t (those the next structural step holds).
        kinematics: the wing's nodal kinematics at t (what the aero half saw).
    """

    beam: BeamState
    aero: AeroState
    loads: AeroLoads
    kinematics: WingKinematics

    @property
    def t(self) -> float:
        return self.beam.t


@dataclass(frozen=True, eq=False)
class CoupledStepResult:
    """One coupled step.

    Attributes:
        state: the state at t_(n+1).
        newton_iterations: Newton iterations of the structural step(s).
        subiterations: predictor-corrector passes made (0 for the plain loose scheme).
        coupling_residual: scaled change of q in the last corrector pass (0 without correction).
        timings: wall time (s) of this step spent in "structure", "aero" and "mapping".
    """

    state: CoupledState
    newton_iterations: int
    subiterations: int
    coupling_residual: float
    timings: dict[str, float] = field(default_factory=dict)


class CoupledStepper:
    """Advances a :class:`CoupledState` by one time step (``step(state) -> CoupledStepResult``).

    Args:
        model: the coupled model.
        speed: free-stream speed, m/s (along +Y).
        dt: the time step, s (the wake rows are ``speed * dt`` long).
        gust: gust field velocity(points (K, 3), t) -> (K, 3), m/s, or None.
        subiterations: predictor-corrector passes per step (0 = the paper's loose scheme).
        subiteration_tol: stop correcting when the scaled change of q is below this.
        alpha: HHT-alpha of the structural integrator (0 = average acceleration).
    """

    def __init__(
        self,
        model: AeroelasticModel,
        speed: float,
        dt: float,
        *,
        gust: Gust | None = None,
        subiterations: int = 0,
        subiteration_tol: float = 1e-6,
        alpha: float = 0.0,
    ) -> None:
        if not dt > 0:
            raise ValueError(f"`dt` must be > 0, got {dt}")
        if subiterations < 0:
            raise ValueError("`subiterations` must be >= 0")
        self.model = model
        self.dt = float(dt)
        self.gust = gust
        self.subiterations = int(subiterations)
        self.subiteration_tol = subiteration_tol
        self.aero: AeroPart = model.aero_part(speed)
        self.structure: StructurePart = model.structure_part(alpha)

    def initial_state(self, q: Array, qd: Array | None = None, t: float = 0.0) -> CoupledState:
        """The state at t from strains q and rates qd, with the UVLM started from the steady solution.

        Starting a transient from a static aeroelastic equilibrium (the paper's initial condition)
        with the steady wake is consistent: that equilibrium is a fixed point of the coupled step.
        """
        beam = self.model.beam
        kin_rest = WingKinematics.of_beam(beam, q, None, t)
        aero, loads = self.aero.initialize(kin_rest, self.dt)
        kin = WingKinematics.of_beam(beam, q, qd, t)
        if qd is not None:
            # loads on the moving wing (the steady wake, the motion-induced downwash included)
            loads = self.aero.steady_loads(kin, moving=True)
        bstate = self.structure.initial_state(q, qd, loads, t)
        return CoupledState(bstate, aero, loads, kin)

    def step(self, state: CoupledState) -> CoupledStepResult:
        """Advance ``state`` by dt (see the module doc)."""
        t0 = time.perf_counter()
        res = self.structure.step(state.beam, state.loads, self.dt)
        t1 = time.perf_counter()
        timing = {"structure": t1 - t0, "aero": 0.0, "mapping": 0.0}
        newton = res.iterations
        beam_new = res.state
        aero_new, loads_new, kin_new = self._aero(state.aero, res, timing)
        passes = 0
        change = 0.0
        D = self.model.beam.dof_scale
        for _ in range(self.subiterations):
            t2 = time.perf_counter()
            # The Newmark residual is the equation of motion at t_(n+1): the strongly coupled step
            # holds the loads of the wing at t_(n+1), here from the latest prediction.
            res = self.structure.step(state.beam, loads_new, self.dt)
            timing["structure"] += time.perf_counter() - t2
            newton += res.iterations
            passes += 1
            change = float(np.linalg.norm((res.state.q - beam_new.q) / D)) / max(
                float(np.linalg.norm(beam_new.q / D)), 1e-30)
            beam_new = res.state
            aero_new, loads_new, kin_new = self._aero(state.aero, res, timing)
            if change <= self.subiteration_tol:
                break
        return CoupledStepResult(CoupledState(beam_new, aero_new, loads_new, kin_new), newton, passes, change, timing)

    def _aero(self, aero: AeroState, res: BeamStepResult, timing: dict[str, float]) -> tuple[AeroState, AeroLoads, WingKinematics]:
        t0 = time.perf_counter()
        kin = self.structure.kinematics(res.state, res.kinematics)
        t1 = time.perf_counter()
        new, loads = self.aero.solve(aero, kin, self.gust)
        t2 = time.perf_counter()
        timing["mapping"] += t1 - t0
        timing["aero"] += t2 - t1
        return new, loads, kin


@dataclass(frozen=True)
class History:
    """Sampled outputs of a transient.

    Attributes:
        t: (T,) s. tip_displacement: (T, 3) m, frame B. tip_twist: (T,) rad (nose-up, relative to
        the root). curvature_flap: (T, N) kappa2 per element, 1/m. lift: (T,) N.
        newton_iterations: total over the run. wall_time: s. timings: accumulated s per part.
        failure: None, or the message of the ConvergenceError that ended the run early (the
        arrays then stop at the last converged step).
    """

    t: Array
    tip_displacement: Array
    tip_twist: Array
    curvature_flap: Array
    lift: Array
    newton_iterations: int
    wall_time: float
    timings: dict[str, float]
    failure: str | None = None


def run_transient(
    stepper: CoupledStepper,
    state: CoupledState,
    duration: float,
    *,
    callback: object = None,
    stop_on_failure: bool = False,
) -> tuple[CoupledState, History]:
    """Step ``state`` for ``duration`` seconds and record the tip and curvature histories.

    ``callback(k, n_steps, state)`` (if given) is called after every step, e.g. for progress.
    ``stop_on_failure``: a structural step that does not converge (a violently unstable wing) ends
    the run and is reported in ``History.failure`` instead of raising.

    Raises:
        ConvergenceError: a step failed and ``stop_on_failure`` is False.
    """
    from .static import pitch_angle  # local: static imports nothing from here, keep it that way

    beam = stepper.model.beam
    n_steps = int(round(duration / stepper.dt))
    r0 = beam.kinematics(np.zeros(beam.n_dof)).positions[-1]
    kappa_idx = beam.dof_strain == 4
    elem = beam.dof_element[kappa_idx]
    T = n_steps + 1
    t = np.empty(T)
    tip = np.empty((T, 3))
    twist = np.empty(T)
    kap = np.zeros((T, beam.n_elements))
    lift = np.empty(T)
    timings = {"structure": 0.0, "aero": 0.0, "mapping": 0.0}
    newton = 0

    def record(k: int, s: CoupledState) -> None:
        t[k] = s.t
        tip[k] = s.kinematics.positions[-1] - r0
        p = pitch_angle(s.kinematics.rotations[[0, -1]])
        twist[k] = p[1] - p[0]
        kap[k, elem] = s.beam.q[kappa_idx]
        lift[k] = s.loads.lift

    w0 = time.perf_counter()
    record(0, state)
    failure = None
    last = T
    for k in range(1, T):
        try:
            out = stepper.step(state)
        except ConvergenceError as exc:
            if not stop_on_failure:
                raise
            failure, last = str(exc), k
            log.warning("transient stopped at t = %.4g s: %s", state.t, exc)
            break
        state = out.state
        newton += out.newton_iterations
        for key, v in out.timings.items():
            timings[key] += v
        record(k, state)
        if callback is not None:
            callback(k, n_steps, state)  # type: ignore[operator]
    sl = slice(0, last)
    return state, History(t[sl], tip[sl], twist[sl], kap[sl], lift[sl], newton, time.perf_counter() - w0, timings,
                          failure)


__all__ = ["CoupledState", "CoupledStepResult", "CoupledStepper", "History", "run_transient"]
