"""SDT accuracy study: the computation behind docs/sdt.md, and its rendering from the results.

``flexwing analyze sdt-study [--out docs/sdt.md] [--json FILE] [--quick]`` runs it
(:mod:`flexwing_ros.commands.analyze_sdt_study`).

Static truths are cantilever elastica (tip load, and an elliptic, lift-like distributed load),
computed by shooting (:mod:`flexwing_ros.analysis.elastica`) for the spar of a config's
``wing.spar`` section and ``wing.span`` (:meth:`Spar.from_config`; the paper's: L = 0.9 m,
EI = E b h^3 / 12 = 2.07 N m^2, h = 1.5 mm). Each truth is read by the FBG model (noise and 1 pm quantization,
seeded) and rebuilt by every SDT method; errors are against the exact shape. The time-series path
(:func:`series_study`) takes any history of truth shapes and grating strains; it is exercised here
on a quasi-static surrogate, and the coupled gust case (:mod:`flexwing_ros.campaign.sdt_gust`) runs
the tunnel graph. :func:`run_study` returns a :class:`SdtStudyResults`; :func:`render_markdown`
and :func:`write_figures` read nothing else.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flexwing_ros.analysis.elastica import Elastica, elastica_shape, elliptic_resultant, scaled_to_tip_deflection
from flexwing_ros.config import Config
from flexwing_ros.core.rig.compare import RunMetrics, compare_run
from flexwing_ros.core.rig.fbg import FbgInterrogator, FbgSettings
from flexwing_ros.core.rig.sdt import METHODS, SdtSettings, ShapeSensing, integrate_rod

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

PAPER_STATIONS = (0.1, 0.3, 0.5, 0.7, 0.9)
LOADS = ("tip", "elliptic")


@dataclass(frozen=True)
class Spar:
    """The instrumented spar: its length (m), flap stiffness EI (N m^2) and thickness (m)."""

    span: float
    ei: float
    thickness: float

    @classmethod
    def from_config(cls, cfg: Config) -> Spar:
        """The spar of ``cfg.wing.spar`` (a rectangular strip: EI = E b h^3 / 12) over ``cfg.wing.span``."""
        sp = cfg.wing.spar
        return cls(cfg.wing.span, sp.youngs_modulus * sp.width * sp.thickness**3 / 12.0, sp.thickness)


@dataclass(frozen=True)
class SurrogateCase:
    """Section F's quasi-static gust: elliptic load ``q0 (1 + amplitude sin 2 pi f t)`` read by the FBG."""

    mean_fraction: float = 0.15  # tip deflection / span of the mean load
    amplitude: float = 0.3  # of the load
    frequency_hz: float = 2.0
    rate_hz: float = 500.0  # FBG scan rate
    periods: float = 2.0
    noise_pm: float = 1.0


@dataclass
class SdtStudyResults:
    """Everything the study computed; the report and the figures are rendered from this alone.

    The row lists hold one mapping per table cell group (keys as in :func:`static_errors`, plus
    the grid values); ``figures`` holds the arrays of the two figures; ``gust`` is section G
    (:func:`flexwing_ros.campaign.sdt_gust.gust_case_study`), or None when it was not run.
    """

    spar: Spar
    seeds: int
    gratings: list[dict[str, Any]]
    deflection: list[dict[str, Any]]
    noise: list[dict[str, Any]]
    layouts: list[dict[str, Any]]
    discretization: list[dict[str, Any]]
    surrogate: list[dict[str, Any]]
    surrogate_case: SurrogateCase = field(default_factory=SurrogateCase)
    figures: dict[str, Any] = field(default_factory=dict)
    elapsed_s: float = 0.0
    gust: dict[str, Any] | None = None

    def to_json(self) -> dict[str, Any]:
        """The results as a JSON document (the figure arrays left out)."""
        doc: dict[str, Any] = {"span": self.spar.span, "ei": self.spar.ei, "thickness": self.spar.thickness, "seeds": self.seeds,
                               "gratings": self.gratings, "deflection": self.deflection, "noise": self.noise,
                               "layouts": self.layouts, "discretization": self.discretization, "surrogate": self.surrogate,
                               "elapsed_s": self.elapsed_s}
        if self.gust is not None:
            doc["gust"] = self.gust
        return doc


def midpoint_layout(n: int) -> tuple[float, ...]:
    """n stations at the centres of n equal span intervals (n = 5: the paper's layout)."""
    return tuple((np.arange(n) + 0.5) / n)


def root_clustered_layout(n: int) -> tuple[float, ...]:
    """n stations clustered toward the root, ``1 - cos(pi/2 (i + 1/2)/n)``, where strain matters most."""
    return tuple(1.0 - np.cos(0.5 * np.pi * (np.arange(n) + 0.5) / n))


def fbg_for(span: float, stations: tuple[float, ...], noise_pm: float, resolution_pm: float = 1.0) -> FbgInterrogator:
    """An interrogator for the layout, with enough fibres for the spectra (5 gratings per fibre)."""
    st = FbgSettings(strain_field="element", stations=stations, noise_pm=noise_pm, resolution_pm=resolution_pm, channels=max(1, math.ceil(len(stations) / 5)))
    return FbgInterrogator(st, span)


def static_errors(
    shape: Elastica, span: float, stations: tuple[float, ...], method: str, noise_pm: float, seeds: int, out: int = 20
) -> dict[str, float]:
    """SDT errors of one static shape, in % of the true tip deflection.

    Returns ``tip_bias`` (noise-free signed tip Uz error, no quantization), ``tip_rms`` (RMS over
    ``seeds`` noisy scans with 1 pm quantization), ``max_station`` (noise-free largest |Uz| error
    along the span) and ``tip_ux`` (noise-free tip Ux error).
    """
    fbg = fbg_for(span, stations, noise_pm)
    lay = fbg.layout
    sdt = ShapeSensing(SdtSettings(method=method, output_stations=out), span, lay.stations, lay.y_face, lay.z_face)
    true_strain = shape.at(lay.stations * span)["kappa2"] * lay.z_face
    truth = shape.at(sdt.out * span)["displacement"]
    uz = truth[-1, 2]
    clean = sdt.reconstruct(true_strain)
    err = clean.displacements - truth
    noisy = np.array([sdt.reconstruct(fbg.measure(k, 0.0, true_strain).strains).displacements[-1, 2] for k in range(seeds)])
    return {
        "tip_bias": 100.0 * err[-1, 2] / uz,
        "tip_rms": 100.0 * float(np.sqrt(np.mean((noisy - truth[-1, 2]) ** 2))) / uz,
        "max_station": 100.0 * float(np.max(np.abs(err[:, 2]))) / uz,
        "tip_ux": 100.0 * err[-1, 0] / uz,
    }


def series_study(
    t: FloatArray,
    truth_displacements: FloatArray,
    grating_strains: FloatArray,
    stations: FloatArray,
    y_face: FloatArray,
    z_face: FloatArray,
    method: str,
    output_stations: FloatArray,
    component: int = 2,
    *,
    span: float,
) -> tuple[RunMetrics, FloatArray]:
    """SDT of a time series against its truth: the entry point for the gust case.

    Args:
        t: (T,) uniform sample times, s.
        truth_displacements: (T, K, 3) true displacements at ``output_stations`` (K,), m, frame B.
        grating_strains: (T, G) measured strains (NaN for dropouts), one row per scan.
        stations, y_face, z_face: (G,) the grating layout (see fbg.build_layout).
        method: SDT method. component: 0 Ux, 1 Uy, 2 Uz for the metrics. span: spar length, m.

    Returns:
        (metrics of the chosen component, reconstructed displacements (T, K, 3)).
    """
    sdt = ShapeSensing(SdtSettings(method=method, output_stations=tuple(output_stations)), span, stations, y_face, z_face)
    rec = np.array([sdt.reconstruct(row).displacements for row in grating_strains])
    return compare_run(t, truth_displacements[:, :, component], rec[:, :, component]), rec


def quasi_static_gust(
    spar: Spar, mean_fraction: float = 0.15, amplitude: float = 0.3, frequency: float = 2.0, rate: float = 500.0, periods: float = 2.0
) -> tuple[FloatArray, list[Elastica], FloatArray]:
    """A surrogate gust history: elliptic load ``q0 (1 + amplitude sin 2 pi f t)`` applied quasi-statically."""
    _, q_mean = scaled_to_tip_deflection(spar.span, spar.ei, mean_fraction, "elliptic")
    t = np.arange(0.0, periods / frequency, 1.0 / rate)
    q = q_mean * (1.0 + amplitude * np.sin(2.0 * np.pi * frequency * t))
    shapes, k0 = [], None
    for qi in q:
        shp = elastica_shape(spar.span, spar.ei, load=elliptic_resultant(qi, spar.span), k0_guess=k0)
        k0 = float(shp.at(0.0)["kappa2"][0])
        shapes.append(shp)
    return t, shapes, q


def run_study(spar: Spar, quick: bool = False) -> SdtStudyResults:
    """Run sections A-F of the study for ``spar``; ``quick`` thins the grids (for tests)."""
    t0 = time.perf_counter()
    L = spar.span
    seeds = 4 if quick else 40
    ns = (3, 5) if quick else tuple(range(3, 16))
    fractions = (0.05, 0.20) if quick else (0.05, 0.10, 0.15, 0.20, 0.25)
    noises = (0.0, 1.0) if quick else (0.0, 0.5, 1.0, 2.0, 5.0, 10.0)
    shapes = {(kind, f): scaled_to_tip_deflection(L, spar.ei, f, kind)[0] for kind in LOADS for f in set(fractions) | {0.20}}

    # A. number of gratings (midpoint layouts), 20 % deflection, 1 pm noise.
    gratings = [
        {"kind": kind, "n": n, "method": m, **static_errors(shapes[(kind, 0.20)], L, midpoint_layout(n), m, 1.0, seeds)}
        for kind in LOADS for n in ns for m in METHODS
    ]
    # B. deflection, paper layout, 1 pm noise.
    deflection = [
        {"kind": kind, "fraction": f, "method": m, **static_errors(shapes[(kind, f)], L, PAPER_STATIONS, m, 1.0, seeds)}
        for kind in LOADS for f in fractions for m in METHODS
    ]
    # C. noise level, paper layout, 20 % elliptic.
    noise = [
        {"noise_pm": nz, "method": m, **static_errors(shapes[("elliptic", 0.20)], L, PAPER_STATIONS, m, nz, seeds)}
        for nz in noises for m in METHODS
    ]
    # D. layouts with five gratings.
    layouts = {"paper [0.1..0.9]": PAPER_STATIONS, "root-clustered": root_clustered_layout(5), "uniform [0.05..0.85]": tuple(np.arange(5) * 0.2 + 0.05)}
    layout_rows = [
        {"layout": name, "stations": list(st), "kind": kind, "method": m, **static_errors(shapes[(kind, 0.20)], L, st, m, 1.0, seeds)}
        for name, st in layouts.items() for kind in LOADS for m in METHODS
    ]
    # E. the FBG reading a discretized beam (constant-strain elements), noise-free.
    discretization = discretization_study(shapes[("elliptic", 0.20)], L, (16, 32) if quick else (16, 25, 32, 64))
    # F. quasi-static surrogate of the gust case through the time-series path.
    case = SurrogateCase(rate_hz=100.0, periods=1.0) if quick else SurrogateCase()
    surrogate, series = surrogate_study(spar, case)
    shape = shapes[("elliptic", 0.20)]
    lay = fbg_for(L, PAPER_STATIONS, 0.0).layout
    eps = shape.at(lay.stations * L)["kappa2"] * lay.z_face
    span_fig: dict[str, Any] = {"stations": np.linspace(0.0, 1.0, 41)}
    span_fig["truth"] = shape.at(span_fig["stations"] * L)["displacement"]
    for m in METHODS:
        sdt = ShapeSensing(SdtSettings(method=m, output_stations=tuple(span_fig["stations"])), L, lay.stations, lay.y_face, lay.z_face)
        span_fig[m] = sdt.reconstruct(eps).displacements
    return SdtStudyResults(
        spar=spar, seeds=seeds, gratings=gratings, deflection=deflection, noise=noise, layouts=layout_rows,
        discretization=discretization, surrogate=surrogate, surrogate_case=case, figures={"span": span_fig, "series": series},
        elapsed_s=time.perf_counter() - t0,
    )


def discretization_study(shape: Elastica, span: float, elements: tuple[int, ...]) -> list[dict[str, Any]]:
    """Tip error (%) when the gratings read a beam of N constant-strain elements (paper layout)."""
    rows = []
    uz = shape.at(span)["displacement"][0, 2]
    for n in elements:
        edges = np.linspace(0.0, span, n + 1)
        fine = np.linspace(0.0, span, 40 * n + 1)
        kf = shape.at(fine)["kappa2"]
        kel = np.add.reduceat(0.5 * (kf[1:] + kf[:-1]) * np.diff(fine), np.arange(0, 40 * n, 40)) / (span / n)
        strains = np.zeros((n, 6))
        strains[:, 4] = kel
        # The beam's own shape: its piecewise-constant curvature integrated exactly (what the
        # coupled solver reports as truth).
        kseg = np.zeros((n, 3))
        kseg[:, 1] = kel
        uz_beam = integrate_rod(kseg, np.diff(edges))[0][-1, 2]
        for strain_field in ("element", "linear"):
            fbg = FbgInterrogator(FbgSettings(noise_pm=0.0, resolution_pm=0.0, strain_field=strain_field), span)
            lay = fbg.layout
            eps = fbg.surface_strains(strains, edges)
            for m in METHODS:
                sdt = ShapeSensing(SdtSettings(method=m, output_stations=(1.0,)), span, lay.stations, lay.y_face, lay.z_face)
                got = sdt.reconstruct(eps).displacements[0, 2]
                rows.append({"elements": n, "strain_field": strain_field, "method": m, "tip_bias": 100.0 * (got / uz - 1.0), "tip_bias_vs_beam": 100.0 * (got / uz_beam - 1.0), "beam_vs_elastica": 100.0 * (uz_beam / uz - 1.0)})
    return rows


def surrogate_study(spar: Spar, case: SurrogateCase) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Quasi-static elliptic-load oscillation read by the FBG through :func:`series_study`."""
    L = spar.span
    t, shapes, _ = quasi_static_gust(spar, case.mean_fraction, case.amplitude, case.frequency_hz, case.rate_hz, case.periods)
    fbg = fbg_for(L, PAPER_STATIONS, case.noise_pm)
    lay = fbg.layout
    out = np.array([0.25, 0.5, 0.75, 1.0])
    truth = np.array([s.at(out * L)["displacement"] for s in shapes])
    strains = np.array([fbg.measure(k, t[k], s.at(lay.stations * L)["kappa2"] * lay.z_face).strains for k, s in enumerate(shapes)])
    rows = []
    series: dict[str, Any] = {"t": t, "truth": truth[:, -1, 2]}
    for m in METHODS:
        met, rec = series_study(t, truth, strains, lay.stations, lay.y_face, lay.z_face, m, out, span=L)
        series[m] = rec[:, -1, 2]
        rows.append({
            "method": m,
            "tip_rms_pct_of_peak": 100.0 * met.tip_rms_fraction,
            "tip_rms_pct_of_amplitude": 100.0 * met.tip_rms_fraction_of_amplitude,
            "tip_max_error_mm": 1e3 * met.tip_max_error,
            "peak_truth_mm": 1e3 * met.peak_truth,
            "amplitude_mm": 1e3 * met.oscillation_amplitude,
            "phase_lag_ms": 1e3 * met.phase_lag,
            "station_rms_mm": (1e3 * met.station_rms_errors).tolist(),
        })
    return rows, series


# ------------------------------------------------------------------------------------------------
def _table(rows: list[dict[str, Any]], key: str, keys: list[str], value: str, fmt: str = "{:+.3f}") -> str:
    """Pivot rows into a markdown table: one line per distinct ``keys`` tuple, one column per method."""
    lines = ["| " + " | ".join(keys) + " | " + " | ".join(METHODS) + " |", "|" + "---|" * (len(keys) + len(METHODS))]
    seen: dict[tuple, dict[str, float]] = {}
    for r in rows:
        seen.setdefault(tuple(r[k] for k in keys), {})[r[key]] = r[value]
    for k, v in seen.items():
        lines.append("| " + " | ".join(str(x) for x in k) + " | " + " | ".join(fmt.format(v[m]) for m in METHODS) + " |")
    return "\n".join(lines)


def render_markdown(res: SdtStudyResults) -> str:
    """docs/sdt.md from the study results (and nothing else)."""
    s = []
    s.append("# SDT accuracy study\n")
    s.append("<!-- Generated by `flexwing analyze sdt-study`; do not edit by hand. -->\n")
    s.append("Regenerate with `flexwing analyze sdt-study [--json FILE] [--plots DIR]` (about a minute; "
             "`--plots` writes `sdt_span.png`, SDT against the elastica along the span, and `sdt_time.png`, the surrogate "
             "time series of section F).\n")
    s.append(
        f"Spar of the paper (section 3.1; the config's `wing.spar` and `wing.span`): L = {res.spar.span} m, EI = {res.spar.ei:.4g} N m^2, h = {1e3 * res.spar.thickness:g} mm, "
        "flap gratings on the +Z face. Truths: the exact cantilever elastica (shooting, checked against Bisshopp & Drucker) "
        "under a dead tip force (`tip`) and under a dead elliptic distributed load (`elliptic`, lift-like). "
        "Methods (see `flexwing_ros/core/rig/sdt.py`): `curvature` = cubic not-a-knot spline of curvature with a zero-moment tip "
        "knot, exact nonlinear integration; `curvature_linear` = the same with piecewise-linear curvature; `ko` = Ko's "
        "displacement transfer functions (linear strain between stations, small-deflection integration). "
        "All errors in **% of the true tip deflection Uz**. `bias` = noise-free; `rms` = RMS over "
        f"{res.seeds} seeded scans with the given wavelength noise plus 1 pm quantization.\n"
    )
    s.append("## A. Number of gratings (midpoint layouts (i + 1/2)/n; n = 5 is the paper's), 20 % deflection\n")
    for kind in LOADS:
        rows = [r for r in res.gratings if r["kind"] == kind]
        s.append(f"### {kind} load: noise-free tip bias (%)\n\n" + _table(rows, "method", ["n"], "tip_bias") + "\n")
        s.append(f"### {kind} load: tip RMS error with 1 pm noise (%)\n\n" + _table(rows, "method", ["n"], "tip_rms", "{:.3f}") + "\n")
        s.append(f"### {kind} load: largest Uz error along the span, noise-free (%)\n\n" + _table(rows, "method", ["n"], "max_station", "{:.3f}") + "\n")
    s.append("## B. Deflection (paper layout)\n")
    for kind in LOADS:
        rows = [r for r in res.deflection if r["kind"] == kind]
        s.append(f"### {kind} load: noise-free tip bias (%) vs tip deflection / span\n\n" + _table(rows, "method", ["fraction"], "tip_bias") + "\n")
        s.append(f"### {kind} load: tip Ux (shortening) error, noise-free (%)\n\n" + _table(rows, "method", ["fraction"], "tip_ux") + "\n")
        s.append(f"### {kind} load: tip RMS error with 1 pm noise (%)\n\n" + _table(rows, "method", ["fraction"], "tip_rms", "{:.3f}") + "\n")
    s.append("## C. Noise level (paper layout, elliptic load, 20 % deflection): tip RMS error (%)\n\n" + _table(res.noise, "method", ["noise_pm"], "tip_rms", "{:.3f}") + "\n")
    s.append("## D. Layouts of five gratings, 20 % deflection\n")
    s.append("### noise-free tip bias (%)\n\n" + _table(res.layouts, "method", ["layout", "kind"], "tip_bias") + "\n")
    s.append("### tip RMS error with 1 pm noise (%)\n\n" + _table(res.layouts, "method", ["layout", "kind"], "tip_rms", "{:.3f}") + "\n")
    s.append(
        "## E. Gratings reading a discretized beam (constant-strain elements), elliptic 20 %, noise-free: tip bias (%)\n\n"
        "`element`: a grating reads the element under it (gauge-averaged across edges), the beam's own strain field; "
        "`linear`: element strains interpolated linearly between element midpoints (FbgSettings.strain_field).\n\n"
        + _table(res.discretization, "method", ["elements", "strain_field"], "tip_bias") + "\n\n"
        "The same against the discretized beam's own tip deflection (its piecewise-constant curvature integrated "
        "exactly: the truth the coupled solver reports), and that beam's own error against the elastica:\n\n"
        + _table(res.discretization, "method", ["elements", "strain_field"], "tip_bias_vs_beam") + "\n\n"
        + "| elements | beam vs elastica (%) |\n|---|---|\n"
        + "\n".join(f"| {r['elements']} | {r['beam_vs_elastica']:+.3f} |" for r in res.discretization if r["strain_field"] == "element" and r["method"] == METHODS[0])
        + "\n"
    )
    s.append("## F. Time series: quasi-static surrogate of the gust case\n")
    sc = res.surrogate_case
    s.append(
        f"Elliptic load oscillating +-{_pct(sc.amplitude)} % about the {_pct(sc.mean_fraction)} %-deflection level at "
        f"{sc.frequency_hz:g} Hz, applied quasi-statically (a sequence of exact elastica, no dynamics), FBG at "
        f"{sc.rate_hz:g} Hz with {sc.noise_pm:g} pm noise, through `series_study` (the path the gust case takes).\n\n"
        "| method | tip RMS % of peak | tip RMS % of amplitude | max error mm | peak mm | amplitude mm | lag ms |\n|---|---|---|---|---|---|---|"
    )
    for r in res.surrogate:
        s.append(f"| {r['method']} | {r['tip_rms_pct_of_peak']:.3f} | {r['tip_rms_pct_of_amplitude']:.3f} | {r['tip_max_error_mm']:.3f} | {r['peak_truth_mm']:.1f} | {r['amplitude_mm']:.1f} | {r['phase_lag_ms']:+.3f} |")
    s.append("")
    from flexwing_ros.campaign.sdt_gust import render_gust_section

    s.append(render_gust_section(res.gust))
    s.append(recommendation(res))
    s.append(f"\n_Study time: {res.elapsed_s:.0f} s._\n")
    return "\n".join(s)


@dataclass(frozen=True)
class RecommendationFigures:
    """The numbers the recommendation paragraph rests on, each taken from the study's rows."""

    top_fraction: float  # largest deflection of table B (fraction of span)
    curvature_bias: float  # curvature, elliptic load, top_fraction: noise-free tip bias, %
    ko_bias: float  # ko, the same case
    ko_ux: tuple[float, float]  # ko, tip load: tip Ux error at the two largest deflections, %
    ko_ux_fractions: tuple[float, float]  # those two deflections
    linear_tip_bias: float  # curvature_linear, tip load, top_fraction: tip bias, %
    linear_elliptic_bias: float  # curvature_linear, elliptic load, top_fraction: tip bias, %
    rms_1pm: float  # curvature, 1 pm noise, 20 % elliptic: tip RMS, %
    small_fraction: float  # smallest deflection of table B
    rms_small: float  # curvature, elliptic, small_fraction: tip RMS, %
    top_noise_pm: float  # largest noise of table C
    rms_top_noise: float  # curvature at top_noise_pm: tip RMS, %
    layout_rms: dict[str, float]  # curvature, elliptic, by five-grating layout: tip RMS, %
    element_bias: tuple[float, float]  # min, max curvature tip bias, element strain field, %
    linear_bias: tuple[float, float]  # the same, linear strain field
    elements: tuple[int, int]  # min, max elements of table E
    element_vs_beam: float  # curvature at the fewest elements, element field: bias against the beam, %
    linear_vs_beam: float  # the same, linear field


def recommendation_figures(res: SdtStudyResults) -> RecommendationFigures:
    """Pick the recommendation's numbers out of the results."""
    def pick(rows: list[dict[str, Any]], **kw: Any) -> dict[str, Any]:
        return next(r for r in rows if all(r[k] == v for k, v in kw.items()))

    fractions = sorted({r["fraction"] for r in res.deflection})
    top, small = fractions[-1], fractions[0]
    two = (fractions[-2], fractions[-1]) if len(fractions) > 1 else (top, top)
    top_noise = max(r["noise_pm"] for r in res.noise)
    disc = [r for r in res.discretization if r["method"] == "curvature"]
    el = [r["tip_bias"] for r in disc if r["strain_field"] == "element"]
    li = [r["tip_bias"] for r in disc if r["strain_field"] == "linear"]
    n_el = [r["elements"] for r in disc if r["strain_field"] == "element"]
    return RecommendationFigures(
        top_fraction=top,
        curvature_bias=pick(res.deflection, kind="elliptic", fraction=top, method="curvature")["tip_bias"],
        ko_bias=pick(res.deflection, kind="elliptic", fraction=top, method="ko")["tip_bias"],
        ko_ux=tuple(pick(res.deflection, kind="tip", fraction=f, method="ko")["tip_ux"] for f in two),  # type: ignore[arg-type]
        ko_ux_fractions=two,
        linear_tip_bias=pick(res.deflection, kind="tip", fraction=top, method="curvature_linear")["tip_bias"],
        linear_elliptic_bias=pick(res.deflection, kind="elliptic", fraction=top, method="curvature_linear")["tip_bias"],
        rms_1pm=pick(res.noise, noise_pm=1.0, method="curvature")["tip_rms"],
        small_fraction=small,
        rms_small=pick(res.deflection, kind="elliptic", fraction=small, method="curvature")["tip_rms"],
        top_noise_pm=top_noise,
        rms_top_noise=pick(res.noise, noise_pm=top_noise, method="curvature")["tip_rms"],
        layout_rms={r["layout"]: r["tip_rms"] for r in res.layouts if r["kind"] == "elliptic" and r["method"] == "curvature"},
        element_bias=(min(el), max(el)),
        linear_bias=(min(li), max(li)),
        elements=(min(n_el), max(n_el)),
        element_vs_beam=pick(disc, elements=min(n_el), strain_field="element")["tip_bias_vs_beam"],
        linear_vs_beam=pick(disc, elements=min(n_el), strain_field="linear")["tip_bias_vs_beam"],
    )


def _pct(fraction: float) -> int:
    return int(round(100 * fraction))


def recommendation(res: SdtStudyResults) -> str:
    """The recommendation paragraph; every number in it comes from :func:`recommendation_figures`."""
    f = recommendation_figures(res)
    goal = 2.0  # % of tip deflection: the accuracy goal the study is judged against
    element_verdict = "beyond" if abs(f.element_vs_beam) > goal else "within"
    return (
        "## Recommendation\n\n"
        f"- **Method: `curvature`** (cubic curvature spline, exact nonlinear integration, zero-moment tip knot). With the "
        f"paper's five stations at {_pct(f.top_fraction)} % deflection under the elliptic load its noise-free tip bias is "
        f"{f.curvature_bias:+.3f} % against {f.ko_bias:+.3f} % for Ko's transfer functions, whose small-deflection "
        "kinematics overestimate the tip deflection (about theta_tip^2/10) and report no spanwise shortening (a tip Ux "
        f"error of {f.ko_ux[0]:.0f}-{f.ko_ux[1]:.0f} % of Uz at {_pct(f.ko_ux_fractions[0])}-{_pct(f.ko_ux_fractions[1])} % "
        f"under the tip load). `curvature_linear` is as good for a tip load (linear curvature; tip bias "
        f"{f.linear_tip_bias:+.3f} %) but loses {f.linear_elliptic_bias:.1f} % on the distributed load.\n"
        f"- **Layout: the paper's [0.1, 0.3, 0.5, 0.7, 0.9]**. With 1 pm noise its tip RMS error is {f.rms_1pm:.3f} % "
        f"at 20 % deflection ({f.rms_small:.2f} % at {_pct(f.small_fraction)} %, where the noise is a larger "
        f"fraction of smaller strains; {f.rms_top_noise:.2f} % with {f.top_noise_pm:.0f} pm), "
        f"{'well inside' if max(f.rms_1pm, f.rms_small) <= goal else 'not within'} the {goal:g} % goal. "
        "More gratings buy little for the `curvature` method once the spline resolves the curvature (tables A); other "
        "five-grating layouts are equivalent for it (table D: "
        + ", ".join(f"{k} {v:.3f} %" for k, v in f.layout_rms.items())
        + ") and worse for the linear methods.\n"
        f"- **FBG strain field: `linear`.** A grating reading the constant strain of the element under it is biased by "
        f"its offset from the element centre times the curvature gradient: {f.element_bias[0]:+.2f} % to {f.element_bias[1]:+.2f} % of tip "
        f"deflection for {f.elements[0]}-{f.elements[1]} elements depending on where the stations fall (table E); interpolating "
        f"between element midpoints leaves {f.linear_bias[0]:+.2f} % to {f.linear_bias[1]:+.2f} %. Against the {f.elements[0]}-element beam's own "
        f"tip deflection (the coupled solver's truth) the figures are {f.element_vs_beam:+.2f} % (`element`, {element_verdict} the {goal:g} % goal on its "
        f"own) and {f.linear_vs_beam:+.2f} % (`linear`): {f.elements[0]} elements (the default config's) want `strain_field: linear`.\n"
    )


def write_figures(res: SdtStudyResults, directory: Path) -> list[Path]:
    """Figures of the study: SDT against truth along the span (static) and in time (surrogate).

    Needs the ``figures`` data that :func:`run_study` stores (shapes and series).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory.mkdir(parents=True, exist_ok=True)
    fig_data = res.figures
    paths = []
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    s = np.asarray(fig_data["span"]["stations"])
    for m in METHODS:
        d = np.asarray(fig_data["span"][m])
        ax[0].plot(s, 1e3 * d[:, 2], label=m)
        ax[1].plot(s, 1e3 * (d[:, 2] - np.asarray(fig_data["span"]["truth"])[:, 2]), label=m)
    ax[0].plot(s, 1e3 * np.asarray(fig_data["span"]["truth"])[:, 2], "k--", label="elastica")
    ax[0].set(xlabel="s / L", ylabel="Uz (mm)", title="elliptic load, 20 % deflection, 5 gratings")
    ax[1].set(xlabel="s / L", ylabel="SDT - truth, Uz (mm)", title="error along the span")
    ax[0].legend()
    ax[1].legend()
    fig.tight_layout()
    paths.append(directory / "sdt_span.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    t = np.asarray(fig_data["series"]["t"])
    truth = np.asarray(fig_data["series"]["truth"])
    ax[0].plot(t, 1e3 * truth, "k", label="truth")
    for m in METHODS:
        rec = np.asarray(fig_data["series"][m])
        ax[0].plot(t, 1e3 * rec, lw=0.8, label=m)
        ax[1].plot(t, 1e3 * (rec - truth), lw=0.8, label=m)
    ax[0].set(ylabel="tip Uz (mm)", title=f"quasi-static surrogate, {res.surrogate_case.noise_pm:g} pm noise")
    ax[1].set(xlabel="t (s)", ylabel="SDT - truth (mm)")
    ax[0].legend()
    fig.tight_layout()
    paths.append(directory / "sdt_time.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)
    return paths


__all__ = [
    "LOADS", "PAPER_STATIONS", "RecommendationFigures", "SdtStudyResults", "Spar", "fbg_for", "midpoint_layout",
    "quasi_static_gust", "recommendation", "recommendation_figures", "render_markdown", "root_clustered_layout",
    "run_study", "series_study", "static_errors", "write_figures",
]
