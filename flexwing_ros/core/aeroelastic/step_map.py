"""The time-domain coupled step as a discrete-time linear system: its eigenvalues give flutter.

The coupled step of :class:`~.dynamic.CoupledStepper` maps the explicit state at t_n to the
state at t_(n+1): x_(n+1) = F(x_n). About a static aeroelastic equilibrium (a fixed point of F,
``test_coupled``) a small disturbance evolves as dx_(n+1) = J dx_n with J = dF/dx, so the
disturbance grows when an eigenvalue mu of J lies outside the unit circle. The eigenvalues of
this linear discrete-time system are what the flutter probes of the time domain measure:
a mode's growth rate is ln|mu| / dt and its frequency arg(mu) / (2 pi dt). This is the
state-space form of the same scheme (the UVLM's bound and wake circulations as states, the wake
linearized about the deformed lattice, the beam's Newmark step), with no p-k frequency matching
and no fit of a transient: the boundary at a time step is where the least stable mode reaches
|mu| = 1, and its limit dt -> 0 is the continuous model's.

The state vector x packs, in this order: the strains q, rates qd and accelerations qdd; the
aerodynamic loads the next structural step holds, as follower forces and moments (each node's
own frame: that is all the structural step uses of them); the bound circulations at t and at
t - dt; the wake circulations. F is the step itself, so the eigenvalues of J are the scheme's.
Some states are algebraic and add roots at 0 only: the accelerations (Newmark reads q, qd, qdd
in n combinations of the 3n) and the bound circulations at t (solved afresh from the wing and
the wake). The loads are not: they hold the coupling's one-step lag (all of it in the loose
scheme, what the passes leave in the strong one) and, through the second-order dGamma/dt, the
circulations of t - dt.

J is assembled column by column by central differences of F (F itself, not a model of it), in
scaled coordinates (every block scaled by its size at the equilibrium), with the structural
Newton iteration run to :data:`NEWTON_TOL` (its default 1e-8 would be the difference's noise),
no retry of a failed structural step as half steps (that would silently make F another
integrator for some columns: a failure raises instead), and a fixed number of predictor-corrector
passes (``subiteration_tol`` 0: the early stop of a pass whose change is below a tolerance would
make F depend on the perturbation's size).

Pure numerics: the stepper is built by the caller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from flexwing_ros.core.beam import BeamState

from .coupling import AeroLoads
from .dynamic import CoupledState, CoupledStepper

Array = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

#: The structural Newton tolerance of the linearization: the residual is then 1e-13 of the largest
#: force term (the floor of the scaled residual's round-off is ~1e-15 there), so the map F is
#: known to about 1e-13 relative, against perturbations of :data:`RELATIVE_STEP` (1e-6): the
#: differences carry 1e-7 relative noise, far below what moves an eigenvalue's growth rate.
NEWTON_TOL = 1e-13
#: Central-difference step, relative to each block's scale: the truncation error is O(step^2) of
#: the nonlinear terms (1e-12), the noise NEWTON_TOL / step (1e-7).
RELATIVE_STEP = 1e-6
#: The frequency (Hz) that sets the scale of rates and accelerations from that of the strains
#: (qd ~ 2 pi f q): J's eigenvalues do not depend on it (a diagonal similarity), the conditioning
#: of the differences and the eigenvectors' scaled shares (``participation``) do.
SCALE_FREQUENCY_HZ = 5.0
#: |mu| below this is an algebraic state's root at 0 seen through J's ~1e-7 noise (a physical
#: root there would decay by 1e8 in one step: a growth rate below -4,600 1/s at dt = 4 ms)
ZERO_ROOT = 1e-5


@dataclass(frozen=True)
class StateLayout:
    """Where each block of the packed state vector lies (:func:`pack`)."""

    n_dof: int
    n_nodes: int
    bound: tuple[int, int]  # (M, N) bound rings
    wake: tuple[int, int]  # (K, N) wake rings

    @property
    def blocks(self) -> dict[str, slice]:
        n, nn = self.n_dof, self.n_nodes
        nb = self.bound[0] * self.bound[1]
        nw = self.wake[0] * self.wake[1]
        sizes = (("q", n), ("qd", n), ("qdd", n), ("forces", 3 * nn), ("moments", 3 * nn),
                 ("gamma", nb), ("gamma_prev", nb), ("gamma_wake", nw))
        out, k = {}, 0
        for name, size in sizes:
            out[name] = slice(k, k + size)
            k += size
        return out

    @property
    def size(self) -> int:
        return self.blocks["gamma_wake"].stop


def layout_of(state: CoupledState) -> StateLayout:
    return StateLayout(state.beam.q.size, state.loads.forces.shape[0], tuple(state.aero.gamma.shape),  # type: ignore[arg-type]
                       tuple(state.aero.gamma_wake.shape))  # type: ignore[arg-type]


def follower_loads(loads: AeroLoads) -> AeroLoads:
    """The same loads in each node's own frame (rotations the identity): the structural step sees
    exactly the same follower forces and moments, being those of ``AeroLoads.beam_loads``."""
    own = loads.beam_loads()
    eye = np.broadcast_to(np.eye(3), loads.rotations.shape).copy()
    return AeroLoads(loads.t, own.follower_forces, own.follower_moments, eye, loads.lift, loads.CL, loads.force)


def pack(state: CoupledState) -> Array:
    """The state vector of ``state`` (the module doc lists its blocks)."""
    fl = follower_loads(state.loads)
    a = state.aero
    return np.concatenate([state.beam.q, state.beam.qd, state.beam.qdd, fl.forces.ravel(), fl.moments.ravel(),
                           a.gamma.ravel(), a.gamma_prev.ravel(), a.gamma_wake.ravel()])


def unpack(x: Array, template: CoupledState) -> CoupledState:
    """The coupled state with the values of ``x`` and everything else (time, wake grid, step count,
    kinematics) of ``template``."""
    lay = layout_of(template)
    b = lay.blocks
    nn = lay.n_nodes
    beam = BeamState(x[b["q"]].copy(), x[b["qd"]].copy(), x[b["qdd"]].copy(), template.beam.t)
    eye = np.broadcast_to(np.eye(3), (nn, 3, 3)).copy()
    L = template.loads
    loads = AeroLoads(L.t, x[b["forces"]].reshape(nn, 3).copy(), x[b["moments"]].reshape(nn, 3).copy(), eye,
                      L.lift, L.CL, L.force)
    a = template.aero
    aero = replace(a, gamma=x[b["gamma"]].reshape(lay.bound).copy(),
                   gamma_prev=x[b["gamma_prev"]].reshape(lay.bound).copy(),
                   gamma_wake=x[b["gamma_wake"]].reshape(lay.wake).copy())
    return CoupledState(beam, aero, loads, template.kinematics)


def state_scales(state: CoupledState, dof_scale: Array) -> Array:
    """A size for every component of the state vector at ``state``: the strains' by the beam's own
    dof scale times their largest scaled value, rates and accelerations by 2 pi f and (2 pi f)^2
    times that, each load and circulation block by its largest magnitude (floored, so that a
    block that is zero at the equilibrium, e.g. a wing at zero lift, still gets a step)."""
    lay = layout_of(state)
    b = lay.blocks
    x = pack(state)
    D = np.asarray(dof_scale, float)
    qs = max(float(np.max(np.abs(state.beam.q / D))), 1e-3)
    w = 2 * math.pi * SCALE_FREQUENCY_HZ
    s = np.empty(lay.size)
    s[b["q"]] = D * qs
    s[b["qd"]] = D * qs * w
    s[b["qdd"]] = D * qs * w * w
    for name in ("forces", "moments"):
        s[b[name]] = max(float(np.max(np.abs(x[b[name]]))), 1e-6)
    gmax = max(float(np.max(np.abs(x[b["gamma"]]))), 1e-6)
    for name in ("gamma", "gamma_prev", "gamma_wake"):
        s[b[name]] = gmax
    return s


class StepMap:
    """The coupled step about a fixed point, as F(x) on packed state vectors.

    Args:
        stepper: the coupled stepper (its dt, speed and sub-iterations are those of the map). The
            map takes it over: its Newton tolerance becomes :data:`NEWTON_TOL`, its passes are
            fixed and its failed steps are no longer retried (module doc); do not step it elsewhere.
        base: the state to linearize about (a fixed point of the step: a static equilibrium with
            its steady wake, ``stepper.initial_state(q)``).
    """

    def __init__(self, stepper: CoupledStepper, base: CoupledState) -> None:
        self.stepper = stepper
        stepper.subiteration_tol = 0.0
        stepper.structure.integrator.tol = NEWTON_TOL
        stepper.structure.integrator.max_subdivisions = 0
        stepper.structure.max_retries = 0
        self.base = base
        self.layout = layout_of(base)
        self.x0 = pack(base)
        self.scales = state_scales(base, stepper.model.beam.dof_scale)

    def __call__(self, x: Array) -> Array:
        return pack(self.stepper.step(unpack(x, self.base)).state)

    def fixed_point_residual(self) -> float:
        """max |F(x0) - x0| in scaled units (0 at an exact fixed point)."""
        return float(np.max(np.abs((self(self.x0) - self.x0) / self.scales)))

    def jacobian(self, relative_step: float = RELATIVE_STEP) -> Array:
        """J in scaled coordinates, S^-1 (dF/dx) S with S = diag(scales): the same eigenvalues as
        dF/dx, its eigenvectors scaled (multiply by :attr:`scales` for physical units)."""
        n = self.layout.size
        J = np.empty((n, n))
        S = self.scales
        for j in range(n):
            h = relative_step * S[j]
            xp = self.x0.copy()
            xp[j] += h
            xm = self.x0.copy()
            xm[j] -= h
            J[:, j] = (self(xp) - self(xm)) / (2.0 * relative_step) / S
        return J


@dataclass(frozen=True)
class DiscreteModes:
    """Eigenvalues of the step's Jacobian, upper half plane, as continuous-time equivalents.

    Attributes:
        mu: (m,) eigenvalues of J (Im >= 0), sorted by decreasing ``participation``.
        s: ln(mu) / dt, 1/s: Re the growth rate the time domain measures, Im / 2 pi the frequency.
        participation: the share of the eigenvector's scaled norm in the strains and their rates.
        shapes: (m, n_dof) the eigenvectors' strain parts (physical units).
        dt: the step, s.
    """

    mu: ComplexArray
    s: ComplexArray
    participation: Array
    shapes: ComplexArray
    dt: float

    @property
    def growth_rate(self) -> Array:
        return self.s.real

    @property
    def frequency_hz(self) -> Array:
        return self.s.imag / (2 * math.pi)

    @property
    def damping(self) -> Array:
        """g = 2 Re(s) / Im(s), the p-k convention (~ 2 zeta)."""
        return 2.0 * self.s.real / self.s.imag


def discrete_modes(J: Array, step_map: StepMap, *, min_frequency_hz: float = 0.05) -> DiscreteModes:
    """The oscillatory eigenvalues of J (frequency above ``min_frequency_hz`` and below half the
    Nyquist rate 1 / (4 dt), where the time domain resolves a cycle in four steps or more) with
    their strain shapes, the structural ones (largest share in q, qd) first."""
    dt = step_map.stepper.dt
    lay = step_map.layout
    b = lay.blocks
    mu, V = np.linalg.eig(J)
    # the algebraic states' roots are 0 but for the differences' noise (1e-12..1e-6): no growth rate
    nonzero = np.abs(mu) > ZERO_ROOT
    mu, V = mu[nonzero].astype(complex), V[:, nonzero]
    s = np.log(mu) / dt
    f = s.imag / (2 * math.pi)
    keep = (f > min_frequency_hz) & (f < 0.25 / dt)
    mu, s, V = mu[keep], s[keep], V[:, keep]
    beam = np.r_[b["q"], b["qd"]]
    part = np.sum(np.abs(V[beam]) ** 2, axis=0) / np.maximum(np.sum(np.abs(V) ** 2, axis=0), 1e-300)
    order = np.argsort(-part)
    shapes = (V[b["q"]] * step_map.scales[b["q"], None]).T
    return DiscreteModes(mu[order], s[order], part[order], shapes[order], dt)


__all__ = ["NEWTON_TOL", "RELATIVE_STEP", "DiscreteModes", "StateLayout", "StepMap", "discrete_modes", "follower_loads",
           "layout_of", "pack", "state_scales", "unpack"]
