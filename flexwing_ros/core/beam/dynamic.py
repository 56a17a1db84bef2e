"""Implicit Newmark time integration with Newton-Raphson sub-iterations (the paper's section 2.1.4).

The residual at t_(n+1) of the HHT-alpha form of ``M(q) qdd + h(q, qd) + C qd + K q = Q(q)`` is::

    r = [M qdd + h](q1, qd1, qdd1) + (1 + alpha) [C qd1 + K q1 - Q(q1)] - alpha [C qd0 + K q0 - Q(q0)]

with ``q1 = q0 + dt qd0 + dt^2 ((1/2 - beta) qdd0 + beta qdd1)`` and
``qd1 = qd0 + dt ((1 - gamma) qdd0 + gamma qdd1)``. ``alpha = 0, beta = 1/4, gamma = 1/2`` is the
average-acceleration (trapezoidal) rule: second order, unconditionally stable for linear systems,
no numerical dissipation. ``alpha`` in [-1/3, 0) with ``beta = (1 - alpha)^2 / 4``,
``gamma = 1/2 - alpha`` damps the high frequencies (Hilber, Hughes & Taylor 1977) and stays second
order.

As in the paper, the iteration matrix ``S = M / (beta dt^2) + (1 + alpha) (gamma / (beta dt) C + K)``
is built from the mass matrix at a predictor; the residual is exact, so the converged state is the
Newmark solution to the Newton tolerance and only the convergence rate depends on the terms left
out of S (load, centrifugal and gyroscopic stiffness, of order dt^2 relative to M). S changes with
the deflection only through M(q), which moves little in one step, so its Cholesky factor is held
from step to step along one trajectory (modified Newton across steps): a step that continues the
last one (it starts from the state that step returned, with the same dt) iterates with the held
factor as long as every iteration cuts the residual by ``hold_rate`` or more; the first iteration
that does not rebuilds S at the current iterate, and that factor is held from then on. Any other
step (a new trajectory, another dt, after a failed attempt) builds S at its predictor, as before. Loads are held constant within a step (with
HHT the applied force at t_n is that of the same loads at q_n). Residuals
are measured in the scaled coordinates of :attr:`StrainBeam.dof_scale`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from flexwing_ros.errors import ConvergenceError

from . import kinematics as kin_mod
from .kinematics import BeamKinematics
from .model import BeamLoads, StrainBeam

FloatArray = NDArray[np.float64]
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class BeamState:
    """Explicit dynamic state: strains, strain rates and accelerations at time t.

    Attributes:
        q, qd, qdd: (n,) each; t: s.
    """

    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    t: float = 0.0

    @classmethod
    def at_rest(cls, q: FloatArray, t: float = 0.0) -> BeamState:
        """A state at rest (zero rates and accelerations) with strains q."""
        q = np.asarray(q, dtype=float)
        return cls(q.copy(), np.zeros_like(q), np.zeros_like(q), t)


@dataclass(frozen=True)
class StepResult:
    """Outcome of one time step: the new state, whether Newton converged, its iterations and the
    final scaled residual norm.

    ``kinematics``: the nodal kinematics at the returned state (from the converged iterate's own
    evaluation, so callers need not recompute them), or None when not converged. ``strains``
    ((3, N, 6): full strains, rates, accelerations) and ``energies`` ((kinetic, strain), J) of the
    returned state, when the compiled step had them at hand (else None: compute them from the state).
    """

    state: BeamState
    converged: bool
    iterations: int
    residual: float
    kinematics: BeamKinematics | None = None
    strains: FloatArray | None = None
    energies: tuple[float, float] | None = None


class NewmarkIntegrator:
    """Newmark / HHT-alpha integrator for a :class:`StrainBeam`.

    Args:
        beam: the model.
        damping: (n, n) constant damping matrix (see :mod:`.modal` for modal and Rayleigh), or None.
        alpha: HHT parameter in [-1/3, 0]; 0 is the average-acceleration rule.
        beta, gamma: Newmark parameters; default from alpha (1/4 and 1/2 when alpha = 0).
        tol: Newton convergence when ``||D r|| <= tol * ref`` with ref the norm of the largest force
            term (inertial, elastic, applied) in scaled units, plus an absolute floor ``tol * 1e-8``.
        max_iterations: Newton iterations per (sub-)step before giving up.
        raise_on_failure: raise ConvergenceError (default) or return ``converged=False``.
        max_subdivisions: on failure, retry as two half steps, at most this deep (0: never).
        refresh_after: rebuild the iteration matrix at the current iterate after this many
            iterations without convergence.
        hold_rate: keep the iteration matrix's factor from step to step while each iteration
            cuts the scaled residual by this factor or more (module docstring); 0 builds it anew
            every step.
    """

    def __init__(
        self,
        beam: StrainBeam,
        damping: FloatArray | None = None,
        alpha: float = 0.0,
        beta: float | None = None,
        gamma: float | None = None,
        tol: float = 1e-10,
        max_iterations: int = 25,
        raise_on_failure: bool = True,
        max_subdivisions: int = 4,
        refresh_after: int = 8,
        hold_rate: float = 0.1,
    ) -> None:
        if not -1.0 / 3.0 - 1e-12 <= alpha <= 0.0:
            raise ValueError(f"`alpha` must lie in [-1/3, 0], got {alpha}")
        self.beam = beam
        self.alpha = float(alpha)
        self.beta = (1.0 - alpha) ** 2 / 4.0 if beta is None else float(beta)
        self.gamma = 0.5 - alpha if gamma is None else float(gamma)
        if self.beta <= 0 or self.gamma <= 0:
            raise ValueError("`beta` and `gamma` must be > 0")
        n = beam.n_dof
        self.damping = np.zeros((n, n)) if damping is None else np.asarray(damping, float)
        if self.damping.shape != (n, n):
            raise ValueError(f"`damping` must have shape ({n}, {n})")
        self._damping_c = np.ascontiguousarray(self.damping)
        self.tol = tol
        self.max_iterations = max_iterations
        self.raise_on_failure = raise_on_failure
        if max_subdivisions < 0 or refresh_after < 1:
            raise ValueError("`max_subdivisions` must be >= 0 and `refresh_after` >= 1")
        self.max_subdivisions = int(max_subdivisions)
        self.refresh_after = int(refresh_after)
        if not 0.0 <= hold_rate < 1.0:
            raise ValueError(f"`hold_rate` must lie in [0, 1), got {hold_rate}")
        self.hold_rate = float(hold_rate)
        self.steps_taken = 0
        #: factorizations of the iteration matrix so far (a diagnostic of the held factor)
        self.factorizations = 0
        # The held factor: the compiled path's (n, n) upper factor, or the reference's cho_factor
        # pair, with the state it was last used to reach, the dt and the path it was built for.
        self._factor = np.zeros((n, n))
        self._chol: tuple[FloatArray, bool] | None = None
        self._held_state: BeamState | None = None
        self._held_start: BeamState | None = None
        self._held_dt = 0.0
        self._held_compiled = False

    def _holds_for(self, state: BeamState, dt: float, compiled: bool) -> bool:
        """Whether the held factor serves a step from ``state`` by ``dt`` (it continues the last)."""
        return (self.hold_rate > 0.0 and self._held_state is not None
                and (state is self._held_state or state is self._held_start)
                and dt == self._held_dt and compiled == self._held_compiled)

    def _hold(self, start: BeamState, result: StepResult, dt: float, compiled: bool, valid: bool) -> None:
        # held for the step that continues this one, and for this step taken again from the same
        # start (a predictor-corrector pass under corrected loads)
        ok = valid and result.converged
        self._held_state = result.state if ok else None
        self._held_start = start if ok else None
        self._held_dt = dt
        self._held_compiled = compiled

    def reset(self) -> None:
        """Drop the held factor: the next step builds the iteration matrix at its predictor."""
        self._held_state = self._held_start = None
        self._chol = None

    def initial_state(
        self, q: FloatArray, qd: FloatArray | None = None, loads: BeamLoads | None = None, t: float = 0.0
    ) -> BeamState:
        """A consistent initial state: accelerations from the equations of motion at (q, qd)."""
        beam = self.beam
        q = np.asarray(q, float)
        qd = np.zeros_like(q) if qd is None else np.asarray(qd, float)
        ev = beam.evaluate(q, qd, np.zeros_like(q), loads, mass_matrix=True)
        assert ev.mass is not None
        rhs = ev.applied - ev.inertial - self.damping @ qd - beam.stiffness @ q
        qdd = scipy.linalg.cho_solve(scipy.linalg.cho_factor(ev.mass), rhs)
        return BeamState(q.copy(), qd.copy(), qdd, t)

    def step(self, state: BeamState, dt: float, loads: BeamLoads | None) -> StepResult:
        """Advance ``state`` by ``dt`` under ``loads`` (held constant over the step).

        If Newton fails, the step is retried as two halves, recursively up to
        ``max_subdivisions`` times (dt / 2^max_subdivisions), with the same loads; the result then
        reports the total iterations of the sub-steps.

        Raises:
            ConvergenceError: Newton did not converge even on the smallest sub-step (with
                ``step``, ``iterations`` and ``residual``), unless ``raise_on_failure`` is False.
        """
        if not dt > 0:
            raise ValueError(f"`dt` must be > 0, got {dt}")
        res = self._subdivided(state, dt, loads, 0)
        if res.converged:
            self.steps_taken += 1
            return res
        msg = f"Newmark step at t = {state.t:.6g} s did not converge"
        if self.raise_on_failure:
            raise ConvergenceError(msg, step=self.steps_taken, iterations=res.iterations, residual=res.residual)
        log.warning("%s (residual %.3e)", msg, res.residual)
        return res

    def _subdivided(self, state: BeamState, dt: float, loads: BeamLoads | None, depth: int) -> StepResult:
        res = self._attempt(state, dt, loads)
        if res.converged or depth >= self.max_subdivisions:
            return res
        log.debug("Newmark step at t = %.6g s, dt = %.3g s: retrying as two halves", state.t, dt)
        first = self._subdivided(state, 0.5 * dt, loads, depth + 1)
        if not first.converged:
            return StepResult(first.state, False, res.iterations + first.iterations, first.residual)
        second = self._subdivided(first.state, 0.5 * dt, loads, depth + 1)
        return StepResult(second.state, second.converged, res.iterations + first.iterations + second.iterations,
                          second.residual, second.kinematics, second.strains, second.energies)

    def _attempt(self, state: BeamState, dt: float, loads: BeamLoads | None) -> StepResult:
        """One Newmark step with modified Newton; never raises."""
        if kin_mod.USE_COMPILED:
            return self._attempt_compiled(state, dt, loads)
        beam = self.beam
        K, C = beam.stiffness, self.damping
        D = beam.dof_scale
        a, b, g = self.alpha, self.beta, self.gamma
        q0, qd0, qdd0 = state.q, state.qd, state.qdd
        # Predictor: constant acceleration.
        qdd = qdd0.copy()
        q = q0 + dt * qd0 + dt * dt * ((0.5 - b) * qdd0 + b * qdd)
        qd = qd0 + dt * ((1.0 - g) * qdd0 + g * qdd)
        old = 0.0
        if a != 0.0:
            Q0 = beam.applied_force(q0, loads) if loads is not None else 0.0
            old = C @ qd0 + K @ q0 - Q0
        chol = self._chol if self._holds_for(state, dt, False) else None
        stale = chol is not None  # an earlier step's factor: watch its contraction
        res = res_prev = np.inf
        for it in range(1, self.max_iterations + 1):
            # The iteration matrix is built at the predictor (or held from the last step) and, if
            # convergence is slow, rebuilt once at the current iterate (large rotations within the
            # step change M).
            refresh = chol is None or it == self.refresh_after + 1
            ev = beam.evaluate(q, qd, qdd, loads, mass_matrix=refresh)
            elastic = C @ qd + K @ q
            r = ev.inertial + (1.0 + a) * (elastic - ev.applied) - a * old
            Dr = D * r
            res = float(np.linalg.norm(Dr))
            if not np.isfinite(res):
                break
            ref = max(float(np.linalg.norm(D * ev.inertial)), float(np.linalg.norm(D * elastic)),
                      float(np.linalg.norm(D * ev.applied)))
            if res <= self.tol * ref + self.tol * 1e-8:
                out = StepResult(BeamState(q, qd, qdd, state.t + dt), True, it - 1, res, ev.nodes)
                self._chol = chol
                self._hold(state, out, dt, False, chol is not None)
                return out
            if stale and not refresh and res > self.hold_rate * res_prev:
                refresh = True  # the held factor no longer contracts fast: rebuild it here
                ev = beam.evaluate(q, qd, qdd, loads, mass_matrix=True)
            res_prev = res
            if refresh:
                assert ev.mass is not None
                S = ev.mass / (b * dt * dt) + (1.0 + a) * (g / (b * dt) * C + K)
                self.factorizations += 1
                stale = False
                try:
                    chol = scipy.linalg.cho_factor(D[:, None] * S * D[None, :], check_finite=False)
                except np.linalg.LinAlgError:
                    chol = None
                    break
            dq = -D * scipy.linalg.cho_solve(chol, Dr, check_finite=False)
            q = q + dq
            qd = qd + g / (b * dt) * dq
            qdd = qdd + dq / (b * dt * dt)
        out = StepResult(BeamState(q, qd, qdd, state.t + dt), False, self.max_iterations, res)
        self._hold(state, out, dt, False, False)
        return out

    def _attempt_compiled(self, state: BeamState, dt: float, loads: BeamLoads | None) -> StepResult:
        """:meth:`_attempt` as one compiled call (:func:`._step.newmark_kernel`), same semantics.

        ``loads`` may also be an object with ``pack(beam) -> bool`` that writes itself into the
        beam's workspace (coupling.AeroLoads' follower form, packed by a kernel)."""
        beam = self.beam
        ws = beam.workspace()
        K, C = beam.stiffness, self._damping_c
        q0, qd0, qdd0 = state.q, state.qd, state.qdd
        if not (q0.flags.c_contiguous and qd0.flags.c_contiguous and qdd0.flags.c_contiguous
                and q0.dtype == qd0.dtype == qdd0.dtype == np.float64):
            q0, qd0, qdd0 = (np.ascontiguousarray(x, dtype=float) for x in (q0, qd0, qdd0))
        pack = getattr(loads, "pack", None)
        have_loads = pack(beam) if pack is not None else beam.pack_loads(loads)
        old = ws.zero
        if self.alpha != 0.0:
            old = C @ qd0 + K @ q0
            if have_loads:
                ws.evaluate(q0, None, None, False, False, True)
                old = old - ws.applied
        out = ws.newmark(
            q0, qd0, qdd0, dt, self.alpha, self.beta, self.gamma, K, C, beam.dof_scale, old, self.tol,
            self.max_iterations, self.refresh_after, have_loads, self._factor,
            self._holds_for(state, dt, True), self.hold_rate,
        )
        self.factorizations += out.factorizations
        if out.converged:
            res = StepResult(BeamState(out.q, out.qd, out.qdd, state.t + dt), True, out.iterations, out.residual,
                             out.kinematics(), out.strains, out.energies)
        else:
            res = StepResult(BeamState(out.q, out.qd, out.qdd, state.t + dt), False, out.iterations, out.residual)
        self._hold(state, res, dt, True, out.factor_valid)
        return res
