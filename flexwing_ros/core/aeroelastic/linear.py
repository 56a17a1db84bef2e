"""Linear flutter: the linearized beam in a few modes, coupled with frequency-domain aerodynamics.

The structural side is the strain-based beam linearized about an equilibrium
(:func:`flexwing_ros.core.beam.linearize`: M(q0), tangent stiffness, damping) reduced to its first
``m`` natural modes Phi; the aerodynamic side is a generalized-aerodynamic-force provider
``Q(p)`` (:mod:`.linear_aero`). The flutter equation in modal coordinates eta is

    [ s^2 Mm + s Cm + Km - q_inf Q(p) ] eta = 0,   p = s b / V,   q_inf = rho V^2 / 2.

It is solved by the p-k method (Hassig 1971; MSC Nastran SOL 145 "PK", which the paper used):
for each speed and each branch, with Q evaluated at the current reduced frequency k, the real
eigenproblem

    s^2 Mm + s (Cm - q_inf (b / V) Q_I(k) / k) + (Km - q_inf Q_R(k)) = 0

is solved and k is updated to Im(s) b / V until it stops changing. The damping is reported as
``g = 2 Re(s) / Im(s)`` (the Nastran p-k convention; g = 2 zeta for light damping), the frequency
as Im(s) / 2 pi. At g = 0 the p-k root is an exact solution of the flutter equation (harmonic
motion), so the flutter speed and frequency do not depend on the p-k approximation off the axis.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np
import scipy.interpolate
import scipy.linalg
import scipy.optimize
from numpy.typing import NDArray

from ...errors import ConvergenceError
from ..beam import BeamLoads, LinearizedBeam, StrainBeam, linearize, modal_analysis
from .linear_aero import StationModes

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

log = logging.getLogger(__name__)

#: |g| below this is "neutral": a branch whose p-k damping is zero to round-off (1e-16 relative
#: eigenvalue errors give |g| ~ 1e-12); a real flutter crossing has |g| >> this on either side.
G_NEUTRAL = 1e-9


class GafProvider(Protocol):
    """Anything giving generalized aerodynamic forces Q(p) (m, m) per unit dynamic pressure."""

    semi_chord: float

    def gaf(self, p: complex) -> ComplexArray: ...


@dataclass(frozen=True)
class ModalModel:
    """The linearized beam in modal coordinates.

    Attributes:
        frequencies_hz: (m,) natural frequencies of the retained modes, Hz.
        kinds: mode labels (axial, chord, flap, torsion) of the retained modes.
        mass: (m, m) Phi^T M Phi (identity for mass-normalized modes), kg m^2 per unit amplitude^2.
        damping: (m, m) Phi^T C Phi. stiffness: (m, m) Phi^T K_t Phi.
        shapes: (m, n) the modes in strain coordinates.
        stations: the modal motion at the aerodynamic stations.
    """

    frequencies_hz: FloatArray
    kinds: tuple[str, ...]
    mass: FloatArray
    damping: FloatArray
    stiffness: FloatArray
    shapes: FloatArray
    stations: StationModes

    @property
    def n_modes(self) -> int:
        return int(self.frequencies_hz.size)


def modal_model(
    beam: StrainBeam,
    n_modes: int,
    station_s: FloatArray,
    q0: FloatArray | None = None,
    loads: BeamLoads | None = None,
    damping: FloatArray | None = None,
) -> ModalModel:
    """Reduce the beam linearized about q0 (under ``loads``) to its first ``n_modes`` modes.

    Args:
        beam: the strain-based beam.
        n_modes: modes retained (the paper used 5).
        station_s: (K,) arc lengths of the aerodynamic stations, m (root first).
        q0: (n,) equilibrium strains (None = undeformed). loads: the equilibrium loads, whose
            load Jacobian enters the tangent stiffness (follower aerodynamic loads rotate with the
            wing). damping: (n, n) structural damping matrix (None = undamped).

    Returns:
        the modal model; the station motion comes from the beam's exact kinematic Jacobians.
    """
    n = beam.n_dof
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, float)
    lin: LinearizedBeam = linearize(beam, q0, loads, damping)
    modes = modal_analysis(beam, q0, loads, n_modes)
    Phi = modes.shapes.T  # (n, m)
    s = np.asarray(station_s, float)
    kin = beam.kinematics_at(q0, None, None, s, jacobians=True)
    assert kin.jac_position is not None and kin.jac_rotation is not None
    disp = np.einsum("kin,nm->mki", kin.jac_position, Phi)
    rot = np.einsum("kin,nm->mki", kin.jac_rotation, Phi)
    st = StationModes(kin.positions, kin.rotations, disp, rot)
    return ModalModel(
        frequencies_hz=modes.frequencies_hz,
        kinds=modes.kinds,
        mass=Phi.T @ lin.mass @ Phi,
        damping=Phi.T @ lin.damping @ Phi,
        stiffness=Phi.T @ lin.stiffness @ Phi,
        shapes=modes.shapes,
        stations=st,
    )


class TabulatedGaf:
    """Q(ik) tabulated on reduced frequencies and interpolated (cubic splines, per entry).

    The p-k iteration needs Q at many k; the lattice solve is the cost, so Q is computed once on
    ``k_grid`` (as Nastran does with its list of reduced frequencies) and interpolated.

    Args:
        provider: the aerodynamic model. k_grid: increasing reduced frequencies (> 0).
    """

    def __init__(self, provider: GafProvider, k_grid: FloatArray) -> None:
        k = np.asarray(k_grid, float)
        if k.ndim != 1 or k.size < 4 or np.any(np.diff(k) <= 0) or k[0] <= 0:
            raise ValueError("`k_grid` must hold at least 4 increasing reduced frequencies > 0")
        self.semi_chord = provider.semi_chord
        self.k = k
        Q = np.stack([provider.gaf(1j * kk) for kk in k])  # (nk, m, m)
        self.Q0 = np.real(provider.gaf(0.0))
        self._re = scipy.interpolate.CubicSpline(k, Q.real, axis=0)
        # Q_I / k is the aerodynamic damping of the p-k equation; it is smooth and finite as k -> 0.
        self._im_over_k = scipy.interpolate.CubicSpline(k, Q.imag / k[:, None, None], axis=0)

    def parts(self, k: float) -> tuple[FloatArray, FloatArray]:
        """Q_R(k) and Q_I(k) / k, (m, m) each; k is clipped into the tabulated range."""
        kk = float(np.clip(k, self.k[0], self.k[-1]))
        return np.asarray(self._re(kk)), np.asarray(self._im_over_k(kk))

    def gaf(self, p: complex) -> ComplexArray:
        k = complex(p).imag
        re, imk = self.parts(k)
        return re + 1j * imk * max(k, self.k[0])


@dataclass(frozen=True)
class PkRoot:
    """One converged p-k root: s (1/s), its damping g and frequency (Hz), k, modal shape (m,)."""

    s: complex
    g: float
    frequency_hz: float
    k: float
    iterations: int
    shape: ComplexArray


def _pk_matrices(model: ModalModel, aero: TabulatedGaf, speed: float, density: float, k: float) -> FloatArray:
    q = 0.5 * density * speed**2
    b = aero.semi_chord
    QR, QIk = aero.parts(k)
    Minv = np.linalg.inv(model.mass)
    Ks = model.stiffness - q * QR
    Cs = model.damping - q * (b / speed) * QIk
    m = model.n_modes
    A = np.zeros((2 * m, 2 * m))
    A[:m, m:] = np.eye(m)
    A[m:, :m] = -Minv @ Ks
    A[m:, m:] = -Minv @ Cs
    return A


def pk_root(
    model: ModalModel,
    aero: TabulatedGaf,
    speed: float,
    density: float,
    guess: complex,
    shape: ComplexArray | None = None,
    tol: float = 1e-7,
    max_iterations: int = 60,
    avoid: tuple[complex, ...] = (),
) -> PkRoot:
    """Converge one p-k root at ``speed`` from the guess s (1/s) and modal shape of its branch.

    Each pass takes, among the eigenvalues with Im(s) >= 0, the one whose eigenvector (modal
    displacement part) correlates best with the branch's shape (the modal assurance criterion,
    so that branches crossing in frequency keep their identity; ties go to the nearest s), then
    updates k = Im(s) b / V (by substitution, then by the secant method if that cycles);
    ``tol`` is on k, relative (to max(k, 0.01)). ``avoid``: roots that other branches hold at
    this speed; each pass leaves out the eigenvalue nearest each of them (that root's
    continuation at this pass's k), so this branch cannot converge onto one of them.

    Raises:
        ConvergenceError: if k has not settled after ``max_iterations`` passes.
    """
    if speed <= 0 or density <= 0:
        raise ValueError("`speed` and `density` must be > 0")
    m = model.n_modes
    b = aero.semi_chord
    s_est = complex(guess)
    v_ref = np.asarray(shape, complex) if shape is not None else None
    k = max(abs(s_est.imag) * b / speed, aero.k[0])
    k_new = k
    k_prev, f_prev = k, None
    for it in range(1, max_iterations + 1):
        lam, vec = scipy.linalg.eig(_pk_matrices(model, aero, speed, density, k))
        keep = np.nonzero(lam.imag >= -1e-9 * max(1.0, abs(s_est)))[0]
        for a in avoid:
            if keep.size > 1:
                keep = np.delete(keep, np.argmin(np.abs(lam[keep] - a)))
        dist = np.abs(lam[keep] - s_est) / max(abs(s_est), 1e-9)
        if v_ref is None:
            pick = keep[np.argmin(dist)]
        else:
            X = vec[:m, keep]
            mac = np.abs(v_ref.conj() @ X) ** 2 / (np.real(np.sum(X.conj() * X, axis=0)) * np.real(v_ref.conj() @ v_ref))
            near = mac >= mac.max() - 0.05
            pick = keep[np.nonzero(near)[0][np.argmin(dist[near])]]
        s_new = complex(lam[pick])
        v_new = vec[:m, pick]
        k_new = max(abs(s_new.imag) * b / speed, aero.k[0])
        s_est = s_new
        if abs(k_new - k) <= tol * max(k, 1e-2) + 1e-12:
            w = s_new.imag
            g = 2.0 * s_new.real / w if w > 1e-12 else np.inf * np.sign(s_new.real)
            return PkRoot(s_new, float(g), w / (2 * np.pi), k_new, it, v_new)
        # Plain substitution k <- k_new converges for most roots; where it cycles (strongly
        # coupled roots near flutter), switch to the secant method on f(k) = k_new(k) - k.
        f = k_new - k
        if it > 8 and f_prev is not None and f != f_prev:
            k_next = k - f * (k - k_prev) / (f - f_prev)
            if not np.isfinite(k_next) or k_next <= 0:
                k_next = 0.5 * (k + k_new)
        else:
            k_next = k_new
        k_prev, f_prev = k, f
        k = max(float(k_next), aero.k[0])
    raise ConvergenceError(
        f"p-k iteration did not converge at V = {speed:.4g} m/s (k = {k:.4g})",
        iterations=max_iterations,
        residual=abs(k_new - k),
    )


@dataclass(frozen=True)
class Branch:
    """One aeroelastic branch (it starts from natural mode ``mode``) over the speed sweep."""

    mode: int
    kind: str
    speed: FloatArray
    damping: FloatArray
    frequency_hz: FloatArray
    s: ComplexArray
    shapes: ComplexArray  # (nV, m) modal eigenvector of the branch at each speed


@dataclass(frozen=True)
class FlutterPoint:
    """The lowest speed where a branch's damping g crosses zero from below."""

    speed: float
    frequency_hz: float
    branch: int
    k: float


@dataclass(frozen=True)
class LinearFlutterResult:
    """Branches of the p-k sweep and the flutter point (None if no crossing in the range)."""

    branches: tuple[Branch, ...]
    flutter: FlutterPoint | None
    model: ModalModel
    density: float
    info: dict[str, float] = field(default_factory=dict)
    divergence_speed: float | None = None


def pk_sweep(
    model: ModalModel,
    aero: TabulatedGaf,
    speeds: FloatArray,
    density: float,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[Branch, ...]:
    """p-k roots of every branch at every speed (increasing), each branch continued from the last.

    The first speed starts from the natural modes (s = i omega_j, shape e_j); each later speed
    starts from the previous root and eigenvector of the same branch, so branches keep their
    identity through veering.
    """
    V = np.asarray(speeds, float)
    if V.ndim != 1 or V.size < 2 or np.any(np.diff(V) <= 0) or V[0] <= 0:
        raise ValueError("`speeds` must be at least two increasing speeds > 0")
    m = model.n_modes
    w0 = 2 * np.pi * model.frequencies_hz
    shapes_out = np.empty((m, V.size, m), complex)
    S = np.empty((m, V.size), complex)
    G = np.empty((m, V.size))
    F = np.empty((m, V.size))
    guess = 1j * w0
    shapes = np.eye(m, dtype=complex)
    for i, v in enumerate(V):
        roots = [pk_root(model, aero, float(v), density, guess[j], shapes[j]) for j in range(m)]
        roots = _separate(model, aero, float(v), density, roots, guess, shapes)
        for j, r in enumerate(roots):
            S[j, i], G[j, i], F[j, i] = r.s, r.g, r.frequency_hz
            shapes[j] = r.shape
            shapes_out[j, i] = r.shape
        guess = S[:, i].copy()
        if progress is not None:
            progress(i + 1, V.size)
    return tuple(
        Branch(j, model.kinds[j], V.copy(), G[j].copy(), F[j].copy(), S[j].copy(), shapes_out[j].copy())
        for j in range(m)
    )


#: two branches' roots closer than this (relative to |s|) are one root: both converged onto it
SAME_ROOT = 1e-6


def _mac(a: ComplexArray, b: ComplexArray) -> float:
    return float(np.abs(np.vdot(a, b)) ** 2 / (np.real(np.vdot(a, a)) * np.real(np.vdot(b, b))))


def _separate(model: ModalModel, aero: TabulatedGaf, speed: float, density: float, roots: list[PkRoot],
              guess: ComplexArray, shapes: ComplexArray) -> list[PkRoot]:
    """Each branch on a root of its own. Where two branches converged onto one root (a branch
    whose frequency comes close to another's is captured by it: the torsion branch of the
    Meng wing by the third flap branch near 21 Hz), the one that correlates less with its own
    shape at the last speed is solved again, leaving out the roots the others hold."""
    roots = list(roots)
    for _ in range(len(roots)):
        clash = next(((j, l) for j in range(len(roots)) for l in range(j + 1, len(roots))
                      if abs(roots[j].s - roots[l].s) <= SAME_ROOT * max(abs(roots[j].s), 1.0)), None)
        if clash is None:
            return roots
        j, l = clash
        lost = j if _mac(roots[j].shape, shapes[j]) < _mac(roots[l].shape, shapes[l]) else l
        held = tuple(r.s for n, r in enumerate(roots) if n != lost)
        roots[lost] = pk_root(model, aero, speed, density, guess[lost], shapes[lost], avoid=held)
    return roots


def find_flutter(
    model: ModalModel,
    aero: TabulatedGaf,
    branches: tuple[Branch, ...],
    density: float,
    xtol: float = 1e-4,
) -> FlutterPoint | None:
    """Refine the first zero crossing (g from < 0 to >= 0) of every branch; return the lowest.

    Between the bracketing sweep speeds the root is continued from the lower speed and the
    crossing found by Brent's method on g(V) (``xtol`` relative in speed).
    """
    best: FlutterPoint | None = None
    for br in branches:
        g = br.damping
        # A branch the air does not touch (e.g. in-plane bending with no in-plane aerodynamic
        # forces) stays neutral, g = 0 to round-off: |g| < G_NEUTRAL is not a crossing.
        # Roots whose reduced frequency lies beyond the tabulated range (above the lattice's
        # resolution) have extrapolated aerodynamics: a crossing there is not trusted.
        k_br = np.abs(br.s.imag) * aero.semi_chord / br.speed
        ok = np.isfinite(g) & (k_br <= aero.k[-1] * (1 + 1e-9))
        up = np.nonzero((g[:-1] < -G_NEUTRAL) & (g[1:] > G_NEUTRAL) & ok[:-1] & ok[1:])[0]
        if up.size == 0:
            continue
        i = int(up[0])
        lo, hi = float(br.speed[i]), float(br.speed[i + 1])
        start = complex(br.s[i])
        shape = br.shapes[i]

        def g_at(v: float, start: complex = start, shape: ComplexArray = shape) -> float:
            return pk_root(model, aero, v, density, start, shape).g

        try:
            vf = scipy.optimize.brentq(g_at, lo, hi, xtol=xtol * lo, rtol=1e-10)
        except ValueError:  # the continued branch jumped: keep the linear interpolation
            g0, g1 = br.damping[i], br.damping[i + 1]
            vf = lo - g0 * (hi - lo) / (g1 - g0)
        r = pk_root(model, aero, vf, density, start, shape)
        point = FlutterPoint(float(vf), r.frequency_hz, br.mode, r.k)
        if best is None or point.speed < best.speed:
            best = point
    return best


def divergence_speed(model: ModalModel, aero: GafProvider, density: float) -> float | None:
    """Static divergence speed in the modal basis: the lowest V with det(Km - q Q(0)) = 0.

    ``Km x = q Q(0) x`` is solved as a generalized eigenproblem for q; the lowest positive real q
    gives ``V_D = sqrt(2 q / rho)``. None if no positive real root (no divergence).
    """
    Q0 = np.real(aero.gaf(0.0)) if not isinstance(aero, TabulatedGaf) else aero.Q0
    lam = scipy.linalg.eigvals(Q0, model.stiffness)  # Q0 x = (1/q) Km x
    inv_q = lam[np.abs(lam.imag) <= 1e-9 * np.abs(lam).max()].real if lam.size else lam.real
    inv_q = inv_q[inv_q > 1e-14 * max(np.abs(lam).max(), 1e-300)]
    if inv_q.size == 0:
        return None
    q = 1.0 / inv_q.max()
    return float(np.sqrt(2.0 * q / density))


def linear_flutter(
    model: ModalModel,
    aero: GafProvider,
    speeds: FloatArray,
    density: float,
    k_grid: FloatArray | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> LinearFlutterResult:
    """V-g / V-f sweep by the p-k method and the flutter point.

    Args:
        model: the modal model (:func:`modal_model`). aero: the GAF provider (lattice or strips).
        speeds: (nV,) increasing free-stream speeds, m/s. density: air density, kg/m^3.
        k_grid: reduced frequencies to tabulate Q on; default covers every natural frequency over
            the speed range (k from 0.2 omega_min b / V_max to 2 omega_max b / V_min), capped at
            the provider's ``k_max`` (its resolution limit) if it has one: above it Q is held at
            its last tabulated value and flutter crossings there are ignored.
        progress: called with (done, total) after each speed.
    """
    V = np.asarray(speeds, float)
    if k_grid is None:
        w = 2 * np.pi * model.frequencies_hz
        b = aero.semi_chord
        k_lo = max(1e-4, 0.2 * w.min() * b / V.max())
        k_hi = min(2.0 * w.max() * b / V.min(), float(getattr(aero, "k_max", np.inf)))
        k_grid = np.geomspace(k_lo, max(k_hi, 4 * k_lo), 40)
    tab = aero if isinstance(aero, TabulatedGaf) else TabulatedGaf(aero, k_grid)
    branches = pk_sweep(model, tab, V, density, progress)
    flutter = find_flutter(model, tab, branches, density)
    return LinearFlutterResult(
        branches, flutter, model, density, {"k_min": float(tab.k[0]), "k_max": float(tab.k[-1]), "semi_chord": float(tab.semi_chord)},
        divergence_speed(model, tab, density),
    )


__all__ = [
    "Branch",
    "FlutterPoint",
    "GafProvider",
    "LinearFlutterResult",
    "ModalModel",
    "PkRoot",
    "TabulatedGaf",
    "divergence_speed",
    "find_flutter",
    "linear_flutter",
    "modal_model",
    "pk_root",
    "pk_sweep",
]
