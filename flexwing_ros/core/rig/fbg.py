"""Fibre Bragg grating (FBG) interrogator: spar surface strain -> Bragg wavelength -> strain.

The gratings are bonded on the faces of the steel spar (paper section 3.2, Figs. 8-9). A grating
at arc length ``s`` on the face at offset ``xi_G = (0, y, z)`` from the elastic axis (local frame G)
reads the axial strain of that surface fibre. With the strain-based kinematics of the beam
(``dR/ds = (1 + gamma1) G1 + ...``, ``dG_i/ds = K x G_i`` with ``K = k + kappa`` in G, the paper's
Eqs. 1-6) the tangent of the fibre is ``dR/ds + K x xi``, whose G1 component is

    eps_face = gamma1 + kappa2 * z - kappa3 * y                                   (1)

(to first order in the strains; the spar is 1.5 mm thick, so ``|kappa| h`` stays below 1e-3).
The flap faces ``flap+``/``flap-`` sit at ``z = +-h/2`` (h = 1.5 mm) and read ``gamma1 +- kappa2 h/2``;
the edge faces ``edge+``/``edge-`` sit at ``y = +-b/2`` (b = 35 mm) and read ``gamma1 -+ kappa3 b/2``.
The sign of the ``kappa3`` term follows from ``K x xi`` and is the one consistent with the
``kappa2`` term; docs/rig.md shows the derivation.

The Bragg wavelength of a grating (Kersey et al., J. Lightwave Technol. 15(8), 1997):

    lambda = lambda_0 (1 + (1 - p_e) eps + xi_T dT)                                (2)

with the effective photo-elastic constant ``p_e`` (about 0.22 for silica) and the thermal
sensitivity ``xi_T`` (thermo-optic plus the substrate's expansion seen through the bond). The
interrogator adds its noise, quantizes to its wavelength resolution, and inverts (2) assuming the
reference temperature, exactly as a real interrogator's strain channel does, so an uncompensated
temperature offset appears as an apparent strain.

Noise is drawn from ``numpy.random.default_rng([seed, scan])``: the same seed and scan index always
give the same sample, whatever the call history (replays and reruns are bit-identical).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from flexwing_ros.core import _backend
from flexwing_ros.core.rig._rng import IndexedRng, uint32_words, ziggurat_tables
from flexwing_ros.core.rig._rng import seeded_draws as _rng_draws
from flexwing_ros.core.rig.settings import FbgSettings

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: Face name -> (unit offset direction in G (y, z), which half-dimension it uses).
FACES: dict[str, tuple[float, float, str]] = {
    "flap+": (0.0, 1.0, "h"),
    "flap-": (0.0, -1.0, "h"),
    "edge+": (1.0, 0.0, "b"),
    "edge-": (-1.0, 0.0, "b"),
}
#: Short names accepted in configs.
FACE_ALIASES: dict[str, str] = {"flap": "flap+", "edge": "edge+"}

C_BAND_NM: tuple[float, float] = (1530.0, 1565.0)


def canonical_face(name: str) -> str:
    """Return the canonical face name (``flap`` -> ``flap+``, ``edge`` -> ``edge+``)."""
    face = FACE_ALIASES.get(name, name)
    if face not in FACES:
        raise ValueError(f"`faces`: unknown face {name!r}; expected one of {sorted(FACES) + sorted(FACE_ALIASES)}")
    return face


@dataclass(frozen=True)
class FbgState:
    """Explicit interrogator state: index and time of the next scan (s)."""

    scan: int = 0
    next_time: float = 0.0


@dataclass(frozen=True)
class FbgSample:
    """One interrogator scan. Arrays are (G,) for G gratings, ordered station-major then face."""

    stamp: float
    scan: int
    grating_ids: tuple[str, ...]
    stations: FloatArray
    faces: tuple[str, ...]
    nominal_wavelengths: FloatArray  # nm
    wavelengths: FloatArray  # nm, NaN where dropped out
    strains: FloatArray  # -, recovered by the interrogator, NaN where dropped out
    true_strains: FloatArray  # -, surface strain of the beam state (truth, for comparison)
    valid: NDArray[np.bool_]
    temperature: float  # degC assumed by the thermal compensation (the reference temperature)


@dataclass(frozen=True)
class GratingLayout:
    """Per-grating geometry derived from :class:`FbgSettings`, (G,) arrays."""

    stations: FloatArray
    faces: tuple[str, ...]
    y_face: FloatArray  # m, offset along G2
    z_face: FloatArray  # m, offset along G3
    channel: NDArray[np.int64]
    nominal_wavelengths: FloatArray  # nm
    ids: tuple[str, ...] = field(default=())


def bragg_wavelength(
    lambda0: FloatArray, strain: FloatArray, photoelastic: float, thermal_sensitivity: float, d_temperature: float
) -> FloatArray:
    """Bragg wavelength, Eq. (2): ``lambda0 (1 + (1 - p_e) eps + xi_T dT)`` (same units as lambda0)."""
    return lambda0 * (1.0 + (1.0 - photoelastic) * strain + thermal_sensitivity * d_temperature)


def strain_from_wavelength(lambda0: FloatArray, wavelength: FloatArray, photoelastic: float) -> FloatArray:
    """Invert Eq. (2) at the reference temperature: ``eps = (lambda/lambda0 - 1) / (1 - p_e)``."""
    return (wavelength / lambda0 - 1.0) / (1.0 - photoelastic)


def face_strains(strains: FloatArray, y_face: FloatArray, z_face: FloatArray) -> FloatArray:
    """Surface fibre strain, Eq. (1), of every element at every face offset.

    Args:
        strains: (N, 6) element strains [gamma1, gamma2, gamma3, kappa1, kappa2, kappa3], -, 1/m.
        y_face, z_face: (G,) face offsets along G2 and G3, m.

    Returns:
        (G, N) strain of the fibre at each face in each element.
    """
    g1 = strains[:, 0][None, :]
    return g1 + z_face[:, None] * strains[:, 4][None, :] - y_face[:, None] * strains[:, 5][None, :]


def gauge_weights(s_edges: FloatArray, centres: FloatArray, length: float) -> FloatArray:
    """Averaging weights of piecewise-constant element values over each grating's gauge length.

    Args:
        s_edges: (N+1,) element arc-length edges, m, increasing.
        centres: (G,) grating centres, m.
        length: gauge length, m (0 = point reading of the containing element).

    Returns:
        (G, N) weights, rows summing to 1.
    """
    s_edges = np.asarray(s_edges, dtype=float)
    if length <= 0.0:
        idx = np.clip(np.searchsorted(s_edges, centres, side="right") - 1, 0, s_edges.size - 2)
        w = np.zeros((centres.size, s_edges.size - 1))
        w[np.arange(centres.size), idx] = 1.0
        return w
    # A grating hanging over the root or tip is clipped to the beam.
    lo = np.clip(centres - 0.5 * length, s_edges[0], s_edges[-1])
    hi = np.clip(centres + 0.5 * length, s_edges[0], s_edges[-1])
    overlap = np.clip(
        np.minimum(hi[:, None], s_edges[None, 1:]) - np.maximum(lo[:, None], s_edges[None, :-1]), 0.0, None
    )
    return overlap / overlap.sum(axis=1, keepdims=True)


def build_layout(settings: FbgSettings) -> GratingLayout:
    """Expand stations x faces into gratings, assign wavelengths and check the spectra.

    Raises:
        ValueError: bad stations/faces, or two gratings on one fibre whose peaks could overlap when
            each is strained anywhere in +-strain_range.
    """
    stations = np.asarray(settings.stations, dtype=float)
    if stations.ndim != 1 or stations.size == 0 or np.any(stations < 0.0) or np.any(stations > 1.0):
        raise ValueError("`stations` must be a non-empty list of span fractions in [0, 1]")
    if not settings.faces:
        raise ValueError("`faces` must name at least one face")
    faces_c = [canonical_face(f) for f in settings.faces]
    if settings.strain_field not in ("element", "linear"):
        raise ValueError("`strain_field` must be 'element' or 'linear'")
    if settings.rate_hz <= 0.0 or settings.channels < 1:
        raise ValueError("`rate_hz` must be positive and `channels` at least 1")
    g_stations, g_faces, y, z, ids = [], [], [], [], []
    for st in stations:
        for face in faces_c:
            uy, uz, dim = FACES[face]
            half = 0.5 * (settings.thickness if dim == "h" else settings.width)
            g_stations.append(st)
            g_faces.append(face)
            y.append(uy * half)
            z.append(uz * half)
            ids.append(f"{face}_{st:.2f}")
    n = len(g_stations)
    channel = np.arange(n) % settings.channels
    lam0 = np.empty(n)
    if settings.nominal_wavelengths_nm:
        if len(settings.nominal_wavelengths_nm) != n:
            raise ValueError(f"`nominal_wavelengths_nm` needs {n} values (stations x faces), got {len(settings.nominal_wavelengths_nm)}")
        lam0[:] = settings.nominal_wavelengths_nm
    else:
        lo, hi = C_BAND_NM
        for c in range(settings.channels):
            members = np.flatnonzero(channel == c)
            spacing = (hi - lo) / max(members.size, 1)
            lam0[members] = lo + (np.arange(members.size) + 0.5) * spacing
    _check_spectra(lam0, channel, settings)
    return GratingLayout(
        stations=np.asarray(g_stations),
        faces=tuple(g_faces),
        y_face=np.asarray(y),
        z_face=np.asarray(z),
        channel=channel,
        nominal_wavelengths=lam0,
        ids=tuple(ids),
    )


def _check_spectra(lam0: FloatArray, channel: NDArray[np.int64], settings: FbgSettings) -> None:
    """Raise if two peaks on one fibre can meet within +-strain_range (plus thermal offset)."""
    swing = lam0 * ((1.0 - settings.photoelastic) * settings.strain_range + abs(settings.thermal_sensitivity * settings.temperature_offset))
    for c in np.unique(channel):
        members = np.flatnonzero(channel == c)
        order = members[np.argsort(lam0[members])]
        for a, b in zip(order[:-1], order[1:]):
            gap = (lam0[b] - swing[b]) - (lam0[a] + swing[a])
            if gap <= settings.spectral_width_nm:
                raise ValueError(
                    f"FBG spectra overlap on channel {c}: gratings {a} ({lam0[a]:.2f} nm) and {b} "
                    f"({lam0[b]:.2f} nm) come within {gap:.2f} nm (peak width {settings.spectral_width_nm} nm) "
                    f"at strain +-{settings.strain_range:.2e}; use more `channels`, fewer gratings or a smaller `strain_range`"
                )


def convert_numpy(
    lam0: FloatArray, strain: FloatArray, noise: FloatArray, uniform: FloatArray, photoelastic: float,
    thermal_sensitivity: float, d_temperature: float, sigma: float, quantum: float, dropout: float,
    lam: FloatArray, eps: FloatArray, valid: NDArray[np.bool_],
) -> None:
    """Wavelength, noise, quantization, dropout and inversion of one scan into lam, eps, valid
    (the numpy reference of the compiled kernel; the operations of :meth:`FbgInterrogator.measure_reference`
    in its order, so both round alike)."""
    x = bragg_wavelength(lam0, strain, photoelastic, thermal_sensitivity, d_temperature)
    x = x + sigma * noise
    if quantum > 0.0:
        x = np.round(x / quantum) * quantum
    valid[:] = uniform >= dropout
    lam[:] = np.where(valid, x, np.nan)
    eps[:] = strain_from_wavelength(lam0, lam, photoelastic)


if _backend.HAVE_NUMBA:

    @_backend.njit(cache=True, nogil=True)
    def _convert_nb(lam0, strain, noise, uniform, photoelastic, thermal_sensitivity, d_temperature, sigma,  # type: ignore[no-untyped-def]
                    quantum, dropout, lam, eps, valid):
        # element by element, the reference's operations in its order (np.rint is numpy's
        # round-half-to-even of np.round(x))
        for g in range(lam0.shape[0]):
            x = lam0[g] * (1.0 + (1.0 - photoelastic) * strain[g] + thermal_sensitivity * d_temperature)
            x = x + sigma * noise[g]
            if quantum > 0.0:
                x = np.rint(x / quantum) * quantum
            ok = uniform[g] >= dropout
            valid[g] = ok
            lam[g] = x if ok else np.nan
            eps[g] = (lam[g] / lam0[g] - 1.0) / (1.0 - photoelastic)

    _convert = _convert_nb

    @_backend.njit(cache=True, nogil=True)
    def _scan_nb(e0, e1, w, W, entropy, words, pcg, ki, wi, fi, r, inv_r, noise, uniform, true,  # type: ignore[no-untyped-def]
                 lam0, photoelastic, thermal_sensitivity, d_temperature, sigma, quantum, dropout, lam, eps, valid):
        # one whole scan: the strains interpolated to the scan instant (the node's e0 + w (e1 - e0)),
        # the gratings' surface strains (the map W, summed in column order: BLAS's W @ e to
        # round-off, which the 1 pm quantization hides), the scan's draws of default_rng([seed,
        # scan]) (normals, then uniforms) and the conversion
        for g in range(W.shape[0]):
            acc = 0.0
            for j in range(e1.shape[0]):
                if W[g, j] != 0.0:
                    acc += W[g, j] * (e0[j] + w * (e1[j] - e0[j]))
            true[g] = acc
        _rng_draws(entropy, words, pcg, ki, wi, fi, r, inv_r, noise, uniform)
        _convert_nb(lam0, true, noise, uniform, photoelastic, thermal_sensitivity, d_temperature, sigma, quantum,
                    dropout, lam, eps, valid)
else:  # pragma: no cover
    _convert = convert_numpy
    _scan_nb = None


class FbgInterrogator:
    """FBG array + interrogator: ``step(state, t, strains, s_edges) -> (state, FbgSample | None)``.

    Args:
        settings: the array and interrogator configuration.
        span: spar length L, m (stations are fractions of it, measured along the arc).
        reference: run the numpy reference of every step (the gauge average rebuilt per call, a
            fresh ``default_rng`` per scan) instead of the precomputed map and the compiled
            conversion; the two give the same scans (test/rig/test_rig_kernels.py).
    """

    def __init__(self, settings: FbgSettings, span: float, reference: bool = False) -> None:
        if span <= 0.0:
            raise ValueError("`span` must be positive")
        self.settings = settings
        self.span = float(span)
        self.layout = build_layout(settings)
        self.period = 1.0 / settings.rate_hz
        self.reference = reference
        self._rng = IndexedRng(settings.seed, numpy=reference)
        self._maps: dict[bytes, FloatArray] = {}
        st = settings
        # the conversion's constants, once: quantum (0 = none), noise scale in nm
        self._q = 1e-3 * st.resolution_pm if st.resolution_pm > 0.0 else 0.0
        self._sigma = 1e-3 * st.noise_pm
        # the one-kernel scan (scan_between): the seed's entropy words with the scan index last,
        # the draws' scratch and the ziggurat's tables; None where the kernel cannot draw
        self._tables = ziggurat_tables() if (_scan_nb is not None and not reference) else None
        self._entropy = np.array(uint32_words(int(st.seed)) + [0], dtype=np.uint64)
        self._words, self._pcg = np.empty(4, dtype=np.uint64), np.empty(4, dtype=np.uint64)
        self._scratch = np.empty((3, len(self.layout.ids)))  # noise, uniforms, surface strains

    def initial_state(self, t0: float = 0.0) -> FbgState:
        """State whose first scan is at ``t0``."""
        return FbgState(scan=0, next_time=t0)

    def surface_strains(self, strains: FloatArray, s_edges: FloatArray) -> FloatArray:
        """True strain read by each grating (gauge-averaged Eq. (1)), (G,).

        The reading is linear in the element strains (Eq. (1), the gauge weights or the linear
        field's interpolation and trapezoid are all fixed by the layout and the element edges), so
        it is one (G, 6N) matrix per set of edges, built once from the reference by unit strains.

        Args:
            strains: (N, 6) element strains in the project order, -, 1/m.
            s_edges: (N+1,) undeformed arc length of the element edges, m.
        """
        if self.reference:
            return self.surface_strains_reference(strains, s_edges)
        strains = np.asarray(strains, dtype=float)
        s_edges = np.asarray(s_edges, dtype=float)
        key = s_edges.tobytes()
        W = self._maps.get(key)
        if W is None:
            W = self.surface_strain_map(s_edges)
            self._maps[key] = W
        if strains.shape != (s_edges.size - 1, 6):
            raise ValueError("`strains` must be (N, 6) and `s_edges` (N+1,)")
        return W @ strains.ravel()

    def strain_map(self, s_edges: FloatArray) -> FloatArray:
        """The (G, 6N) map of :meth:`surface_strains` for these edges, built once and kept."""
        s_edges = np.asarray(s_edges, dtype=float)
        key = s_edges.tobytes()
        W = self._maps.get(key)
        if W is None:
            W = self._maps[key] = np.ascontiguousarray(self.surface_strain_map(s_edges))
        return W

    def scan_between(self, scan: int, e0: FloatArray, e1: FloatArray, w: float, W: FloatArray,
                     out: tuple[FloatArray, FloatArray, NDArray[np.bool_]] | None = None,
                     ) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]] | None:
        """The readings of scan ``scan`` of the strains ``e0 + w (e1 - e0)`` in one compiled call.

        Args:
            scan: the scan index (its draws are those of ``default_rng([seed, scan])``).
            e0, e1: (6N,) float64 flat element strains of two structural states. w: the weight.
            W: :meth:`strain_map` of the element edges.
            out: (G,) float64, float64 and bool C-contiguous arrays to write the readings into
                (views of a prepared message's buffer), instead of fresh ones.

        Returns:
            (wavelengths nm, strains, valid), each (G,) and fresh, as :meth:`measure` gives them
            for ``surface_strains(e0 + w (e1 - e0))`` (the surface strains to round-off: the map
            is summed in column order, not by BLAS); None where the kernel is not available (no
            numba, the reference, a scan index past 2^32 - 1): use :meth:`step` then.
        """
        tab = self._tables
        if tab is None or not 0 <= scan <= 0xFFFFFFFF:
            return None
        st, g = self.settings, W.shape[0]
        self._entropy[-1] = scan
        lam, eps, valid = (np.empty(g), np.empty(g), np.empty(g, dtype=np.bool_)) if out is None else out
        noise, uniform, true = self._scratch
        _scan_nb(e0, e1, float(w), W, self._entropy, self._words, self._pcg, tab[0], tab[1], tab[2], tab[3], tab[4],
                 noise, uniform, true, self.layout.nominal_wavelengths, st.photoelastic, st.thermal_sensitivity,
                 float(st.temperature_offset), self._sigma, self._q, st.dropout_probability, lam, eps, valid)
        return lam, eps, valid

    def surface_strain_map(self, s_edges: FloatArray) -> FloatArray:
        """(G, 6N) matrix of :meth:`surface_strains` for these element edges (from the reference)."""
        s_edges = np.asarray(s_edges, dtype=float)
        n6 = 6 * (s_edges.size - 1)
        unit = np.eye(n6)
        return np.column_stack([self.surface_strains_reference(unit[j].reshape(-1, 6), s_edges) for j in range(n6)])

    def surface_strains_reference(self, strains: FloatArray, s_edges: FloatArray) -> FloatArray:
        """:meth:`surface_strains` evaluated afresh (the numpy reference)."""
        strains = np.asarray(strains, dtype=float)
        s_edges = np.asarray(s_edges, dtype=float)
        if strains.ndim != 2 or strains.shape[1] != 6 or s_edges.shape != (strains.shape[0] + 1,):
            raise ValueError("`strains` must be (N, 6) and `s_edges` (N+1,)")
        lay = self.layout
        per_element = face_strains(strains, lay.y_face, lay.z_face)
        centres = lay.stations * self.span
        if self.settings.strain_field == "element":
            w = gauge_weights(s_edges, centres, self.settings.grating_length)
            return np.sum(w * per_element, axis=1)
        mid = 0.5 * (s_edges[1:] + s_edges[:-1])
        if mid.size > 1:
            # Extend linearly to the root and tip edges with the end slopes (np.interp would clamp).
            lo = per_element[:, :1] + (s_edges[0] - mid[0]) * (per_element[:, 1:2] - per_element[:, :1]) / (mid[1] - mid[0])
            hi = per_element[:, -1:] + (s_edges[-1] - mid[-1]) * (per_element[:, -1:] - per_element[:, -2:-1]) / (mid[-1] - mid[-2])
            mid = np.concatenate([[s_edges[0]], mid, [s_edges[-1]]])
            per_element = np.concatenate([lo, per_element, hi], axis=1)
        # Gauge average of the piecewise-linear field by 21-point trapezoid across the gauge
        # (exact for a line, error below (L_g/20)^2 |eps''| / 8 at a midpoint knot).
        offs = np.linspace(-0.5, 0.5, 21) * self.settings.grating_length
        pts = np.clip(centres[:, None] + offs[None, :], s_edges[0], s_edges[-1])
        vals = np.array([np.interp(pts[g], mid, per_element[g]) for g in range(centres.size)])
        return np.trapezoid(vals, axis=1) / (offs.size - 1)

    def measure(self, scan: int, t: float, true_strain: FloatArray) -> FbgSample:
        """Turn true grating strains into one scan (noise from ``default_rng([seed, scan])``)."""
        if self.reference:
            return self.measure_reference(scan, t, true_strain)
        st, lay = self.settings, self.layout
        true_strain = np.asarray(true_strain, dtype=float)
        rng = self._rng(scan)
        g = true_strain.size
        noise = rng.standard_normal(g)  # the reference's draws, in its order
        uniform = rng.random(g)
        lam = np.empty(g)
        eps = np.empty(g)
        valid = np.empty(g, dtype=np.bool_)
        _convert(lay.nominal_wavelengths, true_strain, noise, uniform, st.photoelastic, st.thermal_sensitivity,
                 float(st.temperature_offset), self._sigma, self._q, st.dropout_probability, lam, eps, valid)
        return self._sample(scan, t, lam, eps, true_strain, valid)

    def measure_reference(self, scan: int, t: float, true_strain: FloatArray) -> FbgSample:
        """:meth:`measure` in numpy with a fresh ``default_rng([seed, scan])`` (the reference)."""
        st, lay = self.settings, self.layout
        rng = np.random.default_rng([st.seed, scan])
        lam = bragg_wavelength(lay.nominal_wavelengths, true_strain, st.photoelastic, st.thermal_sensitivity, st.temperature_offset)
        lam = lam + 1e-3 * st.noise_pm * rng.standard_normal(lam.size)
        if st.resolution_pm > 0.0:
            q = 1e-3 * st.resolution_pm
            lam = np.round(lam / q) * q
        valid = rng.random(lam.size) >= st.dropout_probability
        lam = np.where(valid, lam, np.nan)
        eps = strain_from_wavelength(lay.nominal_wavelengths, lam, st.photoelastic)
        return self._sample(scan, t, lam, eps, np.asarray(true_strain, dtype=float), valid)

    def _sample(self, scan: int, t: float, lam: FloatArray, eps: FloatArray, true_strain: FloatArray,
                valid: np.ndarray) -> FbgSample:
        """The scan's sample: its readings with the layout and settings every scan shares."""
        lay = self.layout
        return FbgSample(
            stamp=t, scan=scan, grating_ids=lay.ids, stations=lay.stations, faces=lay.faces,
            nominal_wavelengths=lay.nominal_wavelengths, wavelengths=lam, strains=eps,
            true_strains=true_strain, valid=valid, temperature=self.settings.reference_temperature_c,
        )

    def step(
        self, state: FbgState, t: float, strains: FloatArray, s_edges: FloatArray
    ) -> tuple[FbgState, FbgSample | None]:
        """Scan if one is due at ``t`` (sample-and-hold of the beam state given), else return None.

        A scan is due when ``t >= next_time`` (to 1e-9 of a period); scans missed because the
        caller's step is longer than the scan period are skipped, not bunched.
        """
        if t < state.next_time - 1e-9 * self.period:
            return state, None
        sample = self.measure(state.scan, t, self.surface_strains(strains, s_edges))
        k = np.floor((t - state.next_time) / self.period + 1e-9) + 1.0
        return FbgState(scan=state.scan + 1, next_time=state.next_time + k * self.period), sample


__all__ = [
    "FACES",
    "FbgInterrogator",
    "FbgSample",
    "FbgSettings",
    "FbgState",
    "GratingLayout",
    "bragg_wavelength",
    "build_layout",
    "canonical_face",
    "face_strains",
    "gauge_weights",
    "strain_from_wavelength",
]
