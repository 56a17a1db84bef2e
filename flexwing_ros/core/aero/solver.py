"""Steady and unsteady vortex-lattice solvers with a fixed wake, and their loads.

The boundary condition (the paper's Eqs. 51-54, Katz & Plotkin section 13.12) at every
collocation point k::

    sum_l A_kl Gamma_l = -(V_inf + v_gust - v_motion + v_wake) . n_k

with A the normal influence of the bound rings. The Kutta condition (Katz & Plotkin 13.12): the
wake row shed at each step carries the trailing-edge ring's circulation of the previous step, so
the net vortex on the trailing-edge ring line (a quarter panel behind the trailing edge) is the
vorticity shed during the step, where the 2-D discrete-vortex method puts it (K&P 13.8 advise 0.2
to 0.3 of the step's travel behind the edge). Placing it one row further (an implicit first wake
row in the matrix) delays the Wagner lift build-up by a step: +12 % at s = 2, measured. The
steady solve uses the implicit form (its wake is one horseshoe row carrying Gamma_TE).

The fixed wake (the paper's Fig. 3) is a flat sheet of ring rows behind the trailing edge along
the free stream, each row ``U dt`` long, out to ``wake_length_chords``. The first row is attached
to the current trailing edge; the others do not move. Each step the wake circulations shift one
row downstream. Far-wake treatment (``far_wake="horseshoe"``, default): behind the last row a
horseshoe row reaching 10^4 chords downstream holds the circulation of the last row to leave the
wake, so the steady limit does not depend on the wake length and a truncated wake sheds no
spurious starting vortex; ``far_wake="none"`` drops the circulation leaving the wake.

Loads (the paper's Eq. 55, the unsteady Bernoulli equation; Katz & Plotkin Eq. 13.37) per panel::

    dp_ij = rho [ (V . tau_i) (Gamma_ij - Gamma_i-1,j) / dc_ij
                + (V . tau_j) (Gamma_ij - Gamma_i,j-1) / db_ij + dGamma_ij / dt ]

with V the kinematic velocity plus the velocity induced by the wake and the bound chordwise
(trailing) segments at the collocation point. They are evaluated in the equivalent vector form,
rho dGamma (V x l) on each bound segment l (whose normal component is the expression above and
whose in-plane component is the induced drag, Katz & Plotkin Eq. 13.39), plus rho times the rate
of the potential jump integrated over the panel along n (see ``_Engine.loads``: the panel average
of dGamma/dt, 1/4 from the ring ahead and 3/4 from its own ring).
dGamma/dt is the second-order backward difference once two smooth steps exist, else first order.
"""

from __future__ import annotations

import functools
import logging
import math
from dataclasses import dataclass, replace
from typing import Callable, NamedTuple

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from flexwing_ros.core.aero import _step
from flexwing_ros.core.aero.biot_savart import resolve_kernel, segment_influence, segment_velocity_numpy
from flexwing_ros.core.aero.lattice import (
    VortexLattice,
    check_grid,
    grid_influence,
    grid_segments,
    grid_velocity_sum,
    rings_from_segments,
)
from flexwing_ros.core.aero.settings import Mirror, UVLMConfig, mean_chord
from flexwing_ros.core.beam.so3 import cross as _cross

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
Gust = Callable[[FloatArray, float], FloatArray]

#: Length of the far-wake horseshoe legs, in reference chords: their closing segment then
#: changes the velocity at the wing by a relative ~(span / 1e4 chords)^2, below 1e-6.
FAR_LENGTH_CHORDS = 1.0e4


@dataclass(frozen=True, eq=False)
class AeroResult:
    """Loads of one solve (frame of the grid, SI).

    Attributes:
        t: time, s.
        gamma: (M, N) ring circulations, m^2/s (positive = lift along the normal).
        dgamma_dt: (M, N) their time derivative, m^2/s^2.
        delta_p: (M, N) pressure difference lower minus upper (along the normal), Pa (Eq. 55).
        panel_forces: (M, N, 3) force on each panel, N.
        panel_points: (M, N, 3) point of action: the midpoint of the panel's bound quarter-chord
            segment, m.
        panel_moments: (M, N, 3) couple about ``panel_points`` completing the resultant (from
            the dGamma/dt terms acting at 1/8 and 5/8 of the panel chord and the chordwise
            segments' forces at their midpoints), N m.
        force: (3,) total force, N. moment: (3,) total moment about ``moment_point``, N m.
        lift: force component along the lift direction (up, perpendicular to the stream), N.
        drag: induced drag, the force component along the stream, N.
        CL, CDi, CM: lift, induced-drag and pitching-moment coefficients on q, S and c (CM about
            ``pitch_axis`` through ``moment_point``: nose-up positive in frame B).
        spanwise_cl: (N,) sectional lift coefficient of each strip (lift / (q * strip area)).
        dynamic_pressure: q = rho |V_inf|^2 / 2, Pa. reference_area: S, m^2. reference_chord: c, m.
        collocation_velocity: (M, N, 3) the velocity V used in Eq. 55, m/s.
        CDi_trefftz: induced drag coefficient from the Trefftz plane (steady solves only, else
            None): the far-field value, exact for the discrete trailing-vortex system.
    """

    t: float
    gamma: FloatArray
    dgamma_dt: FloatArray
    delta_p: FloatArray
    panel_forces: FloatArray
    panel_points: FloatArray
    panel_moments: FloatArray
    force: FloatArray
    moment: FloatArray
    lift: float
    drag: float
    CL: float
    CDi: float
    CM: float
    spanwise_cl: FloatArray
    dynamic_pressure: float
    reference_area: float
    reference_chord: float
    collocation_velocity: FloatArray
    CDi_trefftz: float | None = None


@dataclass(frozen=True, eq=False)
class AeroState:
    """Explicit state of the unsteady solver after a solve at time ``t``.

    Attributes:
        t: time, s. step: steps taken since :meth:`UnsteadyVLM.initialize`.
        dt: the time step the wake spacing was built for, s (row length = |V_inf| dt).
        freestream: (3,) V_inf, m/s.
        gamma: (M, N) bound circulations at t. gamma_prev: (M, N) at t - dt.
        smooth: how many of (gamma, gamma_prev) lie after the last discontinuity (0..2): the
            backward difference of dGamma/dt only reaches over smooth values.
        wake_grid: (K+1, N+1, 3) fixed wake ring grid (row 0 is replaced by the current trailing
            edge at each solve), m.
        gamma_wake: (K, N) wake circulations, row 0 the row shed at the last step (the
            trailing edge's circulation of the step before), the last row the far-wake horseshoe
            when ``far_wake="horseshoe"``.
    """

    t: float
    step: int
    dt: float
    freestream: FloatArray
    gamma: FloatArray
    gamma_prev: FloatArray
    smooth: int
    wake_grid: FloatArray
    gamma_wake: FloatArray


@functools.lru_cache(maxsize=64)
def merge_starts(rows: int, ratio: float) -> tuple[int, ...]:
    """First fine row of each merged group of ``rows`` wake rows (see ``wake_merge_ratio``).

    Row k starts k rows behind the trailing-edge line; a group starting there holds
    max(1, floor(ratio k)) rows, so its length never exceeds ``ratio`` times its distance.
    """
    starts: list[int] = []
    k = 0
    while k < rows:
        starts.append(k)
        k += max(1, int(ratio * k)) if ratio > 0.0 else 1
    return tuple(starts)


class AeroStep(NamedTuple):
    """What :meth:`UnsteadyVLM.step` returns: the new state and its loads."""

    state: AeroState
    result: AeroResult


def _freestream(v: FloatArray) -> tuple[FloatArray, float, FloatArray]:
    v = np.asarray(v, dtype=np.float64)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"`freestream` must be a finite 3-vector, got {v!r}")
    u = float(np.linalg.norm(v))
    if u <= 0.0:
        raise ValueError("`freestream` must be non-zero")
    return v, u, v / u


@dataclass(eq=False)
class _System:
    """Influence data of one geometry, as :meth:`_Engine.system` builds it.

    Attributes:
        lu: LU factors of the influence matrix (scipy.linalg.lu_factor).
        v_chord: (3 P, M (N+1)) velocity at the collocation points per unit bound chordwise segment.
        v_te: (3 P, N) the same for the trailing-edge ring segments.
        v_head: (P, N, 3) velocity of the steady solve's implicit wake rings, or None.
        hits: how many times in a row this geometry was asked for again.
        wake: (wake grid, (3 P, K N) wake influence matrix) of a held geometry, or None.
    """

    lu: tuple[FloatArray, NDArray[np.int32]]
    v_chord: FloatArray
    v_te: FloatArray
    v_head: FloatArray | None
    hits: int = 0
    wake: tuple[FloatArray, FloatArray] | None = None


class _Engine:
    """Assembly, solution and loads shared by the steady and unsteady solvers.

    Holds the cache of the last geometry: the LU factors of the influence matrix, the bound
    chordwise-segment influences and the wake influences. It only memoizes: results never depend
    on what is cached.
    """

    def __init__(self, config: UVLMConfig) -> None:
        self.config = config
        self.kernel = resolve_kernel(config.kernel)
        self.mirror = config.mirror if config.mirror_root else None
        self._key: tuple[FloatArray, FloatArray] | None = None
        self._sys: _System | None = None
        self.factorizations = 0  # work counter, for tests and benchmarks
        self.wake_matrix_builds = 0

    def _seg_influence(self, points: FloatArray, a: FloatArray, b: FloatArray, core: float) -> FloatArray:
        seg = segment_influence(points, a, b, core, self.kernel)
        if self.mirror is not None:
            seg = seg + segment_influence(self.mirror.reflect_points(points), a, b, core, self.kernel) @ self.mirror.matrix()
        return seg

    def system(self, lat: VortexLattice, wake_head: FloatArray | None, core: float) -> _System:
        """Influence data of a geometry: the bound rings, plus (steady solve) an implicit wake
        ``wake_head`` (2, N+1, 3) whose rings carry the trailing-edge circulation."""
        head_key = np.zeros((0,)) if wake_head is None else wake_head
        if (
            self._sys is not None and self._key is not None
            and np.array_equal(self._key[0], lat.grid) and np.array_equal(self._key[1], head_key)
        ):
            self._sys.hits += 1
            return self._sys
        m, n = lat.shape
        pts = lat.collocation.reshape(-1, 3)
        a, b = grid_segments(lat.rings)
        seg = self._seg_influence(pts, a, b, core)  # (P, S_b, 3)
        v_bound = rings_from_segments(seg, m, n)  # (P, M, N, 3)
        n_p = pts.shape[0]
        # Velocity matrices laid out (P*3, columns) so each use is one BLAS matrix-vector product.
        v_chord = np.ascontiguousarray(seg[:, (m + 1) * n :].transpose(0, 2, 1)).reshape(3 * n_p, m * (n + 1))
        v_te = np.ascontiguousarray(seg[:, m * n : (m + 1) * n].transpose(0, 2, 1)).reshape(3 * n_p, n)
        nrm = lat.normals.reshape(-1, 3)
        aic = np.einsum("pmnk,pk->pmn", v_bound, nrm)
        v_head = None
        if wake_head is not None:
            v_head = grid_influence(pts, wake_head, core, self.kernel, self.mirror)[:, 0]  # (P, N, 3)
            aic[:, m - 1, :] += np.einsum("pnk,pk->pn", v_head, nrm)
        lu = scipy.linalg.lu_factor(aic.reshape(m * n, m * n), check_finite=False)
        self.factorizations += 1
        self._key = (lat.grid.copy(), head_key.copy())
        self._sys = _System(lu=lu, v_chord=v_chord, v_te=v_te, v_head=v_head)
        return self._sys

    def wake_velocity(
        self, sys: _System, lat: VortexLattice, wake: FloatArray, gamma_wake: FloatArray, core: float
    ) -> FloatArray:
        """(P, 3) velocity at the collocation points of the wake rings ``gamma_wake`` (K, N) on
        the ring grid ``wake`` (K+1, N+1, 3); a held geometry reuses an influence matrix."""
        pts = lat.collocation.reshape(-1, 3)
        if gamma_wake.shape[0] == 0:
            return np.zeros_like(pts)
        cached = sys.wake
        if cached is not None and np.array_equal(cached[0], wake):
            return (cached[1] @ gamma_wake.ravel()).reshape(-1, 3)
        if sys.hits >= 1:
            # The same geometry twice in a row: it is probably held, so the matrix pays off.
            mat = grid_influence(pts, wake, core, self.kernel, self.mirror)  # (P, K, N, 3)
            mat = np.ascontiguousarray(mat.transpose(0, 3, 1, 2)).reshape(3 * pts.shape[0], -1)
            self.wake_matrix_builds += 1
            sys.wake = (wake.copy(), mat)
            return (mat @ gamma_wake.ravel()).reshape(-1, 3)
        return grid_velocity_sum(pts, wake, gamma_wake, core, self.kernel, self.mirror)

    def solve(
        self,
        lat: VortexLattice,
        wake_head: FloatArray | None,
        wake: FloatArray,
        gamma_wake: FloatArray,
        kinematic: FloatArray,
        core: float,
    ) -> tuple[FloatArray, FloatArray]:
        """Solve the boundary condition.

        Returns:
            gamma (M, N); the velocity (M, N, 3) at the collocation points induced by the
            trailing vortex system (Katz & Plotkin 13.12): the wake, the bound chordwise segments
            and the trailing-edge segment (which with the wake's first row is the vorticity just
            shed), but not the bound spanwise vortices.
        """
        m, n = lat.shape
        sys = self.system(lat, wake_head, core)
        v_w = self.wake_velocity(sys, lat, wake, gamma_wake, core)
        rhs = -np.einsum("pk,pk->p", kinematic.reshape(-1, 3) + v_w, lat.normals.reshape(-1, 3))
        gamma = scipy.linalg.lu_solve(sys.lu, rhs, check_finite=False).reshape(m, n)
        chord = np.zeros((m, n + 1))
        chord[:, :-1] += gamma
        chord[:, 1:] -= gamma
        v = v_w + (sys.v_chord @ chord.ravel()).reshape(-1, 3)
        v += (sys.v_te @ -gamma[-1]).reshape(-1, 3)
        if sys.v_head is not None:
            v += np.einsum("pnk,n->pk", sys.v_head, gamma[-1])
        return gamma, v.reshape(m, n, 3)

    def loads(
        self,
        lat: VortexLattice,
        gamma: FloatArray,
        dgamma_dt: FloatArray,
        velocity: FloatArray,
        freestream: FloatArray,
        t: float,
    ) -> AeroResult:
        """Eq. 55 loads of a solved lattice; ``velocity`` (M, N, 3) is V at the collocation points."""
        cfg = self.config
        rho = cfg.density
        m, n = lat.shape
        _, u, e = _freestream(freestream)
        q = 0.5 * rho * u * u
        r = lat.rings
        # Spanwise (leading) segments of each ring: from r[i, j+1] to r[i, j].
        d_lead = gamma.copy()
        d_lead[1:] -= gamma[:-1]
        l_lead = r[:-1, :-1] - r[:-1, 1:]
        f_lead = rho * d_lead[..., None] * _cross(velocity, l_lead)
        # Chordwise segments from r[i, j] to r[i+1, j], velocity averaged over the adjacent panels.
        d_chord = np.zeros((m, n + 1))
        d_chord[:, :-1] += gamma
        d_chord[:, 1:] -= gamma
        if self.mirror is not None:
            d_chord[:, 0] = 0.0  # the root segment and its image cancel
        v_chord = np.empty((m, n + 1, 3))
        v_chord[:, 1:-1] = 0.5 * (velocity[:, 1:] + velocity[:, :-1])
        v_chord[:, 0] = velocity[:, 0]
        v_chord[:, -1] = velocity[:, -1]
        l_chord = r[1:] - r[:-1]
        f_chord = rho * d_chord[..., None] * _cross(v_chord, l_chord)
        mid_chord = 0.5 * (r[1:] + r[:-1])
        share = np.full((m, n + 1), 0.5)
        share[:, 0] = 1.0
        share[:, -1] = 1.0
        # Unsteady term: rho times the rate of the potential jump integrated over the panel. The
        # jump is Gamma_i-1 ahead of the panel's quarter chord and Gamma_i behind it, so the panel
        # takes 1/4 of dGamma_i-1/dt and 3/4 of dGamma_i/dt (acting at 1/8 and 5/8 of its chord),
        # and no ring pushes on the quarter panel it reaches past the trailing edge. Using
        # dGamma_ij/dt on the whole panel instead adds that quarter panel: +8.7 % instead of
        # +5.1 % on the heave lift at k = 1 with M = 8 (measured; both converge as 1/M).
        g = lat.grid
        le_mid = 0.5 * (g[:-1, :-1] + g[:-1, 1:])
        te_mid = 0.5 * (g[1:, :-1] + g[1:, 1:])
        dg_front = np.zeros_like(dgamma_dt)
        dg_front[1:] = dgamma_dt[:-1]
        f_unst_front = rho * (0.25 * dg_front * lat.areas)[..., None] * lat.normals
        f_unst_back = rho * (0.75 * dgamma_dt * lat.areas)[..., None] * lat.normals
        f_unst = f_unst_front + f_unst_back
        pts = lat.quarter_chord
        fc_left = share[:, :-1, None] * f_chord[:, :-1]  # the panel's root-side segment
        fc_right = share[:, 1:, None] * f_chord[:, 1:]  # its tip-side segment
        forces = f_lead + f_unst + fc_left + fc_right
        couples = (
            _cross(le_mid + 0.125 * (te_mid - le_mid) - pts, f_unst_front)
            + _cross(le_mid + 0.625 * (te_mid - le_mid) - pts, f_unst_back)
            + _cross(mid_chord[:, :-1] - pts, fc_left)
            + _cross(mid_chord[:, 1:] - pts, fc_right)
        )
        total = forces.sum(axis=(0, 1))
        ref = np.asarray(cfg.moment_point, dtype=np.float64)
        moment = _cross(pts - ref, forces).sum(axis=(0, 1)) + couples.sum(axis=(0, 1))
        up = np.asarray(cfg.lift_axis, dtype=np.float64)
        lift_dir = up - np.dot(up, e) * e
        lift_dir /= np.linalg.norm(lift_dir)
        area = cfg.reference_area or float(lat.areas.sum())
        chord = cfg.chord(lat.grid)
        axis = np.asarray(cfg.pitch_axis, dtype=np.float64)
        axis = axis / np.linalg.norm(axis)
        lift = float(total @ lift_dir)
        drag = float(total @ e)
        strip_lift = np.einsum("mnk,k->n", forces, lift_dir)
        return AeroResult(
            t=float(t),
            gamma=gamma,
            dgamma_dt=dgamma_dt,
            delta_p=np.einsum("mnk,mnk->mn", forces, lat.normals) / lat.areas,
            panel_forces=forces,
            panel_points=pts,
            panel_moments=couples,
            force=total,
            moment=moment,
            lift=lift,
            drag=drag,
            CL=lift / (q * area),
            CDi=drag / (q * area),
            CM=float(moment @ axis) / (q * area * chord),
            spanwise_cl=strip_lift / (q * lat.areas.sum(axis=0)),
            dynamic_pressure=q,
            reference_area=area,
            reference_chord=chord,
            collocation_velocity=velocity,
        )


def _kinematic(
    lat: VortexLattice, freestream: FloatArray, grid_velocity: FloatArray | None, gust: Gust | None, t: float
) -> FloatArray:
    """(M, N, 3) V_inf + v_gust - v_motion at the collocation points."""
    v = np.broadcast_to(freestream, lat.collocation.shape) - lat.collocation_velocity(grid_velocity)
    if gust is not None:
        m, n = lat.shape
        g = np.asarray(gust(lat.collocation.reshape(-1, 3), t), dtype=np.float64)
        if g.shape != (m * n, 3):
            raise ValueError(f"the gust returned shape {g.shape}, expected ({m * n}, 3)")
        v = v + g.reshape(m, n, 3)
    return np.ascontiguousarray(v)


def trefftz_drag(
    te_line: FloatArray,
    gamma_te: FloatArray,
    freestream: FloatArray,
    density: float,
    lift_axis: FloatArray,
    mirror: Mirror | None = None,
) -> float:
    """Induced drag (N) of a steady trailing-vortex sheet in the Trefftz plane.

    The trailing vortices leave the ring line ``te_line`` (N+1, 3) along the stream, carrying
    gamma_te[j] - gamma_te[j-1]; far downstream they are doubly infinite lines whose downwash w at
    the strip centres gives D = -rho / 2 sum_j Gamma_j (w_j . up) db_j (Katz & Plotkin 12.3).
    """
    _, _, e = _freestream(freestream)
    n = gamma_te.shape[0]
    length = 1.0e6 * float(np.ptp(te_line, axis=0).max() + 1.0)
    strength = np.zeros(n + 1)
    strength[:-1] += gamma_te
    strength[1:] -= gamma_te
    a = te_line - length * e
    b = te_line + length * e
    mid = 0.5 * (te_line[1:] + te_line[:-1])
    v = segment_velocity_numpy(mid, a, b, strength, 0.0)
    if mirror is not None:
        v = v + segment_velocity_numpy(mirror.reflect_points(mid), a, b, strength, 0.0) @ mirror.matrix()
    up = np.asarray(lift_axis, dtype=np.float64)
    up = up - np.dot(up, e) * e
    up /= np.linalg.norm(up)
    seg = te_line[1:] - te_line[:-1]
    db = np.linalg.norm(seg - np.outer(seg @ e, e), axis=-1)
    return float(-0.5 * density * np.sum(gamma_te * (v @ up) * db))


class SteadyVLM:
    """Steady vortex-lattice solve of a rigid or deformed wing with a wake along the free stream.

    The wake is one ring row per strip from the trailing-edge ring segment along the free stream,
    to 10^4 chords (``steady_wake="infinite"``) or closed at ``wake_length_chords``.
    """

    def __init__(self, config: UVLMConfig | None = None) -> None:
        self.config = config or UVLMConfig()
        self._engine = _Engine(self.config)

    @property
    def factorizations(self) -> int:
        """How many influence matrices were factorized (a work counter)."""
        return self._engine.factorizations

    def wake_grid(self, lat: VortexLattice, freestream: FloatArray) -> FloatArray:
        """(2, N+1, 3) the steady wake ring grid of ``lat``."""
        _, _, e = _freestream(freestream)
        c = self.config.chord(lat.grid)
        length = (FAR_LENGTH_CHORDS if self.config.steady_wake == "infinite" else self.config.wake_length_chords) * c
        te = lat.rings[-1]
        return np.stack([te, te + length * e])

    def solve(
        self,
        grid: FloatArray,
        freestream: FloatArray,
        grid_velocity: FloatArray | None = None,
        gust: Gust | None = None,
        t: float = 0.0,
    ) -> AeroResult:
        """Steady loads of the surface ``grid`` (M+1, N+1, 3), m, in the stream ``freestream`` (3,), m/s.

        ``grid_velocity`` (M+1, N+1, 3), m/s, adds a steady motion (e.g. a roll rate); ``gust``
        a steady gust field evaluated at ``t``.
        """
        lat = VortexLattice.from_grid(grid)
        v_inf, _, _ = _freestream(freestream)
        core = self.config.core(lat.grid)
        wake = self.wake_grid(lat, v_inf)
        kin = _kinematic(lat, v_inf, grid_velocity, gust, t)
        gamma, v_ind = self._engine.solve(lat, wake, wake, np.zeros((0, lat.shape[1])), kin, core)
        res = self._engine.loads(lat, gamma, np.zeros_like(gamma), kin + v_ind, v_inf, t)
        d = trefftz_drag(lat.rings[-1], gamma[-1], v_inf, self.config.density, np.asarray(self.config.lift_axis), self._engine.mirror)
        return replace(res, CDi_trefftz=d / (res.dynamic_pressure * res.reference_area))


class UnsteadyVLM:
    """Unsteady vortex-lattice method with the paper's fixed wake (module doc), explicit state.

    Use::

        solver = UnsteadyVLM(UVLMConfig(density=1.225, wake_length_chords=20))
        state = solver.initialize(grid, freestream)          # steady start by default
        state, result = solver.step(state, grid, grid_velocity, dt, freestream, gust=g)
    """

    def __init__(self, config: UVLMConfig | None = None) -> None:
        self.config = config or UVLMConfig()
        self._engine = _Engine(self.config)
        self._steady = SteadyVLM(self.config)
        sk = self.config.step_kernel
        #: True: steps run the compiled kernels of :mod:`._step`; False: the numpy engine.
        self.compiled = sk == "compiled" or (sk == "auto" and self._engine.kernel == "numba")
        self._buffers: _step.StepBuffers | None = None
        # Work counters of the compiled step (_step.HAVE_INV ...), kept across lattice shapes.
        self._counters = np.zeros(5, dtype=np.int64)
        self._prm = np.zeros(7)
        self._vecs = np.zeros((8, 3))
        cfg = self.config
        self._vecs[_step.V_R0 : _step.V_R0 + 3] = cfg.mirror.matrix()
        self._vecs[_step.V_O] = cfg.mirror.point
        self._vecs[_step.V_REF] = cfg.moment_point
        self._vecs[_step.V_AXIS] = cfg.pitch_axis
        self._vecs[_step.V_UP] = cfg.lift_axis
        self._prm[_step.P_RHO] = cfg.density
        self._prm[_step.P_MIRROR] = 1.0 if cfg.mirror_root else 0.0

    @property
    def factorizations(self) -> int:
        """How many influence matrices were factorized (the compiled step: inverted) (a work counter)."""
        return self._engine.factorizations + int(self._counters[_step.FACTORIZATIONS])

    @property
    def refinement_sweeps(self) -> int:
        """Iterative-refinement sweeps of the compiled step's held inverse, in all (a work counter)."""
        return int(self._counters[_step.SWEEPS])

    @property
    def compiled_solves(self) -> int:
        """Solves taken by the compiled step (a work counter)."""
        return int(self._counters[_step.SOLVES])

    @property
    def wake_matrix_builds(self) -> int:
        """How many wake influence matrices were built for held geometries (a work counter)."""
        return self._engine.wake_matrix_builds

    def default_dt(self, grid: FloatArray, freestream: FloatArray) -> float:
        """The panel-matched step: mean chordwise panel length of the trailing row / |V_inf|, s."""
        lat = VortexLattice.from_grid(grid)
        _, u, _ = _freestream(freestream)
        return float(np.mean(lat.chord_lengths[-1])) / u

    def initialize(
        self,
        grid: FloatArray,
        freestream: FloatArray,
        dt: float | None = None,
        t: float = 0.0,
        steady: bool = True,
        grid_velocity: FloatArray | None = None,
    ) -> AeroState:
        """The state at time ``t``, before the first :meth:`step`.

        Args:
            grid: (M+1, N+1, 3) surface the wake is laid behind, m.
            freestream: (3,) V_inf, m/s.
            dt: time step the wake rows are sized for, s (row length |V_inf| dt); default
                :meth:`default_dt` (the best shed-vortex placement). A step with another
                |V_inf| dt resamples the wake first.
            t: initial time, s.
            steady: True starts from the steady solution (wake rows all carrying the trailing
                edge's circulation, dGamma/dt = 0); False from rest (all circulations zero: an
                impulsive start at the first step).
            grid_velocity: steady motion for the steady start, m/s.
        """
        g = check_grid(grid)
        v_inf, u, e = _freestream(freestream)
        if dt is None:
            dt = self.default_dt(g, v_inf)
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"`dt` must be positive, got {dt}")
        lat = VortexLattice.from_grid(g)
        c = self.config.chord(g)
        spacing = u * dt
        rows = max(1, int(math.ceil(self.config.wake_length_chords * c / spacing - 1e-9)))
        te = lat.rings[-1]
        offsets = spacing * np.arange(rows + 1)
        if self.config.far_wake == "horseshoe":
            offsets = np.append(offsets, offsets[-1] + FAR_LENGTH_CHORDS * c)
        wake = te[None] + offsets[:, None, None] * e[None, None, :]
        m, n = lat.shape
        k = wake.shape[0] - 1
        if steady:
            res = self._steady.solve(g, v_inf, grid_velocity)
            gamma = res.gamma
            gamma_wake = np.repeat(gamma[-1][None], k, axis=0)
            smooth = 2
        else:
            gamma = np.zeros((m, n))
            gamma_wake = np.zeros((k, n))
            smooth = 0
        logger.debug("fixed wake: %d rows of %.4g m (+ far row: %s)", rows, spacing, self.config.far_wake)
        return AeroState(
            t=float(t), step=0, dt=float(dt), freestream=v_inf.copy(), gamma=gamma, gamma_prev=gamma.copy(),
            smooth=smooth, wake_grid=wake, gamma_wake=gamma_wake,
        )

    def rest_loads(self, state: AeroState, grid: FloatArray) -> AeroResult:
        """The loads of a state started from rest (``initialize(..., steady=False)``) before its
        first step: all circulations and their rates are zero, so are the Eq. 55 loads (the result
        carries the lattice's panel points and zero pressure jumps, spanwise lift and coefficients).

        Raises:
            ValueError: the state holds circulation (it is not at rest).
        """
        if np.any(state.gamma != 0.0) or np.any(state.gamma_wake != 0.0):
            raise ValueError("the state holds circulation: it is not at rest")
        lat = VortexLattice.from_grid(check_grid(grid))
        zero = np.zeros(lat.shape)
        velocity = _kinematic(lat, state.freestream, None, None, state.t)
        return self._engine.loads(lat, zero, zero, velocity, state.freestream, state.t)

    def induced_velocity(self, state: AeroState, grid: FloatArray, points: FloatArray) -> FloatArray:
        """(P, 3) velocity, m/s, induced at ``points`` (P, 3) by the bound lattice on ``grid``
        with ``state.gamma`` and by the whole wake of ``state`` (every row, with the image
        wing when mirrored): for probes, visualization and checks of the boundary condition."""
        lat = VortexLattice.from_grid(check_grid(grid))
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        core = self.config.core(lat.grid)
        wake = state.wake_grid.copy()
        wake[0] = lat.rings[-1]
        mirror = self._engine.mirror
        kernel = self._engine.kernel
        v = grid_velocity_sum(pts, lat.rings, state.gamma, core, kernel, mirror)
        return v + grid_velocity_sum(pts, wake, state.gamma_wake, core, kernel, mirror)

    def resample_wake(self, state: AeroState, spacing: float, dt: float) -> AeroState:
        """The state with its fixed wake rebuilt for a new row length ``spacing`` = |V| dt (m).

        The wake keeps its origin (the trailing-edge line at initialize) and direction; the row
        circulations are interpolated linearly in the distance behind the edge (row centres),
        rows past the old extent take the far row's (or the last row's) circulation. Used when
        the tunnel speed or the step changes; dGamma/dt restarts at first order.
        """
        old = state.wake_grid
        horseshoe = self.config.far_wake == "horseshoe"
        k_old = old.shape[0] - 1 - (1 if horseshoe else 0)
        origin = old[0]
        e = (old[1] - old[0])[0]
        old_spacing = float(np.linalg.norm(e))
        e = e / old_spacing
        length = k_old * old_spacing
        rows = max(1, int(math.ceil(length / spacing - 1e-9)))
        offsets = spacing * np.arange(rows + 1)
        c = length / self.config.wake_length_chords
        if horseshoe:
            offsets = np.append(offsets, offsets[-1] + FAR_LENGTH_CHORDS * c)
        wake = origin[None] + offsets[:, None, None] * e[None, None, :]
        centres_old = old_spacing * (np.arange(k_old) + 0.5)
        centres_new = spacing * (np.arange(rows) + 0.5)
        g_old = state.gamma_wake
        tail = g_old[-1]
        gamma_new = np.empty((rows + (1 if horseshoe else 0), g_old.shape[1]))
        for j in range(g_old.shape[1]):
            gamma_new[:rows, j] = np.interp(centres_new, centres_old, g_old[:k_old, j], right=tail[j])
        if horseshoe:
            gamma_new[-1] = tail
        logger.info("fixed wake resampled: row length %.4g m -> %.4g m (%d rows)", old_spacing, spacing, rows)
        return replace(state, dt=float(dt), wake_grid=wake, gamma_wake=gamma_new, smooth=min(state.smooth, 1))

    def _coarse_wake(self, wake: FloatArray, gamma_wake: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The wake as the velocity evaluation sees it: merged rows when ``wake_merge_ratio`` > 0."""
        ratio = self.config.wake_merge_ratio
        if ratio <= 0.0:
            return wake, gamma_wake
        rows = gamma_wake.shape[0] - (1 if self.config.far_wake == "horseshoe" else 0)
        starts = list(merge_starts(rows, ratio))
        if self.config.far_wake == "horseshoe":
            starts.append(rows)  # the far row stays a group of its own
        idx = np.asarray(starts)
        counts = np.diff(np.append(idx, gamma_wake.shape[0]))
        coarse_gamma = np.add.reduceat(gamma_wake, idx, axis=0) / counts[:, None]
        return wake[np.append(idx, gamma_wake.shape[0])], coarse_gamma

    def step(
        self,
        state: AeroState,
        grid: FloatArray,
        grid_velocity: FloatArray | None = None,
        dt: float | None = None,
        freestream: FloatArray | None = None,
        gust: Gust | None = None,
        t: float | None = None,
    ) -> AeroStep:
        """Advance the wake by one step and solve at the new time.

        Args:
            state: the state at t_n.
            grid: (M+1, N+1, 3) surface at t_{n+1}, m (the same array again: geometry unchanged,
                the factorization and the wake influence are reused).
            grid_velocity: (M+1, N+1, 3) velocity of the surface points at t_{n+1}, m/s.
            dt: t_{n+1} - t_n, s; default ``state.dt``.
            freestream: (3,) V_inf, m/s; default ``state.freestream``. When |V_inf| dt differs
                from the wake's row length, the wake is first resampled (:meth:`resample_wake`).
            gust: gust field ``velocity(points, t)``.
            t: t_{n+1}, s; default ``state.t + dt``.

        Returns:
            (new state, loads at t_{n+1}).
        """
        if self.compiled:
            return self._step_compiled(state, grid, grid_velocity, dt, freestream, gust, t)
        dt = state.dt if dt is None else float(dt)
        v_inf = state.freestream if freestream is None else _freestream(freestream)[0]
        u = float(np.linalg.norm(v_inf))
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"`dt` must be positive, got {dt}")
        if not math.isclose(u * dt, float(np.linalg.norm(state.freestream)) * state.dt, rel_tol=1e-9):
            state = self.resample_wake(state, u * dt, dt)
        t_new = state.t + dt if t is None else float(t)
        g = check_grid(grid)
        lat = VortexLattice.from_grid(g)
        if lat.shape != state.gamma.shape:
            raise ValueError(f"grid has {lat.shape} panels, the state {state.gamma.shape}")
        core = self.config.core(g)
        # Convect: row k takes row k-1 (the far row the last regular one); the row just shed
        # takes the trailing-edge circulation of the previous step (Katz & Plotkin 13.12).
        gamma_wake = np.empty_like(state.gamma_wake)
        gamma_wake[1:] = state.gamma_wake[:-1]
        gamma_wake[0] = state.gamma[-1]
        wake = state.wake_grid.copy()
        wake[0] = lat.rings[-1]  # the first row stays attached to the moving trailing edge
        kin = _kinematic(lat, v_inf, grid_velocity, gust, t_new)
        wake_eval, gamma_eval = self._coarse_wake(wake, gamma_wake)
        gamma, v_ind = self._engine.solve(lat, None, wake_eval, gamma_eval, kin, core)
        if self.config.dgamma_order == 2 and state.smooth >= 2:
            dgdt = (3.0 * gamma - 4.0 * state.gamma + state.gamma_prev) / (2.0 * dt)
        else:
            dgdt = (gamma - state.gamma) / dt
        result = self._engine.loads(lat, gamma, dgdt, kin + v_ind, v_inf, t_new)
        new_state = replace(
            state, t=t_new, step=state.step + 1, freestream=v_inf.copy(), gamma=gamma, gamma_prev=state.gamma,
            smooth=min(2, state.smooth + 1), gamma_wake=gamma_wake,
        )
        return AeroStep(new_state, result)

    def _buffers_for(self, state: AeroState) -> _step.StepBuffers:
        m, n = state.gamma.shape
        k = state.gamma_wake.shape[0]
        buf = self._buffers
        if buf is not None and buf.shape[0] == m and buf.shape[1] == n and buf.shape[2] == k:
            return buf
        rows = k - (1 if self.config.far_wake == "horseshoe" else 0)
        ratio = self.config.wake_merge_ratio
        starts = list(merge_starts(rows, ratio)) if ratio > 0.0 else list(range(rows))
        if self.config.far_wake == "horseshoe":
            starts.append(rows)  # the far row stays a group of its own
        if buf is not None and (buf.shape[0], buf.shape[1]) != (m, n):
            self._counters[_step.HAVE_INV] = 0  # another lattice: the held inverse is not its own
        new = _step.StepBuffers(m, n, k, np.asarray(starts))
        if buf is not None and (buf.shape[0], buf.shape[1]) == (m, n):
            new.minv_t[:] = buf.minv_t  # same lattice, resampled wake: the inverse still holds
        self._buffers = new
        return new

    def _step_compiled(
        self,
        state: AeroState,
        grid: FloatArray,
        grid_velocity: FloatArray | None,
        dt: float | None,
        freestream: FloatArray | None,
        gust: Gust | None,
        t: float | None,
    ) -> AeroStep:
        """:meth:`step` in the kernels of :mod:`._step` (the arithmetic of the numpy engine), with
        the argument checks of :meth:`step` in as few Python operations as they allow."""
        dt = state.dt if dt is None else float(dt)
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"`dt` must be positive, got {dt}")
        if freestream is None and dt == state.dt:
            v_inf = state.freestream  # the wake's own row length: no resampling to check
        else:
            v_inf = state.freestream if freestream is None else _freestream(freestream)[0]
            u = float(np.linalg.norm(v_inf))
            if not math.isclose(u * dt, float(np.linalg.norm(state.freestream)) * state.dt, rel_tol=1e-9):
                state = self.resample_wake(state, u * dt, dt)
        t_new = state.t + dt if t is None else float(t)
        m, n = state.gamma.shape
        g = grid
        if not (type(g) is np.ndarray and g.dtype == np.float64 and g.ndim == 3 and g.flags.c_contiguous):
            g = np.ascontiguousarray(check_grid(grid))
        if g.shape != (m + 1, n + 1, 3):
            g = check_grid(g)
            raise ValueError(f"grid has {(g.shape[0] - 1, g.shape[1] - 1)} panels, the state {state.gamma.shape}")
        buf = self._buffers_for(state)
        cfg = self.config
        moving = grid_velocity is not None
        if moving:
            gv = np.ascontiguousarray(grid_velocity, dtype=np.float64)
            if gv.shape != g.shape:
                raise ValueError(f"`grid_velocity` must have shape {g.shape}, got {gv.shape}")
        else:
            gv = buf.zeros_grid
        mean = _step.geometry_kernel(g, gv, moving, v_inf, buf.rings, buf.colloc, buf.normals, buf.areas, buf.kin)
        if mean < 0.0:
            if mean == -2.0:
                check_grid(g)  # raises its message
            raise ValueError("degenerate panel: zero-length edge or zero area")
        if gust is not None:
            w = np.asarray(gust(buf.colloc.reshape(-1, 3).copy(), t_new), dtype=np.float64)
            if w.shape != (m * n, 3):
                raise ValueError(f"the gust returned shape {w.shape}, expected ({m * n}, 3)")
            buf.kin += w.reshape(m, n, 3)
        chord = cfg.reference_chord or mean
        prm = self._prm
        prm[_step.P_CORE] = cfg.core_radius * chord
        prm[_step.P_DT] = dt
        prm[_step.P_SECOND] = 1.0 if (cfg.dgamma_order == 2 and state.smooth >= 2) else 0.0
        prm[_step.P_AREA] = cfg.reference_area or 0.0
        prm[_step.P_CHORD] = chord
        self._vecs[_step.V_INF] = v_inf
        flat = _step.solve_kernel(
            g, buf.rings, buf.colloc, buf.normals, buf.areas, buf.kin, state.gamma, state.gamma_prev,
            state.gamma_wake, state.wake_grid, buf.starts, prm, self._vecs, buf.infl, buf.img, buf.aic_t,
            buf.minv_t, self._counters, buf.verts, buf.bia, buf.bib, buf.wverts, buf.wia, buf.wib, buf.ws, buf.dist,
            buf.work,
        )
        gamma, dgdt, gamma_wake, velocity, forces, pts, couples, delta_p, total, moment, sc, spanwise = (
            buf.unpack(flat)
        )
        lift, drag, cl, cdi, cm, q, area, ref_chord = sc[:8].tolist()
        result = AeroResult(
            t=t_new, gamma=gamma, dgamma_dt=dgdt, delta_p=delta_p, panel_forces=forces, panel_points=pts,
            panel_moments=couples, force=total, moment=moment, lift=lift, drag=drag, CL=cl, CDi=cdi, CM=cm,
            spanwise_cl=spanwise, dynamic_pressure=q, reference_area=area, reference_chord=ref_chord,
            collocation_velocity=velocity,
        )
        new_state = AeroState(
            t=t_new, step=state.step + 1, dt=state.dt, freestream=v_inf.copy(), gamma=gamma,
            gamma_prev=state.gamma, smooth=min(2, state.smooth + 1), wake_grid=state.wake_grid,
            gamma_wake=gamma_wake,
        )
        return AeroStep(new_state, result)
