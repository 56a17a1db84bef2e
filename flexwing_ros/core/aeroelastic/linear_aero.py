"""Linear unsteady aerodynamics in the frequency (Laplace) domain for flutter analysis.

Two providers of generalized aerodynamic forces (GAF) ``Q(p)`` over a set of structural modes,
such that the generalized aerodynamic force is ``f = q_inf Q(p) eta`` with the dynamic pressure
``q_inf = rho V^2 / 2`` and the reduced Laplace variable ``p = s b / V`` (``b`` the reference
semi-chord, ``s`` the Laplace variable, so ``p = i k`` for harmonic motion at reduced frequency
``k = omega b / V``):

* :class:`FrequencyVortexLattice` -- a vortex-ring lattice (Katz & Plotkin, *Low-Speed
  Aerodynamics*, 2nd ed., section 13.12) in the frequency domain: bound ring strengths are harmonic,
  the wake is a frozen flat sheet of rings leaving the trailing edge along the free stream whose
  strengths are the trailing-edge strengths convected at the free-stream speed,
  ``Gamma_w(x) = Gamma_TE exp(-s (x - x_TE) / V)``. This is the linearization, about a frozen
  wake, of the UVLM the paper uses (its section 2.2), evaluated directly at any ``p``; each wake
  panel's vortex line sits at its quarter point and carries the vorticity shed into that panel
  (the frequency-domain image of the discrete-time UVLM, whose wake rings are one step long).
* :class:`StripTheory` -- Theodorsen's two-dimensional thin-airfoil theory applied strip by strip
  (Theodorsen, NACA Report 496, 1935; as in Bisplinghoff, Ashley & Halfman, *Aeroelasticity*,
  section 5-6): the reference for the two-dimensional limit and for benchmarks computed with strip
  theory (Goland 1945; Patil, Hodges & Cesnik 2001).

Frames: everything is in the wing frame B (X span, Y chord downstream, Z up); the free stream is
along ``freestream`` (default +Y). The lattice is built from spanwise stations of the elastic axis
with rigid cross-sections (the mapping of :mod:`.mapping`, the paper's Eq. (56)).

Linearization (see docs/linear_flutter.md): the perturbation circulation is driven by the normal
wash of the modal motion, ``-V n'.e_V + s r'.n`` at the collocation points; forces are the
Kutta-Joukowski forces of the perturbation circulation on the bound spanwise segments in the free
stream, ``rho Gamma' V x l``, plus the unsteady pressure ``rho s Gamma' A n`` of each ring. Terms
that multiply the steady circulation Gamma0 are zero about an unloaded wing. About a loaded
equilibrium, by default, the steady loads enter only through the structural tangent stiffness as
follower loads (they turn with the sections; see :mod:`.linear`). With ``steady_terms=True`` the
lattice carries them instead, in full: the change of the steady rings' normal wash ``-(dA/d eta)
Gamma0`` when the rings, collocation points, normals and wake move with the mode, and on the bound
segments ``rho dGamma0 (V e_V x l' - s r' x l)`` (the segment's turning/stretch and its motion
velocity). A Kutta-Joukowski force in the free stream does not turn with its section, so the
structure must then hold the steady aerodynamic loads as dead loads, not follower loads, or their
turning is counted twice (:func:`flexwing_ros.analysis.linear_flutter.dead_loads`).

``force_law="eq55"`` (with ``steady_terms``) replaces that force law by the time-domain UVLM's
(:mod:`flexwing_ros.core.aero.solver`, the paper's Eq. 55): ``rho dGamma (V x l)`` on the bound
spanwise and chordwise segments, V the kinematic velocity plus the velocity induced by the wake, the
bound chordwise segments and the trailing-edge segment at the collocation points. Its steady loads
are the core's :class:`~flexwing_ros.core.aero.SteadyVLM` loads on the same rings; its perturbation
adds the perturbation circulation's forces in the steady velocity field, the steady circulation's
forces in the perturbation of the induced velocity (from Gamma', with the wake's convection delay)
and in the motion velocity, and the change of the steady forces when the geometry moves.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.special
from numpy.typing import NDArray

from flexwing_ros.core.aero.biot_savart import segment_influence
from flexwing_ros.core.aero.lattice import Mirror, VortexLattice, grid_influence

from .mapping import ChordwiseLayout, surface_grid

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

log = logging.getLogger(__name__)


# ------------------------------------------------------------------------------------------------
# Kernels: the Biot-Savart kernels and ring grids of :mod:`flexwing_ros.core.aero`

#: Bound on the (points x segments x 3) temporaries of one influence block, in elements.
_CHUNK_ELEMENTS = 2_000_000


def grid_ring_normalwash(
    points: FloatArray, normals: FloatArray, rows: FloatArray, core: float, mirror: Mirror | None = None
) -> FloatArray:
    """Normal velocity at ``points`` of the unit rings of a ring grid ``rows`` (R+1, K, 3).

    The rings and their segments are those of :func:`flexwing_ros.core.aero.lattice.grid_influence`
    (each segment computed once, the lattice's circulation order), evaluated in blocks of points.

    Args:
        points, normals: (P, 3) collocation points and unit normals. rows: (R+1, K, 3) ring grid, m.
        core: vortex core radius, m. mirror: the image plane, or None.

    Returns:
        (P, R, K-1) normal velocity per unit ring circulation, 1/m.
    """
    n_seg = rows.shape[0] * (rows.shape[1] - 1) + (rows.shape[0] - 1) * rows.shape[1]
    out = np.empty((points.shape[0], rows.shape[0] - 1, rows.shape[1] - 1))
    step = max(1, _CHUNK_ELEMENTS // (3 * n_seg))
    for lo in range(0, points.shape[0], step):
        v = grid_influence(points[lo : lo + step], rows, core, "auto", mirror)
        out[lo : lo + step] = np.einsum("prnk,pk->prn", v, normals[lo : lo + step])
    return out


def theodorsen(k: FloatArray) -> ComplexArray:
    """Theodorsen's function C(k) = H1(k) / (H1(k) + i H0(k)) (Hankel functions of the 2nd kind).

    Args:
        k: reduced frequencies omega b / V (> 0), any shape.

    Returns:
        C(k), complex, same shape. C(0+) = 1.
    """
    k = np.asarray(k, float)
    if np.any(k <= 0):
        raise ValueError("`k` must be > 0 for Theodorsen's function (C(0) = 1 is the limit)")
    h1 = scipy.special.hankel2(1, k)
    h0 = scipy.special.hankel2(0, k)
    return h1 / (h1 + 1j * h0)


# ------------------------------------------------------------------------------------------------
# Modal kinematics on the spanwise stations


@dataclass(frozen=True)
class StationModes:
    """Reference geometry and modal motion of the spanwise aerodynamic stations.

    Attributes:
        positions: (K, 3) elastic-axis points of the stations in B, m (root first).
        rotations: (K, 3, 3) C_BG of the stations (G2 is the chord line, downstream).
        displacements: (m, K, 3) station displacement per unit modal amplitude, in B, m.
        rotation_vectors: (m, K, 3) small rotation per unit modal amplitude, in B, rad.
    """

    positions: FloatArray
    rotations: FloatArray
    displacements: FloatArray
    rotation_vectors: FloatArray

    @property
    def n_modes(self) -> int:
        return int(self.displacements.shape[0])

    def __post_init__(self) -> None:
        k = self.positions.shape[0]
        if self.positions.shape != (k, 3) or self.rotations.shape != (k, 3, 3) or k < 2:
            raise ValueError("`positions` must be (K, 3) and `rotations` (K, 3, 3) with K >= 2")
        m = self.displacements.shape[0]
        if self.displacements.shape != (m, k, 3) or self.rotation_vectors.shape != (m, k, 3):
            raise ValueError("modal `displacements` and `rotation_vectors` must be (m, K, 3)")


def _grid_modes(stations: StationModes, layout: ChordwiseLayout) -> tuple[FloatArray, FloatArray]:
    """Reference lattice grid (M+1, K, 3) and modal grid displacements (m, M+1, K, 3).

    The linearization of Eq. (56): ``dP = du + theta x (C (0, xi, 0))``.
    """
    grid, _ = surface_grid(stations.positions, stations.rotations, layout)
    arm = grid - stations.positions[None, :, :]  # (M+1, K, 3)
    th = stations.rotation_vectors[:, None, :, :]
    d = stations.displacements[:, None, :, :] + np.cross(np.broadcast_to(th, (th.shape[0],) + arm.shape), arm[None])
    return grid, d


# ------------------------------------------------------------------------------------------------
# The frequency-domain vortex lattice


#: Force laws of :class:`FrequencyVortexLattice` (its ``force_law``).
FORCE_LAWS = ("free_stream", "eq55")


@dataclass(frozen=True)
class LatticeSettings:
    """Discretization of the frequency-domain vortex lattice.

    Attributes:
        chordwise_panels: M, rings along the chord.
        wake_length_chords: length of the frozen wake, chords.
        wake_panels_per_chord: wake rings per chord in the far wake (sets the phase resolution
            of the convected wake there: the phase step is ``2 k / wake_panels_per_chord`` per ring).
        wake_growth: growth ratio of the wake ring lengths, from one bound panel length at the
            trailing edge to the far-wake length.
        mirror_root: add the image wing about the plane through the root normal to the span (a
            symmetric full wing, or a half model on a wall).
        cutoff: vortex core radius as a fraction of the chord (the Biot-Savart cut-off of
            :mod:`flexwing_ros.core.aero.biot_savart`; no collocation point comes near it).
        wake_delay: convection delay of each wake ring's strength. "step" (default): the delay of
            the ring's downstream edge, the exact image of the discrete-time UVLM with rings one
            time step long at dt = panel / V (which lags the continuous wake by half a ring, a
            phase of k / M in the first rings: its first-order error in dt). "centroid": the delay
            of the ring's middle, the continuous-time limit (dt -> 0) of that UVLM (each vortex line
            then carries the vorticity shed around it, a midpoint rule). Q(0) is the same.
    """

    chordwise_panels: int = 8
    wake_length_chords: float = 20.0
    wake_panels_per_chord: int = 4
    wake_growth: float = 1.1
    mirror_root: bool = True
    cutoff: float = 1e-6
    wake_delay: str = "step"

    def __post_init__(self) -> None:
        if self.wake_delay not in ("step", "centroid"):
            raise ValueError(f"`wake_delay` must be 'step' or 'centroid', got {self.wake_delay!r}")
        if self.chordwise_panels < 1 or self.wake_length_chords <= 0:
            raise ValueError("need chordwise_panels >= 1 and wake_length_chords > 0")
        if self.wake_panels_per_chord < 1 or self.wake_growth < 1.0:
            raise ValueError("need wake_panels_per_chord >= 1 and wake_growth >= 1")


class FrequencyVortexLattice:
    """Generalized aerodynamic forces Q(p) of a vortex-ring lattice with a frozen convected wake.

    Built once per geometry (the influence matrices are real and independent of p); each
    :meth:`gaf` call assembles the wake influence for its p and solves one complex dense system.

    Args:
        stations: reference geometry and modal motion of the spanwise stations (root first).
        chord: m (uniform). elastic_axis: chord fraction of the stations from the leading edge.
        settings: discretization. freestream: (3,) direction of the free stream in B (default +Y).
        steady_terms: add the perturbation terms that multiply the steady circulation of the
            reference geometry (module doc); False (default) leaves them out, as before. With
            them, the structural side must hold the steady aerodynamic loads as dead loads.
        force_law: "free_stream" (default): Kutta-Joukowski on the bound spanwise segments in the
            free stream, ``rho dGamma V e_V x l``. "eq55" (needs ``steady_terms``): the time-domain
            UVLM's force law (core/aero/solver.py, the paper's Eq. 55), ``rho dGamma (V x l)`` on the
            spanwise (leading) segments with V at the panel's collocation point and on the chordwise
            segments with V averaged over the adjacent panels, V the kinematic velocity plus the
            velocity induced by the wake, the bound chordwise segments and the trailing-edge
            segment; linearized in full (:meth:`_eq55_perturbation`).

    Attributes (after construction):
        semi_chord: b = chord / 2, m (the reference length of p and k).
    """

    def __init__(
        self,
        stations: StationModes,
        chord: float,
        elastic_axis: float,
        settings: LatticeSettings = LatticeSettings(),
        freestream: FloatArray | None = None,
        steady_terms: bool = False,
        force_law: str = "free_stream",
    ) -> None:
        if chord <= 0:
            raise ValueError("`chord` must be > 0")
        if force_law not in FORCE_LAWS:
            raise ValueError(f"`force_law` must be one of {FORCE_LAWS}, got {force_law!r}")
        if force_law == "eq55" and not steady_terms:
            # The induced velocities and chordwise segments change what the steady loads are; their
            # perturbation is only consistent with the structure holding those loads as dead loads.
            raise ValueError("force_law='eq55' needs steady_terms=True")
        self.settings = settings
        self.chord = float(chord)
        self.semi_chord = 0.5 * self.chord
        e_v = np.array([0.0, 1.0, 0.0]) if freestream is None else np.asarray(freestream, float)
        self.e_v = e_v / np.linalg.norm(e_v)
        M = settings.chordwise_panels
        layout = ChordwiseLayout.uniform(chord, elastic_axis, M)
        P, dP = _grid_modes(stations, layout)  # (M+1, K, 3), (m, M+1, K, 3)
        K = P.shape[1]
        S = K - 1
        self.n_chord, self.n_span = M, S
        self.n_modes = stations.n_modes

        # The bound lattice of the reference geometry (core/aero): rings with their leading
        # segments on the panels' quarter-chord lines, the last ring ending a quarter panel behind
        # the trailing edge, collocation points at three-quarter chord mid-span, normals from the
        # diagonals (Katz & Plotkin 13.12). A positive ring strength on a wing in a +Y stream gives
        # lift along +Z (Kutta-Joukowski on the leading segment).
        self.lattice = VortexLattice.from_grid(P)
        R = self.lattice.rings
        self.collocation = self.lattice.collocation.reshape(-1, 3)
        self.normals = self.lattice.normals.reshape(-1, 3)
        self.areas = self.lattice.areas.reshape(-1)
        normals = self.lattice.normals
        nnorm = 2.0 * self.lattice.areas[..., None]  # |d_b x d_a|, twice the quad's area
        d_a = P[1:, 1:] - P[:M, :-1]
        d_b = P[:M, 1:] - P[1:, :-1]
        w_lo, w_hi = 0.25, 0.75  # bilinear weights of the leading/trailing panel edges at 3/4 chord

        # Modal normal perturbation and collocation displacement (linearized geometry).
        dd_a = dP[:, 1:, 1:] - dP[:, :M, :-1]
        dd_b = dP[:, :M, 1:] - dP[:, 1:, :-1]
        dnvec = np.cross(dd_b, d_a[None]) + np.cross(d_b[None], dd_a)
        dn = dnvec / nnorm[None] - normals[None] * np.einsum("mijk,ijk->mij", dnvec, normals)[..., None] / nnorm[None]
        self._dn = dn.reshape(self.n_modes, -1, 3)
        dcol = 0.5 * ((w_lo * dP[:, :M] + w_hi * dP[:, 1:])[:, :, :-1] + (w_lo * dP[:, :M] + w_hi * dP[:, 1:])[:, :, 1:])
        self._dcol = dcol.reshape(self.n_modes, -1, 3)

        def panel_point(f: float) -> FloatArray:
            """Modal displacement of the point at chord fraction f of each panel, mid-span."""
            d = (1.0 - f) * dP[:, :M] + f * dP[:, 1:]
            return (0.5 * (d[:, :, :-1] + d[:, :, 1:])).reshape(self.n_modes, -1, 3)

        # Where the unsteady pressure acts, as in the time-domain UVLM (core/aero/solver.py): over a
        # panel's first quarter the potential jump is the ring ahead's strength, over the other
        # three quarters its own, so those forces act at 1/8 and 5/8 of the panel's chord.
        self._d18, self._d58 = panel_point(0.125), panel_point(0.625)

        # Bound spanwise segments (the leading segment of each ring, carrying Gamma_ij - Gamma_i-1,j)
        # with their midpoints' modal displacements (at the panels' quarter chord).
        self._seg_l = self.bound_segments.reshape(-1, 3)
        q_lo, q_hi = 0.75, 0.25
        dseg = 0.5 * ((q_lo * dP[:, :M] + q_hi * dP[:, 1:])[:, :, :-1] + (q_lo * dP[:, :M] + q_hi * dP[:, 1:])[:, :, 1:])
        self._dseg = dseg.reshape(self.n_modes, -1, 3)

        # Influence of the bound rings.
        cut = self.core = settings.cutoff * self.chord
        mirror = None
        if settings.mirror_root:
            # The image wing about the plane through the root normal to the root span direction.
            mirror = Mirror(normal=tuple(stations.rotations[0][:, 0]), point=tuple(stations.positions[0]))
        A = grid_ring_normalwash(self.collocation, self.normals, R, cut, mirror).reshape(M * S, M * S)
        # Frozen flat wake: rows of rings from the last ring's trailing line along the stream. The
        # first ring is one bound panel long; lengths grow by `wake_growth` up to the far-wake
        # length chord / wake_panels_per_chord (the phase step there is 2 k / that number).
        dx0 = self.chord / M
        dx_far = self.chord / settings.wake_panels_per_chord
        lengths: list[float] = []
        total = 0.0
        while total < settings.wake_length_chords * self.chord:
            dx = min(dx0 * settings.wake_growth ** len(lengths), max(dx_far, dx0))
            lengths.append(dx)
            total += dx
        dxs = np.array(lengths)
        nw = dxs.size
        # Wake panels [e_r, e_r+1] are measured from the trailing edge; as on the wing, each
        # panel's vortex line sits at its quarter point (the first one on the last bound ring's
        # trailing line, since the first wake panel is one bound panel long) and carries the
        # vorticity shed into that panel. So ring r (between lines r and r+1) has the strength
        # the trailing edge had when the fluid now at e_r+1 left it: Gamma_TE exp(-p e_r+1 / b)
        # (the frequency-domain image of the discrete-time UVLM with rings one time step long).
        edges = np.concatenate([[0.0], np.cumsum(dxs)])
        quarter = edges + 0.25 * np.concatenate([dxs, dxs[-1:]]) - 0.25 * dx0
        W0 = R[M]  # (K, 3)
        rows = W0[None, :, :] + quarter[:, None, None] * self.e_v[None, None, :]
        B = grid_ring_normalwash(self.collocation, self.normals, rows, cut, mirror)  # (P, nw, S)
        self._A = A
        self._B = np.ascontiguousarray(B.transpose(1, 0, 2))  # (nw, P, S)
        # Convection delay of each wake ring, in units of b / V (so its phase is exp(-p tau)): of
        # its downstream edge (the discrete-time UVLM at dt = panel / V) or of its middle (dt -> 0).
        delay = edges[1:] if settings.wake_delay == "step" else 0.5 * (edges[:-1] + edges[1:])
        self._tau = delay / self.semi_chord
        self._te = np.arange(S) + (M - 1) * S  # bound index of each trailing-edge ring
        self.n_wake = nw
        self._quarter, self._mirror = quarter, mirror
        self.steady_terms = bool(steady_terms)
        self.force_law = force_law
        if self.steady_terms:
            self._steady_perturbation(P, dP, quarter, mirror)
        if force_law == "eq55":
            self._eq55_perturbation(P, dP, rows)
        log.debug("frequency VLM: %d x %d bound rings, %d wake rows, %d modes", M, S, nw, self.n_modes)

    def _steady_normalwash(self, grid: FloatArray, gamma: FloatArray, quarter: FloatArray, mirror: Mirror | None) -> FloatArray:
        """(P,) normal wash at the collocation points of ``grid`` of the steady rings ``gamma`` (P,)
        on the lattice of ``grid`` and its frozen wake (every wake ring at its strip's trailing-edge
        strength, the wake rows laid behind that grid's trailing line)."""
        lat = VortexLattice.from_grid(grid)
        col, nrm = lat.collocation.reshape(-1, 3), lat.normals.reshape(-1, 3)
        A = grid_ring_normalwash(col, nrm, lat.rings, self.core, mirror).reshape(col.shape[0], -1)
        rows = lat.rings[self.n_chord][None, :, :] + quarter[:, None, None] * self.e_v[None, None, :]
        Bsum = grid_ring_normalwash(col, nrm, rows, self.core, mirror).sum(axis=1)  # (P, S)
        return A @ gamma + Bsum @ gamma[self._te]

    def _steady_perturbation(
        self, P: FloatArray, dP: FloatArray, quarter: FloatArray, mirror: Mirror | None
    ) -> None:
        """Precompute the perturbation terms that multiply the steady circulation (``steady_terms``).

        Boundary condition: ``-(d/d eta_j)(A Gamma0)`` at V = 1, the change of the steady rings'
        normal wash at the collocation points when the bound rings, the collocation points, the
        normals and the wake move with mode j, by central differences of the assembly. The frozen
        wake rows move rigidly with their strip's trailing-edge point (the wake leaves the trailing
        edge): exact in the steady limit, where a rebuilt lattice lays its wake behind the displaced
        trailing edge; for p != 0 it neglects the convection delay of the wake's displacement
        (a sheet of trailing legs whose far part is ~1/r^2 weak at the wing).
        Step: h max|dP_j| = 1e-4 chord. The assembly is smooth on the scale of the smallest
        collocation-to-segment distance, a quarter panel (c / 4M), so the truncation error is
        ~(h max|dP| 4M / c)^2 = (1.6e-3)^2 ~ 3e-6 of the term at M = 4 and the round-off
        ~1e-16 / 1.6e-3 ~ 1e-13.
        """
        M, S = self.n_chord, self.n_span
        g0 = self.steady_circulation()
        self._g0 = g0
        dw = np.empty((self.n_modes, M * S))
        for j in range(self.n_modes):
            amp = float(np.max(np.abs(dP[j])))
            if amp == 0.0:
                dw[j] = 0.0
                continue
            h = 1e-4 * self.chord / amp
            wp = self._steady_normalwash(P + h * dP[j], g0, quarter, mirror)
            wm = self._steady_normalwash(P - h * dP[j], g0, quarter, mirror)
            dw[j] = (wp - wm) / (2.0 * h)
        self._rhs_steady = -dw  # (m, P)
        # Kutta-Joukowski on the bound segments, rho dGamma0 (V e_V - s r') x l: its change along
        # the mode at fixed ring strengths is rho dGamma0 (V e_V x l' - s r'_seg x l), in full. The
        # steady force does not turn with its section (it stays normal to the free stream), so the
        # structure must then hold the steady aerodynamic loads as dead loads (no follower
        # rotation), or that rotation is counted twice (see analysis/linear_flutter.py).
        dG0 = g0.reshape(M, S).copy()
        dG0[1:] -= g0.reshape(M, S)[:-1]
        self._dG0 = dG0.reshape(-1)
        dR = np.empty_like(dP)  # modal displacement of the ring vertices (linear in the grid)
        dR[:, :-1] = 0.75 * dP[:, :-1] + 0.25 * dP[:, 1:]
        dR[:, -1] = 1.25 * dP[:, -1] - 0.25 * dP[:, -2]
        dl = (dR[:, :-1, :-1] - dR[:, :-1, 1:]).reshape(self.n_modes, -1, 3)
        l0 = self._seg_l
        self._seg_stretch = np.cross(self.e_v[None, None], dl)  # (m, P, 3): e_V x l'
        self._seg_motion = np.cross(self._dseg, l0[None])  # (m, P, 3): r'_seg x l

    # --------------------------------------------------------------------------------------------
    # The time-domain force law (force_law="eq55")

    def _trailing_influence(self, points: FloatArray, rings: FloatArray) -> FloatArray:
        """(P, 3, n_bound) velocity at ``points`` per unit bound ring strength of the ring's
        trailing vortex system on the lattice: its chordwise segments and, for a trailing-edge
        ring, its trailing (spanwise) segment, as the time-domain solver's induced velocity counts
        them (the bound spanwise segments other than the trailing edge's are left out)."""
        M, S = self.n_chord, self.n_span
        a = np.concatenate([rings[:-1].reshape(-1, 3), rings[M, 1:]])  # chordwise (i, j): r[i, j] -> r[i+1, j]
        b = np.concatenate([rings[1:].reshape(-1, 3), rings[M, :-1]])  # trailing edge j: r[M, j+1] -> r[M, j]
        seg = segment_influence(points, a, b, self.core, "auto")
        if self._mirror is not None:
            image = segment_influence(self._mirror.reflect_points(points), a, b, self.core, "auto")
            seg = seg + image @ self._mirror.matrix()
        n = points.shape[0]
        ch = seg[:, : M * (S + 1)].reshape(n, M, S + 1, 3)
        ring = ch[:, :, :-1] - ch[:, :, 1:]  # chordwise (i, j) carries gamma_ij - gamma_i,j-1
        ring[:, M - 1] -= seg[:, M * (S + 1) :]  # the trailing-edge segment carries -gamma_M-1,j
        return np.ascontiguousarray(ring.reshape(n, M * S, 3).transpose(0, 2, 1))

    def _kj(self, gamma: ComplexArray, v: ComplexArray, l_lead: FloatArray, l_chord: FloatArray
            ) -> tuple[ComplexArray, ComplexArray]:
        """Kutta-Joukowski forces per unit density of the time-domain force law, ``dGamma (V x l)``.

        Args:
            gamma: (..., P) ring strengths. v: (..., P, 3) velocity at the collocation points.
            l_lead: (P, 3) the leading (spanwise) segments. l_chord: (M, S+1, 3) the chordwise
                segments, from r[i, j] to r[i+1, j].

        Returns:
            (..., P, 3) leading-segment forces (V at the panel's collocation point) and
            (..., M, S+1, 3) chordwise-segment forces (V averaged over the two adjacent panels, the
            one panel at the root and tip; the root segment carries nothing with the image wing).
        """
        M, S = self.n_chord, self.n_span
        g = gamma.reshape(gamma.shape[:-1] + (M, S))
        dG = g.copy()
        dG[..., 1:, :] -= g[..., :-1, :]
        vv = v.reshape(v.shape[:-2] + (M, S, 3))
        f_lead = dG[..., None] * np.cross(vv, l_lead.reshape(M, S, 3))
        dch = np.zeros(g.shape[:-1] + (S + 1,), dtype=np.result_type(g, v))
        dch[..., :-1] += g
        dch[..., 1:] -= g
        if self._mirror is not None:
            dch[..., 0] = 0.0  # the root segment and its image cancel
        vc = np.empty(vv.shape[:-2] + (S + 1, 3), dtype=np.result_type(g, v))
        vc[..., 1:-1, :] = 0.5 * (vv[..., 1:, :] + vv[..., :-1, :])
        vc[..., 0, :] = vv[..., 0, :]
        vc[..., -1, :] = vv[..., -1, :]
        f_chord = dch[..., None] * np.cross(vc, l_chord)
        return f_lead.reshape(f_lead.shape[:-3] + (M * S, 3)), f_chord

    def _eq55_steady_unit(self, grid: FloatArray, gamma: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Steady time-domain-law forces per unit density at V = 1 of the rings ``gamma`` (P,) on
        the lattice of ``grid`` and its frozen wake (every wake ring at its strip's trailing-edge
        strength, laid behind that grid's trailing line): leading (P, 3), chordwise (M, S+1, 3)
        segment forces, and the velocity (P, 3) at the collocation points."""
        M = self.n_chord
        lat = VortexLattice.from_grid(grid)
        r = lat.rings
        col = lat.collocation.reshape(-1, 3)
        rows = r[M][None, :, :] + self._quarter[:, None, None] * self.e_v[None, None, :]
        wsum = grid_influence(col, rows, self.core, "auto", self._mirror).sum(axis=1)  # (P, S, 3)
        v = (self.e_v[None] + np.einsum("pkq,q->pk", self._trailing_influence(col, r), gamma)
             + np.einsum("psk,s->pk", wsum, gamma[self._te]))
        f_lead, f_chord = self._kj(gamma, v, (r[:-1, :-1] - r[:-1, 1:]).reshape(-1, 3), r[1:] - r[:-1])
        return f_lead, f_chord, v

    def eq55_steady_forces(self, speed: float, density: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Steady forces of the time-domain force law on the reference geometry (any ``force_law``).

        The steady ring strengths of :meth:`steady_circulation` at ``speed``; ``rho dGamma (V x l)``
        with V the free stream plus the velocity induced by the frozen wake, the bound chordwise
        segments and the trailing-edge segment (the time-domain solver's ``loads``).

        Returns:
            leading-segment forces (M, S, 3), N, at the segments' midpoints (M, S, 3), m, and
            chordwise-segment forces (M, S+1, 3), N, at their midpoints (M, S+1, 3), m; frame B.
        """
        M, S = self.n_chord, self.n_span
        f_lead, f_chord, _ = self._eq55_steady_unit(self.lattice.grid, self.steady_circulation())
        r = self.lattice.rings
        scale = density * speed**2
        return scale * f_lead.reshape(M, S, 3), self.lattice.quarter_chord, scale * f_chord, 0.5 * (r[1:] + r[:-1])

    def _eq55_perturbation(self, P: FloatArray, dP: FloatArray, rows: FloatArray) -> None:
        """Precompute the linearization of the time-domain force law (``force_law="eq55"``).

        The perturbation of ``rho dGamma (V x l)`` on the leading and chordwise segments is
        ``rho [dGamma' (V0 x l0) + dGamma0 (V' x l0)] + (geometry at fixed Gamma0)``: V0 the steady
        velocity at the collocation points (free stream plus the induced velocity of the steady
        trailing system); V' the induced velocity of the perturbation circulation (bound chordwise
        and trailing-edge segments, and the wake rings at their convected strengths
        ``Gamma'_TE exp(-p tau)``) minus the motion velocity ``s r'_c`` at the collocation points;
        the geometry part the change of the steady forces at fixed Gamma0 when the rings,
        collocation points and wake move with the mode (the segments turn and stretch, the induced
        velocity changes), by central differences of :meth:`_eq55_steady_unit` with the step of
        :meth:`_steady_perturbation` (the same Biot-Savart assembly at the same collocation points,
        smooth on the same quarter-panel scale: truncation ~3e-6 of the term, round-off ~1e-13).
        The wake rows move rigidly with the trailing edge, as in the normal wash.
        """
        M, S = self.n_chord, self.n_span
        g0 = self._g0
        r = self.lattice.rings
        col = self.collocation
        self._vtrail = self._trailing_influence(col, r)  # (P, 3, P)
        vw = grid_influence(col, rows, self.core, "auto", self._mirror)  # (P, nw, S, 3)
        self._vwake = np.ascontiguousarray(vw.transpose(1, 0, 3, 2))  # (nw, P, 3, S)
        self._v0 = self._eq55_steady_unit(P, g0)[2]  # (P, 3) the steady velocity at the collocation points
        self._l_lead = self._seg_l
        self._l_chord = r[1:] - r[:-1]
        geo_lead = np.empty((self.n_modes, M * S, 3))
        geo_chord = np.empty((self.n_modes, M, S + 1, 3))
        for j in range(self.n_modes):
            amp = float(np.max(np.abs(dP[j])))
            if amp == 0.0:
                geo_lead[j], geo_chord[j] = 0.0, 0.0
                continue
            h = 1e-4 * self.chord / amp
            lp, cp, _ = self._eq55_steady_unit(P + h * dP[j], g0)
            lm, cm, _ = self._eq55_steady_unit(P - h * dP[j], g0)
            geo_lead[j], geo_chord[j] = (lp - lm) / (2.0 * h), (cp - cm) / (2.0 * h)
        self._geo_lead, self._geo_chord = geo_lead, geo_chord
        # Modal displacement of the chordwise segments' midpoints (on the station lines), where
        # their forces do work.
        dR = np.empty_like(dP)
        dR[:, :-1] = 0.75 * dP[:, :-1] + 0.25 * dP[:, 1:]
        dR[:, -1] = 1.25 * dP[:, -1] - 0.25 * dP[:, -2]
        self._dchord = (0.5 * (dR[:, :-1] + dR[:, 1:])).reshape(self.n_modes, -1, 3)  # (m, M (S+1), 3)

    def _eq55_forces(self, G: ComplexArray, p: complex) -> tuple[ComplexArray, ComplexArray]:
        """Perturbation forces of the time-domain law at q_inf = 1 (rho = 2, V = 1) of the modal
        circulations G (m, P): leading (m, P, 3) and chordwise (m, M (S+1), 3) segment forces."""
        rho = 2.0
        s_b = complex(p) / self.semi_chord
        phase = np.exp(-complex(p) * self._tau)
        wsum = np.tensordot(phase, self._vwake, axes=(0, 0))  # (P, 3, S)
        v1 = (np.einsum("pkq,mq->mpk", self._vtrail, G) + np.einsum("pks,ms->mpk", wsum, G[:, self._te])
              - s_b * self._dcol)
        a_lead, a_chord = self._kj(G, np.broadcast_to(self._v0, G.shape + (3,)), self._l_lead, self._l_chord)
        b_lead, b_chord = self._kj(np.broadcast_to(self._g0, G.shape), v1, self._l_lead, self._l_chord)
        f_lead = rho * (a_lead + b_lead + self._geo_lead)
        f_chord = rho * (a_chord + b_chord + self._geo_chord)
        return f_lead, f_chord.reshape(self.n_modes, -1, 3)

    @property
    def n_bound(self) -> int:
        return self.n_chord * self.n_span

    @property
    def bound_segments(self) -> FloatArray:
        """(M, S, 3) the leading (spanwise) segment of each ring, from its tip-side to its
        root-side vertex (it carries Gamma_ij - Gamma_i-1,j), m."""
        r = self.lattice.rings
        return r[:-1, :-1] - r[:-1, 1:]

    def steady_segment_forces(self, speed: float, density: float) -> tuple[FloatArray, FloatArray]:
        """Steady Kutta-Joukowski forces of the bound spanwise segments in the free stream.

        ``f = rho dGamma V e_V x l`` with the steady ring strengths of :meth:`steady_circulation`
        at ``speed``.

        Args:
            speed: free-stream speed V, m/s. density: rho, kg/m^3.

        Returns:
            forces (M, S, 3), N, and their points of action (M, S, 3), the segments' midpoints
            (the lattice's quarter-chord points), m; frame B.
        """
        M, S = self.n_chord, self.n_span
        gam = self.steady_circulation().reshape(M, S) * speed
        dG = gam.copy()
        dG[1:] -= gam[:-1]
        f = density * speed * dG[..., None] * np.cross(self.e_v, self.bound_segments)
        return f, self.lattice.quarter_chord

    @property
    def k_max(self) -> float:
        """Highest reduced frequency the lattice resolves: a phase change of 1 rad per bound panel
        (k c / (M b) = 1, i.e. k = M / 2); beyond it the rings alias the pressure wave."""
        return 0.5 * self.n_chord

    def aic(self, p: complex) -> ComplexArray:
        """(P, P) aerodynamic influence matrix at reduced Laplace variable p (bound + wake)."""
        phase = np.exp(-complex(p) * self._tau)  # (nw,)
        Aw = np.tensordot(phase, self._B, axes=(0, 0))  # (P, S)
        A = self._A.astype(complex)
        A[:, self._te] += Aw
        return A

    def circulation(self, p: complex) -> ComplexArray:
        """(m, P) perturbation ring strengths per unit modal amplitude, at V = 1, b-scaled p.

        Boundary condition (linearized no-penetration at the collocation points):
        ``A(p) Gamma' = -e_V . n' + (p / b) r'_c . n`` (V = 1: the body velocity is s r' = (p/b) r').
        """
        rhs = -np.einsum("mpk,k->mp", self._dn, self.e_v) + (complex(p) / self.semi_chord) * np.einsum(
            "mpk,pk->mp", self._dcol, self.normals
        )
        if self.steady_terms:
            rhs = rhs + self._rhs_steady
        lu = scipy.linalg.lu_factor(self.aic(p), check_finite=False)
        return scipy.linalg.lu_solve(lu, rhs.T, check_finite=False).T

    def _forces(self, p: complex) -> tuple[ComplexArray, ComplexArray, ComplexArray, ComplexArray | None]:
        """Segment, aft, front (see :meth:`panel_forces`) and chordwise-segment forces (eq55 only)."""
        rho = 2.0
        Gf = self.circulation(p)
        G = Gf.reshape(self.n_modes, self.n_chord, self.n_span)
        f_chord = None
        if self.force_law == "eq55":
            f_seg, f_chord = self._eq55_forces(Gf, p)
        else:
            dG = G.copy()
            dG[:, 1:] -= G[:, :-1]
            vxl = np.cross(self.e_v, self._seg_l)  # (P, 3)
            f_seg = rho * dG.reshape(self.n_modes, -1)[..., None] * vxl[None]
            if self.steady_terms:
                s_b = complex(p) / self.semi_chord
                f_seg = f_seg + rho * self._dG0[None, :, None] * (self._seg_stretch - s_b * self._seg_motion)
        ahead = np.zeros_like(G)
        ahead[:, 1:] = G[:, :-1]
        base = rho * (complex(p) / self.semi_chord) * (self.areas[:, None] * self.normals)[None]
        f_aft = 0.75 * G.reshape(self.n_modes, -1)[..., None] * base
        f_front = 0.25 * ahead.reshape(self.n_modes, -1)[..., None] * base
        return f_seg, f_aft, f_front, f_chord

    def panel_forces(self, p: complex) -> tuple[ComplexArray, ComplexArray, ComplexArray]:
        """Perturbation forces per unit modal amplitude at q_inf = 1 (rho = 2, V = 1).

        Returns:
            segment forces (m, P, 3) at the bound segments' midpoints (Kutta-Joukowski,
            ``rho dGamma e_V x l``; with ``force_law="eq55"`` the time-domain law's leading-segment
            forces, the chordwise segments' are :meth:`chordwise_forces`), and the unsteady forces
            ``rho s phi_jump A n`` (m, P, 3) of each panel's three aft quarters (its own ring's
            strength, acting at 5/8 of the panel chord) and of its first quarter (the ring ahead's
            strength, at 1/8), frame B, N per unit modal amplitude.
        """
        f_seg, f_aft, f_front, _ = self._forces(p)
        return f_seg, f_aft, f_front

    def chordwise_forces(self, p: complex) -> ComplexArray:
        """(m, M (S+1), 3) perturbation forces of the bound chordwise segments at q_inf = 1, at
        their midpoints (``force_law="eq55"``; zero with the free-stream law)."""
        f = self._forces(p)[3]
        if f is None:
            return np.zeros((self.n_modes, self.n_chord * (self.n_span + 1), 3), complex)
        return f

    def gaf(self, p: complex) -> ComplexArray:
        """(m, m) generalized aerodynamic forces Q(p): ``Q[i, j]`` is the work-conjugate force
        on mode i of the motion of mode j, per unit dynamic pressure (``f = q_inf Q eta``)."""
        f_seg, f_aft, f_front, f_chord = self._forces(p)
        Q = (np.einsum("ipk,jpk->ij", self._dseg, f_seg) + np.einsum("ipk,jpk->ij", self._d58, f_aft)
             + np.einsum("ipk,jpk->ij", self._d18, f_front))
        if f_chord is not None:
            Q = Q + np.einsum("ipk,jpk->ij", self._dchord, f_chord)
        return Q

    def steady_circulation(self, alpha_normalwash: FloatArray | None = None) -> FloatArray:
        """(P,) steady ring strengths at V = 1 of the reference geometry (wake strength = TE)."""
        rhs = -self.normals @ self.e_v if alpha_normalwash is None else np.asarray(alpha_normalwash, float)
        return np.real(np.linalg.solve(np.real(self.aic(0.0)), rhs))


# ------------------------------------------------------------------------------------------------
# Strip theory


class StripTheory:
    """Generalized aerodynamic forces of Theodorsen strip theory over the station modes.

    Each spanwise strip between adjacent stations takes the mean of its two stations' plunge
    (along the local G3) and pitch (about the local G1); lift acts along G3, the pitching moment
    about G1 (a positive rotation about G1 raises the trailing edge, i.e. pitches nose down).

    Args:
        stations: reference geometry and modal motion (root first).
        chord: m. elastic_axis: chord fraction of the stations from the leading edge.
        lift_slope: sectional lift-curve slope per rad (2 pi for Theodorsen); scales the
            circulatory part only, as is customary.
    """

    def __init__(self, stations: StationModes, chord: float, elastic_axis: float, lift_slope: float = 2 * np.pi) -> None:
        if chord <= 0 or not 0.0 <= elastic_axis <= 1.0:
            raise ValueError("need chord > 0 and elastic_axis in [0, 1]")
        self.semi_chord = 0.5 * float(chord)
        self.a = 2.0 * elastic_axis - 1.0  # elastic axis aft of mid-chord, semi-chords
        self.lift_slope = float(lift_slope)
        pos = stations.positions
        width = np.linalg.norm(pos[1:] - pos[:-1], axis=1)  # (S,)
        g1 = 0.5 * (stations.rotations[1:, :, 0] + stations.rotations[:-1, :, 0])
        g3 = 0.5 * (stations.rotations[1:, :, 2] + stations.rotations[:-1, :, 2])
        du = 0.5 * (stations.displacements[:, 1:] + stations.displacements[:, :-1])
        th = 0.5 * (stations.rotation_vectors[:, 1:] + stations.rotation_vectors[:, :-1])
        self.h = np.einsum("msk,sk->ms", du, g3)  # plunge up, m per unit modal amplitude
        self.alpha = -np.einsum("msk,sk->ms", th, g1)  # nose-up pitch, rad
        self.width = width
        self.n_modes = stations.n_modes

    def gaf(self, p: complex) -> ComplexArray:
        """(m, m) Q(p) per unit dynamic pressure; p = i k with k > 0 (Theodorsen), or p = 0."""
        p = complex(p)
        b, a = self.semi_chord, self.a
        if abs(p) == 0.0:
            C = 1.0 + 0.0j
        else:
            if abs(p.real) > 1e-12 * abs(p):
                raise ValueError("strip theory is evaluated on the imaginary axis p = i k only")
            C = complex(theodorsen(np.array(p.imag))) if p.imag > 0 else np.conj(complex(theodorsen(np.array(-p.imag))))
        # Theodorsen with V = 1, rho = 2 (q_inf = 1), s = p / b; h_T (down) = -h.
        rho, V = 2.0, 1.0
        s = p / b
        hT, al = -self.h, self.alpha
        w34 = V * al + s * hT + b * (0.5 - a) * s * al  # downwash at 3/4 chord
        lift = np.pi * rho * b**2 * (s * s * hT + V * s * al - b * a * s * s * al) + self.lift_slope * rho * V * b * C * w34
        m_ea = np.pi * rho * b**2 * (b * a * s * s * hT - V * b * (0.5 - a) * s * al - b**2 * (1 / 8 + a * a) * s * s * al) + (
            self.lift_slope * rho * V * b**2 * (a + 0.5) * C * w34
        )
        lift = lift * self.width  # (m, S): force up, per strip
        m_ea = m_ea * self.width  # nose-up moment per strip
        # Work-conjugate: lift does work on plunge h (up), nose-up moment on alpha.
        return np.einsum("is,js->ij", self.h, lift) + np.einsum("is,js->ij", self.alpha, m_ea)


__all__ = [
    "FORCE_LAWS",
    "FrequencyVortexLattice",
    "LatticeSettings",
    "StationModes",
    "StripTheory",
    "grid_ring_normalwash",
    "theodorsen",
]
