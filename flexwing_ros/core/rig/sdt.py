"""Strain-displacement transformation (SDT): the spar's deformed shape from FBG surface strains.

The paper (section 3.2, Refs. 38-39) rebuilds the wing's deflection from the strains of five
gratings on the steel spar. Two families of methods are provided:

``ko``
    Ko's displacement transfer functions (Ko, Richards & Fleischer, NASA/TP-2007-214612, Eqs. for
    the linearly varying strain; here generalised to unequal station spacing). The surface strain
    is taken to vary linearly between sensing stations, and the small-deflection beam equation
    ``w'' = strain / c`` is integrated in closed form:
    ``tan(theta_i) = tan(theta_{i-1}) + dl (eps_{i-1} + eps_i) / (2c)``,
    ``w_i = w_{i-1} + dl tan(theta_{i-1}) + dl^2 (2 eps_{i-1} + eps_i) / (6c)``.
    Deflection is measured normal to the undeformed axis at the undeformed station: there is no
    spanwise shortening, and the error grows like (slope)^2 at large deflection.

``curvature`` (default) and ``curvature_linear``
    The bending curvatures at the stations are interpolated along the arc (a not-a-knot cubic
    spline, or piecewise-linear), then the slope and position are integrated with the
    geometrically exact kinematics of an inextensible rod: ``dC_BG/ds = C_BG skew(K)``,
    ``dR/ds = C_BG e1``, ``K = (0, kappa2, kappa3)``. The integration uses segments of constant
    curvature (the exact segment mean of the interpolant), each integrated in closed form (the
    paper's Q(s), Eq. 29 type), so a constant curvature (a circular arc) is reproduced to round-off,
    whatever its size, and the result converges to the exact rod as the segments are refined.

Curvature from strain (see :mod:`flexwing_ros.core.rig.fbg`, Eq. 1): a grating on a face at
``(y, z)`` reads ``eps = gamma1 + kappa2 z - kappa3 y``. At each station the unknowns
``(gamma1, kappa2, kappa3)`` that the gratings there can observe are fitted by least squares; with
one grating per station the extension ``gamma1`` is taken as zero (EA/EI ~ 1e7 1/m^2 for the
paper's spar, so gamma1 is below 1e-6 of the bending strain).

Ends: the curvature knots are the stations plus, when ``tip_moment_free``, a zero-curvature knot at
the tip (a free end carries no bending moment); the interpolant is extrapolated to the root with
its own end polynomial (cubic) or the end chord (linear, and Ko).

Sign convention: ``kappa`` is the axial vector of ``C_GB dC_BG/ds`` (standard for the strain-based
formulation); a positive ``kappa2`` turns the spar towards -Z, a positive ``kappa3`` towards +Y.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from flexwing_ros.core import _backend
from flexwing_ros.core._backend import HAVE_NUMBA
from flexwing_ros.core.beam import so3
from flexwing_ros.core.rig.sdt_spline import PiecewisePolynomial, interp_spline
from flexwing_ros.core.rig.settings import SdtSettings

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

METHODS = ("curvature", "curvature_linear", "ko")


@dataclass(frozen=True)
class SdtShape:
    """A reconstructed shape at K output stations, frame B.

    Attributes:
        method: the method used.
        stations: (K,) span fractions of the undeformed arc length.
        positions: (K, 3) elastic-axis positions, m.
        displacements: (K, 3) Ux, Uy, Uz = position minus undeformed position, m.
        slopes: (K, 2) [flap slope atan2(t_z, t_x), chord slope atan2(t_y, t_x)] of the tangent, rad.
        curvatures: (K, 2) [kappa2, kappa3] of the interpolant at the stations, 1/m.
    """

    method: str
    stations: FloatArray
    positions: FloatArray
    displacements: FloatArray
    slopes: FloatArray
    curvatures: FloatArray


def output_fractions(output_stations: int | tuple[float, ...] | FloatArray) -> FloatArray:
    """Span fractions for an ``output_stations`` setting (int n -> n evenly spaced up to the tip)."""
    if isinstance(output_stations, (int, np.integer)):
        if output_stations < 1:
            raise ValueError("`output_stations` must be at least 1")
        return np.arange(1, int(output_stations) + 1) / float(output_stations)
    out = np.asarray(output_stations, dtype=float)
    if out.ndim != 1 or out.size == 0 or np.any(out < 0.0) or np.any(out > 1.0):
        raise ValueError("`output_stations` must be span fractions in [0, 1]")
    return out


def station_fit_matrix(stations: FloatArray, y_face: FloatArray, z_face: FloatArray, valid: NDArray[np.bool_]) -> tuple[FloatArray, FloatArray]:
    """Linear map from grating strains to (gamma1, kappa2, kappa3) per station.

    Returns (unique stations (S,), matrix (3S, G)) whose rows for an unobservable quantity are NaN.
    """
    stations = np.asarray(stations, dtype=float)
    uniq = np.unique(stations)
    P = np.full((3, uniq.size, stations.size), np.nan)
    for k, st in enumerate(uniq):
        sel = (stations == st) & valid
        if not np.any(sel):
            continue
        A = np.column_stack([np.ones(sel.sum()), z_face[sel], -y_face[sel]])
        cols = [c for c in (1, 2) if np.any(A[:, c] != 0.0)]
        # Extension is fitted only when the gratings separate it from bending (full column rank).
        with_g = [0, *cols]
        if np.linalg.matrix_rank(A[:, with_g]) == len(with_g):
            cols = with_g
        if not cols:
            continue
        pinv = np.linalg.pinv(A[:, cols])
        for r, c in enumerate(cols):
            P[c, k] = 0.0
            P[c, k, sel] = pinv[r]
    return uniq, P.reshape(3 * uniq.size, stations.size)


def station_curvatures(
    stations: FloatArray, y_face: FloatArray, z_face: FloatArray, strains: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Fit (gamma1, kappa2, kappa3) at every distinct station from the gratings there.

    Args:
        stations: (G,) span fractions of the gratings.
        y_face, z_face: (G,) face offsets along G2, G3, m.
        strains: (G,) measured strains; NaN marks a dropped grating (ignored).

    Returns:
        (unique stations (S,), gamma1 (S,), kappa2 (S,), kappa3 (S,)) with NaN where the gratings
        present at a station cannot observe that quantity.
    """
    strains = np.asarray(strains, dtype=float)
    uniq, P = station_fit_matrix(stations, np.asarray(y_face, float), np.asarray(z_face, float), np.isfinite(strains))
    out = (P @ np.nan_to_num(strains)).reshape(3, uniq.size)  # NaN rows stay NaN
    return uniq, out[0], out[1], out[2]


def _interpolant(s_knots: FloatArray, values: FloatArray, cubic: bool) -> PiecewisePolynomial:
    """Curvature interpolant of the knots (degree reduced when too few), extrapolating."""
    n = s_knots.size
    k = min(3 if cubic else 1, n - 1)
    if k == 2:  # an even degree would need a shifted knot vector; a line or cubic is used instead
        k = 1
    return interp_spline(s_knots, values, k)


def _curvature_knots(
    s_st: FloatArray, kappa: FloatArray, span: float, tip_moment_free: bool
) -> tuple[FloatArray, FloatArray] | None:
    """Knots (arc length, curvature) of one bending component, or None if it is unobserved."""
    ok = np.isfinite(kappa)
    if not np.any(ok):
        return None
    s, k = s_st[ok], kappa[ok]
    if tip_moment_free and s[-1] < span * (1.0 - 1e-12):
        s, k = np.append(s, span), np.append(k, 0.0)
    if s.size == 1:  # a single value: constant curvature
        s, k = np.array([0.0, span]), np.array([k[0], k[0]])
    return s, k


def integrate_rod(kappa_seg: FloatArray, h: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Exact positions and rotations of an inextensible rod of constant-curvature segments.

    For segment j of length h_j and curvature K_j (in G): ``C_{j+1} = C_j exp(h K~)`` and
    ``R_{j+1} = R_j + C_j (h I + a K~ + b K~^2) e1`` with ``a = (1 - cos phi)/|K|^2``,
    ``b = (h - sin(phi)/|K|)/|K|^2``, ``phi = |K| h`` (the closed-form integral of the rotation).

    Args:
        kappa_seg: (M, 3) segment curvatures [kappa1, kappa2, kappa3], 1/m.
        h: (M,) segment lengths, m.

    Returns:
        (positions (M+1, 3) in B from the root, rotations C_BG (M+1, 3, 3)).
    """
    m = h.size
    phi = kappa_seg * h[:, None]  # (M, 3) rotation vector of each segment, |phi| = |K| h
    R = so3.expm(phi)  # exp(h K~), Rodrigues
    # int_0^h exp(t K~) dt = h T(h K) (so3's tangent operator): h I + a K~ + b K~^2 as above.
    Q1 = h[:, None] * so3.tangent(phi)[:, :, 0]  # (h I + a K~ + b K~^2) e1
    planar = np.allclose(kappa_seg[:, [0, 2]], 0.0) or np.allclose(kappa_seg[:, [0, 1]], 0.0)
    C = np.empty((m + 1, 3, 3))
    C[0] = np.eye(3)
    if planar:
        # Rotations about one fixed axis commute: the product is the rotation by the summed angle.
        axis = 1 if not np.allclose(kappa_seg[:, 1], 0.0) else 2
        theta = np.concatenate([[0.0], np.cumsum(kappa_seg[:, axis] * h)])
        ct, st = np.cos(theta), np.sin(theta)
        C[:] = np.eye(3)
        if axis == 1:
            C[:, 0, 0], C[:, 0, 2], C[:, 2, 0], C[:, 2, 2] = ct, st, -st, ct
        else:
            C[:, 0, 0], C[:, 0, 1], C[:, 1, 0], C[:, 1, 1] = ct, -st, st, ct
    else:
        C = _chain_rotations(R)
    dR = np.einsum("mij,mj->mi", C[:-1], Q1)
    pos = np.concatenate([np.zeros((1, 3)), np.cumsum(dR, axis=0)])
    return pos, C


def chain_rotations_numpy(R: FloatArray) -> FloatArray:
    """C_0 = I, C_{j+1} = C_j R_j for (M, 3, 3) R: (M+1, 3, 3) (reference of the numba kernel)."""
    C = np.empty((R.shape[0] + 1, 3, 3))
    C[0] = np.eye(3)
    for j in range(R.shape[0]):
        C[j + 1] = C[j] @ R[j]
    return C


if HAVE_NUMBA:

    @_backend.njit(cache=True)
    def _chain_rotations_nb(R):  # type: ignore[no-untyped-def]
        # The product is sequential: compiled, 200 segments cost microseconds instead of the
        # ~0.25 ms of 200 small numpy matmuls (the SDT node runs once per FBG scan).
        m = R.shape[0]
        C = np.empty((m + 1, 3, 3))
        for i in range(3):
            for k in range(3):
                C[0, i, k] = 1.0 if i == k else 0.0
        for j in range(m):
            for i in range(3):
                for k in range(3):
                    C[j + 1, i, k] = C[j, i, 0] * R[j, 0, k] + C[j, i, 1] * R[j, 1, k] + C[j, i, 2] * R[j, 2, k]
        return C

    _chain_rotations = _chain_rotations_nb
else:  # pragma: no cover
    _chain_rotations = chain_rotations_numpy


_SERIES_S = np.array([(-1) ** k / math.factorial(2 * k + 1) for k in range(11)])
_SERIES_A = np.array([(-1) ** k / math.factorial(2 * k + 2) for k in range(11)])
_SERIES_B = np.array([(-1) ** k / math.factorial(2 * k + 3) for k in range(11)])


@_backend.njit(cache=True, nogil=True)
def _angle_coefficients(t):  # type: ignore[no-untyped-def]
    # (sin t / t, (1 - cos t) / t^2, (t - sin t) / t^3): 11 terms of their Taylor series below
    # t = 1, closed forms above, as flexwing_ros.core.beam.so3.coefficients
    if t < 1.0:
        t2 = t * t
        s = a = b = 0.0
        p = 1.0
        for k in range(11):
            s += _SERIES_S[k] * p
            a += _SERIES_A[k] * p
            b += _SERIES_B[k] * p
            p *= t2
        return s, a, b
    sn, cs = np.sin(t), np.cos(t)
    return sn / t, (1.0 - cs) / (t * t), (t - sn) / (t * t * t)




@_backend.njit(cache=True, nogil=True)
def _reconstruct_kernel(strains, seg_map, out_map, h, out_index, R0, s_out,  # type: ignore[no-untyped-def]
                        pos_out, disp, slopes, curv):
    """Every-grating SDT in one pass, compiled; its numpy reference is ShapeSensing's vectorized
    path (the linear maps, :func:`integrate_rod`, ``_shape``), held equal by test/rig/test_rig_kernels.py.

    From the grating strains (G,) through the linear maps to the segment curvatures [0, k2, k3]
    and the output curvatures, the rod integrated segment by segment (``C_{j+1} = C_j exp(h K~)``,
    ``R_{j+1} = R_j + C_j h T(h K) e1``), and the shape at the output stations in B: positions
    (K, 3), displacements (3K,), slopes (2K,) and curvatures (2K,) flat as the WingShape message
    carries them.
    """
    nseg = h.shape[0]
    G = strains.shape[0]
    K = out_index.shape[0]
    C = np.eye(3)
    Cn = np.empty((3, 3))
    E = np.empty((3, 3))
    R = np.zeros(3)
    q = np.empty(3)
    nodes_R = np.zeros((nseg + 1, 3))
    nodes_t = np.zeros((nseg + 1, 3))
    nodes_t[0, 0] = 1.0
    for j in range(nseg):
        k2 = 0.0
        k3 = 0.0
        for g in range(G):
            k2 += seg_map[j, g] * strains[g]
            k3 += seg_map[nseg + j, g] * strains[g]
        hj = h[j]
        p1 = k2 * hj  # phi = h (0, k2, k3), Phi = skew(phi), Phi^2 = phi phi^T - t^2 I
        p2 = k3 * hj
        t2 = p1 * p1 + p2 * p2
        cs_, ca, cb = _angle_coefficients(np.sqrt(t2))
        # exp(Phi) = I + s Phi + a Phi^2
        E[0, 0] = 1.0 - ca * t2
        E[0, 1] = -cs_ * p2
        E[0, 2] = cs_ * p1
        E[1, 0] = cs_ * p2
        E[1, 1] = 1.0 + ca * (p1 * p1 - t2)
        E[1, 2] = ca * p1 * p2
        E[2, 0] = -cs_ * p1
        E[2, 1] = ca * p1 * p2
        E[2, 2] = 1.0 + ca * (p2 * p2 - t2)
        # h T(phi) e1 = h (e1 + a Phi e1 + b Phi^2 e1)
        q[0] = hj * (1.0 - cb * t2)
        q[1] = hj * (ca * p2)
        q[2] = hj * (-ca * p1)
        for i in range(3):
            R[i] += C[i, 0] * q[0] + C[i, 1] * q[1] + C[i, 2] * q[2]
        for i in range(3):
            for k in range(3):
                Cn[i, k] = C[i, 0] * E[0, k] + C[i, 1] * E[1, k] + C[i, 2] * E[2, k]
        for i in range(3):
            for k in range(3):
                C[i, k] = Cn[i, k]
            nodes_R[j + 1, i] = R[i]
            nodes_t[j + 1, i] = C[i, 0]
    for m in range(K):
        n = out_index[m]
        for i in range(3):  # the root section's frame to B
            pb = R0[i, 0] * nodes_R[n, 0] + R0[i, 1] * nodes_R[n, 1] + R0[i, 2] * nodes_R[n, 2]
            pos_out[m, i] = pb
            disp[3 * m + i] = pb - s_out[m] * R0[i, 0]
        tx = R0[0, 0] * nodes_t[n, 0] + R0[0, 1] * nodes_t[n, 1] + R0[0, 2] * nodes_t[n, 2]
        ty = R0[1, 0] * nodes_t[n, 0] + R0[1, 1] * nodes_t[n, 1] + R0[1, 2] * nodes_t[n, 2]
        tz = R0[2, 0] * nodes_t[n, 0] + R0[2, 1] * nodes_t[n, 1] + R0[2, 2] * nodes_t[n, 2]
        slopes[2 * m] = np.arctan2(tz, tx)
        slopes[2 * m + 1] = np.arctan2(ty, tx)
        c2 = 0.0
        c3 = 0.0
        for g in range(G):
            c2 += out_map[m, g] * strains[g]
            c3 += out_map[K + m, g] * strains[g]
        curv[2 * m] = c2
        curv[2 * m + 1] = c3


@_backend.njit(cache=True, nogil=True)
def _scan_kernel(strains, seg_map, out_map, h, out_index, R0, s_out, pos_out, disp, slopes, curv):  # type: ignore[no-untyped-def]
    """:func:`_reconstruct_kernel` when every grating reads (False, nothing written, otherwise)."""
    for g in range(strains.shape[0]):
        if not np.isfinite(strains[g]):
            return False
    _reconstruct_kernel(strains, seg_map, out_map, h, out_index, R0, s_out, pos_out, disp, slopes, curv)
    return True


class ShapeSensing:
    """SDT for a fixed grating layout: ``reconstruct(strains) -> SdtShape``.

    Args:
        settings: method and outputs.
        span: spar length L, m.
        stations: (G,) span fractions of the gratings.
        y_face, z_face: (G,) face offsets of the gratings in G, m (see fbg.build_layout).
        root_rotation: (3, 3) C_BG of the clamped root section (the root angle of attack); the shape
            is integrated in the root section's frame and returned in B. Default identity.
        precompute: build the linear maps of the full grating set once (G splines), for
            repeated reconstructions; a one-shot reconstruction skips them.
        reference: with every grating present, run the vectorized numpy path (maps,
            :func:`integrate_rod`) instead of the one compiled kernel of the whole reconstruction.
    """

    def __init__(
        self, settings: SdtSettings, span: float, stations: FloatArray, y_face: FloatArray, z_face: FloatArray,
        root_rotation: FloatArray | None = None, precompute: bool = True, reference: bool = False,
    ) -> None:
        if settings.method not in METHODS:
            raise ValueError(f"`method` must be one of {METHODS}, got {settings.method!r}")
        if span <= 0.0 or settings.segments < 1:
            raise ValueError("`span` must be positive and `segments` at least 1")
        self.settings = settings
        self.span = float(span)
        self.stations = np.asarray(stations, dtype=float)
        self.y_face = np.asarray(y_face, dtype=float)
        self.z_face = np.asarray(z_face, dtype=float)
        if not (self.stations.shape == self.y_face.shape == self.z_face.shape) or self.stations.ndim != 1:
            raise ValueError("`stations`, `y_face`, `z_face` must be (G,) arrays")
        self.root_rotation = np.eye(3) if root_rotation is None else np.asarray(root_rotation, dtype=float)
        if self.root_rotation.shape != (3, 3) or np.abs(self.root_rotation.T @ self.root_rotation - np.eye(3)).max() > 1e-10:
            raise ValueError("`root_rotation` must be a 3x3 rotation matrix")
        self.out = output_fractions(settings.output_stations)
        grid = np.union1d(np.linspace(0.0, self.span, settings.segments + 1), self.out * self.span)
        self.grid = grid
        self.h = np.diff(grid)  # segment lengths
        self.out_index = np.searchsorted(grid, self.out * self.span)
        # The fit for a full set of gratings is a fixed linear map; dropouts rebuild it per call.
        self._uniq, self._fit_all = station_fit_matrix(self.stations, self.y_face, self.z_face, np.ones(self.stations.size, bool))
        # So is everything from the strains to the segment curvatures and the output curvatures
        # (a spline through fixed knots is linear in its values): with every grating present,
        # reconstruct() applies these maps instead of building splines per scan.
        self._maps = self._linear_maps() if precompute and settings.method != "ko" else None
        self.reference = reference or not HAVE_NUMBA
        if self._maps is not None:
            # the kernel's inputs, once
            self._kernel_args = (
                np.ascontiguousarray(self._maps[0]), np.ascontiguousarray(self._maps[1]),
                np.ascontiguousarray(self.h, dtype=float), np.ascontiguousarray(self.out_index, dtype=np.intp),
                np.ascontiguousarray(self.root_rotation), np.ascontiguousarray(self.out * self.span),
            )

    def _linear_maps(self) -> tuple[FloatArray, FloatArray]:
        """(2 nseg, G) strains -> segment-mean [kappa2; kappa3], (2 nout, G) -> output curvatures."""
        G = self.stations.size
        seg = np.zeros((2 * self.h.size, G))
        out = np.zeros((2 * self.out.size, G))
        for i in range(G):
            unit = np.zeros(G)
            unit[i] = 1.0
            kseg, curv = self._spline_curvatures(*self.curvature_functions(unit))
            seg[:, i] = kseg[:, 1:].T.ravel()
            out[:, i] = curv.T.ravel()
        return seg, out

    def _spline_curvatures(self, f2, f3) -> tuple[FloatArray, FloatArray]:  # noqa: ANN001
        """Segment-mean curvatures (nseg, 3) on the grid and (nout, 2) [kappa2, kappa3] at the outputs."""
        grid, h = self.grid, self.h
        s = self.out * self.span
        kseg = np.zeros((h.size, 3))
        curv = np.zeros((s.size, 2))
        for col, f in ((1, f2), (2, f3)):
            if f is not None:
                F = f.antiderivative()
                kseg[:, col] = np.diff(F(grid)) / h  # exact mean of the interpolant on each segment
                curv[:, col - 1] = f(s)
        return kseg, curv

    def curvature_functions(self, strains: FloatArray) -> tuple[PiecewisePolynomial | None, PiecewisePolynomial | None]:
        """Interpolants of kappa2(s), kappa3(s) (None when unobserved) from measured strains (G,)."""
        st = self.settings
        strains = np.asarray(strains, dtype=float)
        if np.all(np.isfinite(strains)):
            _, k2, k3 = (self._fit_all @ strains).reshape(3, self._uniq.size)
            s_st = self._uniq * self.span
        else:
            s_st, _, k2, k3 = station_curvatures(self.stations, self.y_face, self.z_face, strains)
            s_st = s_st * self.span
        cubic = st.method == "curvature"
        funcs = []
        for kap in (k2, k3):
            knots = _curvature_knots(s_st, kap, self.span, st.tip_moment_free)
            funcs.append(None if knots is None else _interpolant(knots[0], knots[1], cubic))
        return funcs[0], funcs[1]

    def reconstruct_flat(self, strains: FloatArray, out: tuple[FloatArray, FloatArray, FloatArray] | None = None,
                         ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray] | None:
        """:meth:`reconstruct`'s shape as the WingShape message carries it, in one compiled call.

        Args:
            strains: (G,) float64 grating strains.
            out: (3K,), (2K,), (2K,) C-contiguous float64 arrays to write the displacements,
                slopes and curvatures into (views of a prepared message's buffer), instead of
                views of a fresh one.

        Returns:
            (displacements (3K,), slopes (2K,), curvatures (2K,), tip position (3,)), views of
            one fresh buffer, the numbers of :meth:`reconstruct`; None where it must run instead
            (a dropped grating, the reference, the ko method, another shape of strains).
        """
        if self.reference or self._maps is None or strains.shape != self.stations.shape:
            return None
        K = self.out.size
        pos = np.empty((K, 3))
        if out is None:
            flat = np.empty(7 * K)
            disp, slopes, curv = flat[:3 * K], flat[3 * K:5 * K], flat[5 * K:]
        else:
            disp, slopes, curv = out
        if not _scan_kernel(strains, *self._kernel_args, pos, disp, slopes, curv):
            return None
        return disp, slopes, curv, pos[K - 1]

    def reconstruct(self, strains: FloatArray) -> SdtShape:
        """Shape from one set of measured grating strains (G,), NaN for dropped gratings."""
        strains = np.asarray(strains, dtype=float)
        h = self.h
        if not self.reference and self._maps is not None and strains.shape == self.stations.shape \
                and np.isfinite(strains).all():
            K = self.out.size
            pos, disp, slopes, curv = np.empty((K, 3)), np.empty(3 * K), np.empty(2 * K), np.empty(2 * K)
            _reconstruct_kernel(strains, *self._kernel_args, pos, disp, slopes, curv)
            return SdtShape(self.settings.method, self.out.copy(), pos, disp.reshape(K, 3), slopes.reshape(K, 2),
                            curv.reshape(K, 2))
        if self._maps is not None and np.all(np.isfinite(strains)):
            seg_map, out_map = self._maps
            kseg = np.zeros((h.size, 3))
            kseg[:, 1:] = (seg_map @ strains).reshape(2, h.size).T
            curv = (out_map @ strains).reshape(2, self.out.size).T
        else:
            f2, f3 = self.curvature_functions(strains)
            if self.settings.method == "ko":
                return self._ko(f2, f3)
            kseg, curv = self._spline_curvatures(f2, f3)
        pos, C = integrate_rod(kseg, h)
        idx = self.out_index
        p = pos[idx]
        tangent = C[idx][:, :, 0]
        return self._shape(p, tangent, curv)

    def _ko(self, f2, f3) -> SdtShape:  # noqa: ANN001
        """Ko's transfer functions on the knots of the linear interpolant, evaluated at the outputs.

        With piecewise-linear curvature, Ko's slope and deflection recursions are the exact
        double integral of ``w'' = curvature``, so evaluating that integral of the linear
        interpolant at any station is Ko's formula generalised to that station.
        """
        s = self.out * self.span
        p = np.zeros((s.size, 3))
        p[:, 0] = s
        tangent = np.zeros((s.size, 3))
        tangent[:, 0] = 1.0
        # Uz'' = -kappa2 and Uy'' = +kappa3 in the small-deflection limit of the sign convention.
        for col, sign, f in ((2, -1.0, f2), (1, 1.0, f3)):
            if f is None:
                continue
            F1 = f.antiderivative()
            F2 = F1.antiderivative()
            slope = sign * (F1(s) - F1(0.0))
            p[:, col] = sign * (F2(s) - F2(0.0) - F1(0.0) * s)
            tangent[:, col] = slope  # Ko's tan(theta): the tangent is (1, dUy/ds, dUz/ds) unnormalised
        curv = np.column_stack([np.zeros_like(s) if f2 is None else f2(s), np.zeros_like(s) if f3 is None else f3(s)])
        return self._shape(p, tangent, curv)

    def _shape(self, p: FloatArray, tangent: FloatArray, curv: FloatArray) -> SdtShape:
        # p and tangent are in the root section's frame; the undeformed spar lies along its G1
        R0 = self.root_rotation
        s = self.out * self.span
        p = p @ R0.T
        tangent = tangent @ R0.T
        disp = p - s[:, None] * R0[:, 0][None, :]
        slopes = np.column_stack([np.arctan2(tangent[:, 2], tangent[:, 0]), np.arctan2(tangent[:, 1], tangent[:, 0])])
        return SdtShape(self.settings.method, self.out.copy(), p, disp, slopes, curv)


def reconstruct(
    settings: SdtSettings,
    span: float,
    stations: FloatArray,
    y_face: FloatArray,
    z_face: FloatArray,
    strains: FloatArray,
) -> SdtShape:
    """One-shot SDT: see :class:`ShapeSensing`."""
    return ShapeSensing(settings, span, stations, y_face, z_face, precompute=False).reconstruct(strains)


__all__ = [
    "METHODS",
    "SdtSettings",
    "SdtShape",
    "ShapeSensing",
    "chain_rotations_numpy",
    "integrate_rod",
    "output_fractions",
    "reconstruct",
    "station_curvatures",
    "station_fit_matrix",
]
