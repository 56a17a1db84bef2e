"""SDT accuracy study: regenerates docs/sdt.md.

``python -m flexwing_ros.analysis.sdt_study [--out docs/sdt.md] [--json FILE] [--quick]``
(``flexwing analyze sdt-study`` once the lead wires :func:`register` into the CLI).

Static truths are cantilever elastica (tip load, and an elliptic, lift-like distributed load),
computed by shooting (:mod:`flexwing_ros.analysis.elastica`) for the paper's spar (L = 0.9 m,
EI = 2.07 N m^2, h = 1.5 mm). Each truth is read by the FBG model (noise and 1 pm quantization,
seeded) and rebuilt by every SDT method; errors are against the exact shape. The time-series path
(:func:`series_study`) takes any history of truth shapes and grating strains; it is exercised here
on a quasi-static surrogate and is where the coupled gust case (issue 5) plugs in.
"""

from __future__ import annotations

import argparse
import logging
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flexwing_ros.analysis.elastica import Elastica, elastica_shape, elliptic_resultant, scaled_to_tip_deflection
from flexwing_ros.core.rig.compare import RunMetrics, compare_run
from flexwing_ros.core.rig.fbg import FbgInterrogator, FbgSettings
from flexwing_ros.core.sdt import METHODS, SdtSettings, ShapeSensing, integrate_rod

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

SPAN, EI, THICKNESS = 0.9, 2.07, 1.5e-3
PAPER_STATIONS = (0.1, 0.3, 0.5, 0.7, 0.9)
LOADS = ("tip", "elliptic")


def midpoint_layout(n: int) -> tuple[float, ...]:
    """n stations at the centres of n equal span intervals (n = 5: the paper's layout)."""
    return tuple((np.arange(n) + 0.5) / n)


def root_clustered_layout(n: int) -> tuple[float, ...]:
    """n stations clustered toward the root, ``1 - cos(pi/2 (i + 1/2)/n)``, where strain matters most."""
    return tuple(1.0 - np.cos(0.5 * np.pi * (np.arange(n) + 0.5) / n))


def fbg_for(stations: tuple[float, ...], noise_pm: float, resolution_pm: float = 1.0) -> FbgInterrogator:
    """An interrogator for the layout, with enough fibres for the spectra (5 gratings per fibre)."""
    st = FbgSettings(stations=stations, noise_pm=noise_pm, resolution_pm=resolution_pm, channels=max(1, math.ceil(len(stations) / 5)))
    return FbgInterrogator(st, SPAN)


def static_errors(
    shape: Elastica, stations: tuple[float, ...], method: str, noise_pm: float, seeds: int, out: int = 20
) -> dict[str, float]:
    """SDT errors of one static shape, in % of the true tip deflection.

    Returns ``tip_bias`` (noise-free signed tip Uz error, no quantization), ``tip_rms`` (RMS over
    ``seeds`` noisy scans with 1 pm quantization), ``max_station`` (noise-free largest |Uz| error
    along the span) and ``tip_ux`` (noise-free tip Ux error).
    """
    fbg = fbg_for(stations, noise_pm)
    lay = fbg.layout
    sdt = ShapeSensing(SdtSettings(method=method, output_stations=out), SPAN, lay.stations, lay.y_face, lay.z_face)
    true_strain = shape.at(lay.stations * SPAN)["kappa2"] * lay.z_face
    truth = shape.at(sdt.out * SPAN)["displacement"]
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
) -> tuple[RunMetrics, FloatArray]:
    """SDT of a time series against its truth: the entry point for the gust case.

    Args:
        t: (T,) uniform sample times, s.
        truth_displacements: (T, K, 3) true displacements at ``output_stations`` (K,), m, frame B.
        grating_strains: (T, G) measured strains (NaN for dropouts), one row per scan.
        stations, y_face, z_face: (G,) the grating layout (see fbg.build_layout).
        method: SDT method. component: 0 Ux, 1 Uy, 2 Uz for the metrics.

    Returns:
        (metrics of the chosen component, reconstructed displacements (T, K, 3)).
    """
    sdt = ShapeSensing(SdtSettings(method=method, output_stations=tuple(output_stations)), SPAN, stations, y_face, z_face)
    rec = np.array([sdt.reconstruct(row).displacements for row in grating_strains])
    return compare_run(t, truth_displacements[:, :, component], rec[:, :, component]), rec


def quasi_static_gust(
    mean_fraction: float = 0.15, amplitude: float = 0.3, frequency: float = 2.0, rate: float = 500.0, periods: float = 2.0
) -> tuple[FloatArray, list[Elastica], FloatArray]:
    """A surrogate gust history: elliptic load ``q0 (1 + amplitude sin 2 pi f t)`` applied quasi-statically."""
    _, q_mean = scaled_to_tip_deflection(SPAN, EI, mean_fraction, "elliptic")
    t = np.arange(0.0, periods / frequency, 1.0 / rate)
    q = q_mean * (1.0 + amplitude * np.sin(2.0 * np.pi * frequency * t))
    shapes, k0 = [], None
    for qi in q:
        shp = elastica_shape(SPAN, EI, load=elliptic_resultant(qi, SPAN), k0_guess=k0)
        k0 = float(shp.at(0.0)["kappa2"][0])
        shapes.append(shp)
    return t, shapes, q


def run_study(quick: bool = False) -> dict[str, Any]:
    """Run every part of the study; ``quick`` thins the grids (for tests)."""
    t0 = time.perf_counter()
    seeds = 4 if quick else 40
    ns = (3, 5) if quick else tuple(range(3, 16))
    fractions = (0.05, 0.20) if quick else (0.05, 0.10, 0.15, 0.20, 0.25)
    noises = (0.0, 1.0) if quick else (0.0, 0.5, 1.0, 2.0, 5.0, 10.0)
    shapes = {(kind, f): scaled_to_tip_deflection(SPAN, EI, f, kind)[0] for kind in LOADS for f in set(fractions) | {0.20}}
    res: dict[str, Any] = {"span": SPAN, "ei": EI, "thickness": THICKNESS, "seeds": seeds}

    # A. number of gratings (midpoint layouts), 20 % deflection, 1 pm noise.
    res["gratings"] = [
        {"kind": kind, "n": n, "method": m, **static_errors(shapes[(kind, 0.20)], midpoint_layout(n), m, 1.0, seeds)}
        for kind in LOADS for n in ns for m in METHODS
    ]
    # B. deflection, paper layout, 1 pm noise.
    res["deflection"] = [
        {"kind": kind, "fraction": f, "method": m, **static_errors(shapes[(kind, f)], PAPER_STATIONS, m, 1.0, seeds)}
        for kind in LOADS for f in fractions for m in METHODS
    ]
    # C. noise level, paper layout, 20 % elliptic.
    res["noise"] = [
        {"noise_pm": nz, "method": m, **static_errors(shapes[("elliptic", 0.20)], PAPER_STATIONS, m, nz, seeds)}
        for nz in noises for m in METHODS
    ]
    # D. layouts with five gratings.
    layouts = {"paper [0.1..0.9]": PAPER_STATIONS, "root-clustered": root_clustered_layout(5), "uniform [0.05..0.85]": tuple(np.arange(5) * 0.2 + 0.05)}
    res["layouts"] = [
        {"layout": name, "stations": list(st), "kind": kind, "method": m, **static_errors(shapes[(kind, 0.20)], st, m, 1.0, seeds)}
        for name, st in layouts.items() for kind in LOADS for m in METHODS
    ]
    # E. the FBG reading a discretized beam (constant-strain elements), noise-free.
    res["discretization"] = discretization_study(shapes[("elliptic", 0.20)], (16, 32) if quick else (16, 25, 32, 64))
    # F. quasi-static surrogate of the gust case through the time-series path.
    res["surrogate"], series = surrogate_study(quick)
    shape = shapes[("elliptic", 0.20)]
    lay = fbg_for(PAPER_STATIONS, 0.0).layout
    eps = shape.at(lay.stations * SPAN)["kappa2"] * lay.z_face
    span_fig: dict[str, Any] = {"stations": np.linspace(0.0, 1.0, 41)}
    span_fig["truth"] = shape.at(span_fig["stations"] * SPAN)["displacement"]
    for m in METHODS:
        sdt = ShapeSensing(SdtSettings(method=m, output_stations=tuple(span_fig["stations"])), SPAN, lay.stations, lay.y_face, lay.z_face)
        span_fig[m] = sdt.reconstruct(eps).displacements
    res["figures"] = {"span": span_fig, "series": series}
    res["elapsed_s"] = time.perf_counter() - t0
    return res


def discretization_study(shape: Elastica, elements: tuple[int, ...]) -> list[dict[str, Any]]:
    """Tip error (%) when the gratings read a beam of N constant-strain elements (paper layout)."""
    rows = []
    uz = shape.at(SPAN)["displacement"][0, 2]
    for n in elements:
        edges = np.linspace(0.0, SPAN, n + 1)
        fine = np.linspace(0.0, SPAN, 40 * n + 1)
        kf = shape.at(fine)["kappa2"]
        kel = np.add.reduceat(0.5 * (kf[1:] + kf[:-1]) * np.diff(fine), np.arange(0, 40 * n, 40)) / (SPAN / n)
        strains = np.zeros((n, 6))
        strains[:, 4] = kel
        # The beam's own shape: its piecewise-constant curvature integrated exactly (what the
        # coupled solver reports as truth).
        kseg = np.zeros((n, 3))
        kseg[:, 1] = kel
        uz_beam = integrate_rod(kseg, np.diff(edges))[0][-1, 2]
        for field in ("element", "linear"):
            fbg = FbgInterrogator(FbgSettings(noise_pm=0.0, resolution_pm=0.0, strain_field=field), SPAN)
            lay = fbg.layout
            eps = fbg.surface_strains(strains, edges)
            for m in METHODS:
                sdt = ShapeSensing(SdtSettings(method=m, output_stations=(1.0,)), SPAN, lay.stations, lay.y_face, lay.z_face)
                got = sdt.reconstruct(eps).displacements[0, 2]
                rows.append({"elements": n, "strain_field": field, "method": m, "tip_bias": 100.0 * (got / uz - 1.0), "tip_bias_vs_beam": 100.0 * (got / uz_beam - 1.0), "beam_vs_elastica": 100.0 * (uz_beam / uz - 1.0)})
    return rows


def surrogate_study(quick: bool) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Quasi-static elliptic-load oscillation (15 % +- 30 % of load at 2 Hz), 1 pm noise, FBG at 500 Hz
    (100 Hz when quick)."""
    t, shapes, _ = quasi_static_gust(periods=1.0 if quick else 2.0, rate=100.0 if quick else 500.0)
    fbg = fbg_for(PAPER_STATIONS, 1.0)
    lay = fbg.layout
    out = np.array([0.25, 0.5, 0.75, 1.0])
    truth = np.array([s.at(out * SPAN)["displacement"] for s in shapes])
    strains = np.array([fbg.measure(k, t[k], s.at(lay.stations * SPAN)["kappa2"] * lay.z_face).strains for k, s in enumerate(shapes)])
    rows = []
    series: dict[str, Any] = {"t": t, "truth": truth[:, -1, 2]}
    for m in METHODS:
        met, rec = series_study(t, truth, strains, lay.stations, lay.y_face, lay.z_face, m, out)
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


def render_markdown(res: dict[str, Any]) -> str:
    """docs/sdt.md from the study results."""
    s = []
    s.append("# SDT accuracy study\n")
    s.append("<!-- Generated by `python -m flexwing_ros.analysis.sdt_study`; do not edit by hand. -->\n")
    s.append("Regenerate with `python -m flexwing_ros.analysis.sdt_study [--json FILE] [--plots DIR]` (about a minute; "
             "`--plots` writes `sdt_span.png`, SDT against the elastica along the span, and `sdt_time.png`, the surrogate "
             "time series of section F).\n")
    s.append(
        f"Spar of the paper (section 3.1): L = {res['span']} m, EI = {res['ei']} N m^2, h = {1e3 * res['thickness']} mm, "
        "flap gratings on the +Z face. Truths: the exact cantilever elastica (shooting, checked against Bisshopp & Drucker) "
        "under a dead tip force (`tip`) and under a dead elliptic distributed load (`elliptic`, lift-like). "
        "Methods (see `flexwing_ros/core/sdt.py`): `curvature` = cubic not-a-knot spline of curvature with a zero-moment tip "
        "knot, exact nonlinear integration; `curvature_linear` = the same with piecewise-linear curvature; `ko` = Ko's "
        "displacement transfer functions (linear strain between stations, small-deflection integration). "
        "All errors in **% of the true tip deflection Uz**. `bias` = noise-free; `rms` = RMS over "
        f"{res['seeds']} seeded scans with the given wavelength noise plus 1 pm quantization.\n"
    )
    s.append("## A. Number of gratings (midpoint layouts (i + 1/2)/n; n = 5 is the paper's), 20 % deflection\n")
    for kind in LOADS:
        rows = [r for r in res["gratings"] if r["kind"] == kind]
        s.append(f"### {kind} load: noise-free tip bias (%)\n\n" + _table(rows, "method", ["n"], "tip_bias") + "\n")
        s.append(f"### {kind} load: tip RMS error with 1 pm noise (%)\n\n" + _table(rows, "method", ["n"], "tip_rms", "{:.3f}") + "\n")
        s.append(f"### {kind} load: largest Uz error along the span, noise-free (%)\n\n" + _table(rows, "method", ["n"], "max_station", "{:.3f}") + "\n")
    s.append("## B. Deflection (paper layout)\n")
    for kind in LOADS:
        rows = [r for r in res["deflection"] if r["kind"] == kind]
        s.append(f"### {kind} load: noise-free tip bias (%) vs tip deflection / span\n\n" + _table(rows, "method", ["fraction"], "tip_bias") + "\n")
        s.append(f"### {kind} load: tip Ux (shortening) error, noise-free (%)\n\n" + _table(rows, "method", ["fraction"], "tip_ux") + "\n")
        s.append(f"### {kind} load: tip RMS error with 1 pm noise (%)\n\n" + _table(rows, "method", ["fraction"], "tip_rms", "{:.3f}") + "\n")
    s.append("## C. Noise level (paper layout, elliptic load, 20 % deflection): tip RMS error (%)\n\n" + _table(res["noise"], "method", ["noise_pm"], "tip_rms", "{:.3f}") + "\n")
    s.append("## D. Layouts of five gratings, 20 % deflection\n")
    s.append("### noise-free tip bias (%)\n\n" + _table(res["layouts"], "method", ["layout", "kind"], "tip_bias") + "\n")
    s.append("### tip RMS error with 1 pm noise (%)\n\n" + _table(res["layouts"], "method", ["layout", "kind"], "tip_rms", "{:.3f}") + "\n")
    s.append(
        "## E. Gratings reading a discretized beam (constant-strain elements), elliptic 20 %, noise-free: tip bias (%)\n\n"
        "`element`: a grating reads the element under it (gauge-averaged across edges), the beam's own strain field; "
        "`linear`: element strains interpolated linearly between element midpoints (FbgSettings.strain_field).\n\n"
        + _table(res["discretization"], "method", ["elements", "strain_field"], "tip_bias") + "\n\n"
        "The same against the discretized beam's own tip deflection (its piecewise-constant curvature integrated "
        "exactly: the truth the coupled solver reports), and that beam's own error against the elastica:\n\n"
        + _table(res["discretization"], "method", ["elements", "strain_field"], "tip_bias_vs_beam") + "\n\n"
        + "| elements | beam vs elastica (%) |\n|---|---|\n"
        + "\n".join(f"| {r['elements']} | {r['beam_vs_elastica']:+.3f} |" for r in res["discretization"] if r["strain_field"] == "element" and r["method"] == METHODS[0])
        + "\n"
    )
    s.append("## F. Time series: quasi-static surrogate of the gust case\n")
    s.append(
        "Elliptic load oscillating +-30 % about the 15 %-deflection level at 2 Hz, applied quasi-statically (a sequence of "
        "exact elastica, no dynamics), FBG at 500 Hz with 1 pm noise, through `series_study` (the path the gust case will take).\n\n"
        "| method | tip RMS % of peak | tip RMS % of amplitude | max error mm | peak mm | amplitude mm | lag ms |\n|---|---|---|---|---|---|---|"
    )
    for r in res["surrogate"]:
        s.append(f"| {r['method']} | {r['tip_rms_pct_of_peak']:.3f} | {r['tip_rms_pct_of_amplitude']:.3f} | {r['tip_max_error_mm']:.3f} | {r['peak_truth_mm']:.1f} | {r['amplitude_mm']:.1f} | {r['phase_lag_ms']:+.3f} |")
    s.append("")
    from flexwing_ros.analysis.sdt_gust import render_gust_section

    s.append(render_gust_section(res.get("gust")))
    s.append(recommendation(res))
    s.append(f"\n_Study time: {res['elapsed_s']:.0f} s._\n")
    return "\n".join(s)


def recommendation(res: dict[str, Any]) -> str:
    """The recommendation paragraph, with the numbers it rests on."""
    def pick(rows: list[dict[str, Any]], **kw: Any) -> dict[str, Any]:
        return next(r for r in rows if all(r[k] == v for k, v in kw.items()))

    c5 = pick(res["deflection"], kind="elliptic", fraction=max(r["fraction"] for r in res["deflection"]), method="curvature")
    k5 = pick(res["deflection"], kind="elliptic", fraction=max(r["fraction"] for r in res["deflection"]), method="ko")
    c5n = pick(res["noise"], noise_pm=1.0, method="curvature")
    c5_10 = pick(res["noise"], noise_pm=max(r["noise_pm"] for r in res["noise"]), method="curvature")
    small = pick(res["deflection"], kind="elliptic", fraction=min(r["fraction"] for r in res["deflection"]), method="curvature")
    lay = {r["layout"]: r["tip_rms"] for r in res["layouts"] if r["kind"] == "elliptic" and r["method"] == "curvature"}
    el = [r["tip_bias"] for r in res["discretization"] if r["strain_field"] == "element" and r["method"] == "curvature"]
    li = [r["tip_bias"] for r in res["discretization"] if r["strain_field"] == "linear" and r["method"] == "curvature"]
    n_el = [r["elements"] for r in res["discretization"] if r["strain_field"] == "element" and r["method"] == "curvature"]
    lin16 = pick(res["discretization"], elements=min(n_el), strain_field="linear", method="curvature")["tip_bias_vs_beam"]
    el16 = pick(res["discretization"], elements=min(n_el), strain_field="element", method="curvature")["tip_bias_vs_beam"]
    return (
        "## Recommendation\n\n"
        f"- **Method: `curvature`** (cubic curvature spline, exact nonlinear integration, zero-moment tip knot). With the "
        f"paper's five stations at {int(round(100 * c5['fraction']))} % deflection under the elliptic load its noise-free tip bias is "
        f"{c5['tip_bias']:+.3f} % against {k5['tip_bias']:+.3f} % for Ko's transfer functions, whose small-deflection "
        "kinematics overestimate the tip deflection (about theta_tip^2/10) and report no spanwise shortening (a tip Ux "
        "error of 12-15 % of Uz at 20-25 %). `curvature_linear` is as good for a tip load (linear curvature) but loses "
        "0.7 % on the distributed load.\n"
        f"- **Layout: the paper's [0.1, 0.3, 0.5, 0.7, 0.9]**. With 1 pm noise its tip RMS error is {c5n['tip_rms']:.3f} % "
        f"at 20 % deflection ({small['tip_rms']:.2f} % at {int(round(100 * small['fraction']))} %, where the noise is a larger "
        f"fraction of smaller strains; {c5_10['tip_rms']:.2f} % with {c5_10['noise_pm']:.0f} pm), well inside the 2 % goal. "
        "More gratings buy little for the `curvature` method once the spline resolves the curvature (tables A); other "
        "five-grating layouts are equivalent for it (table D: "
        + ", ".join(f"{k} {v:.3f} %" for k, v in lay.items())
        + ") and worse for the linear methods.\n"
        f"- **FBG strain field: `linear`.** A grating reading the constant strain of the element under it is biased by "
        f"its offset from the element centre times the curvature gradient: {min(el):+.2f} % to {max(el):+.2f} % of tip "
        f"deflection for {min(n_el)}-{max(n_el)} elements depending on where the stations fall (table E); interpolating "
        f"between element midpoints leaves {min(li):+.2f} % to {max(li):+.2f} %. Against the {min(n_el)}-element beam's own "
        f"tip deflection (the coupled solver's truth) the figures are {el16:+.2f} % (`element`, beyond the 2 % goal on its "
        f"own) and {lin16:+.2f} % (`linear`): the default config's 16 elements want `strain_field: linear`.\n"
    )


def write_figures(res: dict[str, Any], directory: Path) -> list[Path]:
    """Figures of the study: SDT against truth along the span (static) and in time (surrogate).

    Needs the ``figures`` data that :func:`run_study` stores (shapes and series).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory.mkdir(parents=True, exist_ok=True)
    fig_data = res["figures"]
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
    ax[0].set(ylabel="tip Uz (mm)", title="quasi-static surrogate, 1 pm noise")
    ax[1].set(xlabel="t (s)", ylabel="SDT - truth (mm)")
    ax[0].legend()
    fig.tight_layout()
    paths.append(directory / "sdt_time.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)
    return paths


def register(analyses: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``flexwing analyze sdt-study`` (for the lead's ANALYSIS_MODULES)."""
    p = analyses.add_parser("sdt-study", help="SDT accuracy study; regenerates docs/sdt.md")
    _add_args(p)
    p.set_defaults(func=_run)


def _add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=Path("docs/sdt.md"), help="markdown file to write")
    p.add_argument("--json", type=Path, default=None, help="write the raw results as JSON")
    p.add_argument("--quick", action="store_true", help="thinned grids (seconds instead of a minute)")
    p.add_argument("--plots", type=Path, default=None, help="write figures (PNG) into this directory")
    from flexwing_ros.config import DEFAULT_CONFIG

    p.add_argument("--gust-config", type=Path, default=DEFAULT_CONFIG,
                   help="config of the gust case (section G; the coupled tunnel graph at each of 1, 2, 3 Hz)")
    p.add_argument("--no-gust", action="store_true", help="skip the gust case (section G)")


def _run(args: argparse.Namespace) -> int:
    from flexwing_ros.outputs import write_json

    res = run_study(quick=args.quick)
    if not args.no_gust:
        from flexwing_ros.analysis.sdt_gust import gust_case_study

        g0 = time.perf_counter()
        res["gust"] = gust_case_study(
            args.gust_config, frequencies=(2.0,) if args.quick else (1.0, 2.0, 3.0),
            gust_duration=0.5 if args.quick else 3.0, noise_pm=(1.0,) if args.quick else (0.0, 1.0, 5.0),
            progress=lambda f: print(f"sdt-study: gust case {f:g} Hz done", flush=True),
        )
        res["elapsed_s"] += time.perf_counter() - g0
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(render_markdown(res))
    if args.plots is not None:
        for path in write_figures(res, args.plots):
            print(f"sdt-study: wrote {path}")
    write_json(args.json, {k: v for k, v in res.items() if k != "figures"})
    c = next(r for r in res["noise"] if r["noise_pm"] == 1.0 and r["method"] == "curvature")
    print(f"sdt-study: wrote {args.out} ({res['elapsed_s']:.0f} s); paper layout, 20 % elliptic, 1 pm: tip RMS {c['tip_rms']:.3f} % (curvature)")
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m flexwing_ros.analysis.sdt_study``."""
    p = argparse.ArgumentParser(prog="python -m flexwing_ros.analysis.sdt_study", description=__doc__.splitlines()[0])
    _add_args(p)
    return _run(p.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
