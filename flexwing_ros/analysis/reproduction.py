"""Regenerate docs/reproduction.md: our results beside Meng et al. (2021), figure by figure.

Usage::

    python -m flexwing_ros.analysis.reproduction [--config config/meng2021.yaml] [--reuse] [--quick]

Every stage writes its numbers to ``docs/figures/data/<stage>.json`` and its figures to
``docs/figures/``; ``--reuse`` takes a stage's numbers from its JSON when present (the long stages
are the flutter searches and the gust runs, ~10-20 min on 2 cores) and keeps its figures as they
are. ``--quick`` shortens the transients (for a smoke run; not for the committed report).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import logging
import time
from pathlib import Path
from typing import Any

import numpy as np

from flexwing_ros.outputs import write_json
from flexwing_ros.config import Config, load_config
from flexwing_ros.core.aeroelastic.flutter import FlutterSettings, run_probe
from flexwing_ros.core.beam import BeamLoads, modal_analysis, solve_static

from .aeroelastic import boundary_from_records, flutter_search, gust_campaign, static_sweep
from flexwing_ros.assembly import build_model

log = logging.getLogger(__name__)
ROOT = Path(__file__).resolve().parents[2]

#: What the paper reports (its text; its tables did not survive in our copy).
PAPER = {
    "first_bending_hz": "near 1 Hz (Table 2 lost)",
    "linear_flutter_speed": 31.0, "linear_flutter_frequency_hz": 14.2,
    "tip_deflection_18ms_fraction": 0.20,
    "nonlinear_flutter_theory": (17.6, 7.5), "nonlinear_flutter_test": (18.5, 7.6),
}

#: Gust amplitude at the wing for a_m = 5 deg at 14 m/s from the rig's two-blade discrete-vortex
#: model (flexwing_ros.core.rig.gust_generator.gust_coefficient, rig branch at 62e5b8c), used when
#: that module is not importable here; m/s by frequency (Hz).
RIG_GUST_14MS = {1.0: 0.2767, 2.0: 0.3907, 3.0: 0.4924}


def _stage(name: str, data_dir: Path, reuse: bool, compute) -> tuple[dict[str, Any], bool]:  # type: ignore[no-untyped-def]
    path = data_dir / f"{name}.json"
    if reuse and path.exists():
        return json.loads(path.read_text()), False
    t0 = time.perf_counter()
    doc = compute()
    doc["stage_wall_time"] = time.perf_counter() - t0
    write_json(path, doc)
    return json.loads(path.read_text()), True


def tip_load(cfg: Config) -> dict[str, Any]:
    """Figs. 13-14: static tip displacements of the wing model under a vertical tip force 0-3 N."""
    m = build_model(cfg, root_alpha_deg=0.0)
    beam = m.beam
    forces = np.linspace(0.0, 3.0, 7)
    rows = []
    q = None
    r0 = beam.kinematics(np.zeros(beam.n_dof)).positions[-1]
    for f in forces:
        res = solve_static(beam, BeamLoads.tip(beam.n_elements, force=np.array([0.0, 0.0, f])), steps=2, q0=q)
        q = res.q
        d = beam.kinematics(q).positions[-1] - r0
        rows.append({"force": f, "tip_uz": d[2], "tip_ux": d[0]})
    return {"rows": rows}


def modes(cfg: Config) -> dict[str, Any]:
    """Table 2: the first five modes, clamped root, no air; without and with gravity (hung)."""
    m = build_model(cfg, root_alpha_deg=0.0)
    free = modal_analysis(m.beam, n_modes=5)
    st = solve_static(m.beam, BeamLoads(gravity=m.gravity))
    hung = modal_analysis(m.beam, st.q, BeamLoads(gravity=m.gravity), n_modes=5)
    return {"no_gravity": {"frequencies_hz": free.frequencies_hz.tolist(), "kinds": list(free.kinds)},
            "hung": {"frequencies_hz": hung.frequencies_hz.tolist(), "kinds": list(hung.kinds)}}


def linear_flutter_time_domain(cfg: Config, quick: bool) -> dict[str, Any]:
    """Fig. 17 cross-check: time-domain probes about the undeformed wing (alpha 0, no gravity)."""
    m = build_model(cfg, root_alpha_deg=0.0).with_gravity(np.zeros(3))
    st = FlutterSettings(duration=1.0 if quick else 1.6, dt=cfg.run.dt, skip=0.3)
    probes = []
    for v in (28.0, 30.0, 32.0):
        p = run_probe(m, v, st)
        probes.append({"speed": v, "growth_rate": p.probe.growth_rate, "frequency_hz": p.probe.frequency_hz,
                       "signal": p.signal, "rates": p.rates, "frequencies_hz": p.frequencies})
    lo = max((p for p in probes if p["growth_rate"] <= 0), key=lambda p: p["speed"], default=None)
    hi = min((p for p in probes if p["growth_rate"] > 0), key=lambda p: p["speed"], default=None)
    speed = freq = None
    if lo is not None and hi is not None:
        # follow the mode that goes unstable (its signal) down to the stable probe when that signal
        # oscillated there too; else interpolate the probes' rates and take the unstable mode's frequency
        sig = hi["signal"]
        if sig in lo["rates"] and lo["rates"][sig] < 0:
            r_lo, f_lo = lo["rates"][sig], lo["frequencies_hz"][sig]
        else:
            r_lo, f_lo = lo["growth_rate"], hi["frequency_hz"]
        w = -r_lo / (hi["growth_rate"] - r_lo)
        speed = lo["speed"] + w * (hi["speed"] - lo["speed"])
        freq = f_lo + w * (hi["frequency_hz"] - f_lo)
    return {"probes": probes, "flutter_speed": speed, "flutter_frequency_hz": freq}


def _fmt(x: Any, spec: str = ".3g") -> str:
    return "n/a" if x is None else format(x, spec)


def write_report(path: Path, cfg: Config, d: dict[str, dict[str, Any]]) -> None:
    """docs/reproduction.md from the stage documents ``d``."""
    L = cfg.wing.span
    lines = [
        "# Reproduction of Meng, Wan, Xie & An (Chinese J. Aeronautics, 2021)",
        "",
        "Regenerate with `python -m flexwing_ros.analysis.reproduction` (add `--reuse` to keep the",
        "long stages' numbers from `docs/figures/data/`). Our model is the reconstructed wing of",
        f"`config/meng2021.yaml` (span {L} m, chord {cfg.wing.chord} m, {cfg.wing.elements} elements,",
        f"{cfg.aero.chordwise_panels if cfg.aero else '?'} chordwise panels; its derivation is in docs/meng2021.md). The paper's tables did",
        "not survive in our copy, so where it gives only a figure we compare with what its text states.",
        "",
        "## Tip load on the wing model (Figs. 13-14)",
        "",
        "Static vertical tip force on the wing's spar and tip bar (no air, no gravity, root clamped).",
        "The paper shows the curves against Nastran (its values are only plotted); ours:",
        "",
        "| F (N) | tip Uz (m) | tip Ux (m) |",
        "|---|---|---|",
    ]
    for r in d["tip_load"]["rows"]:
        lines.append(f"| {r['force']:.1f} | {r['tip_uz']:.4f} | {r['tip_ux']:.4f} |")
    md = d["modes"]
    lines += [
        "",
        "## Modes (Table 2)",
        "",
        "Table 2 is lost; the text says the first bending frequency is \"quite low\" (the calibration",
        "input is near 1 Hz).",
        "",
        "| mode | no gravity (Hz) | kind | hung, gravity along the span (Hz) | kind |",
        "|---|---|---|---|---|",
    ]
    for k in range(5):
        lines.append(f"| {k + 1} | {md['no_gravity']['frequencies_hz'][k]:.3f} | {md['no_gravity']['kinds'][k]} | "
                     f"{md['hung']['frequencies_hz'][k]:.3f} | {md['hung']['kinds'][k]} |")
    lf = d["linear_flutter"]
    fli = d.get("flutter_linear")
    if fli:
        eig = ["- `flexwing analyze flutter-linear` (eigenvalues of the linearized beam with a frequency-domain",
               f"  lattice, {len(fli.get('modes', []))} modes, about the undeformed wing): **{_fmt(fli['flutter_speed'], '.1f')} m/s at",
               f"  {_fmt(fli['flutter_frequency_hz'], '.1f')} Hz**, divergence {_fmt(fli.get('divergence_speed'), '.1f')} m/s. Source: "
               + fli.get("source", "docs/figures/data/flutter_linear.json") + ".",
               "", "![V-g and V-f](figures/flutter_linear_vg.png)", ""]
    else:
        eig = ["- `flexwing analyze flutter-linear` (eigenvalues of the linearized beam + UVLM, the other",
               "  half of issue 5): **pending** (not yet landed on main when this report was generated)."]
    lines += [
        "",
        "## Linear flutter (Fig. 17)",
        "",
        "Paper: 31 m/s at 14.2 Hz (Nastran SOL 145, five modes, doublet lattice). Regenerate the",
        "eigenvalue result with `flexwing analyze flutter-linear config/meng2021.yaml --speeds 10 45",
        "--json docs/figures/data/flutter_linear.json`.",
        "",
        *eig,
        "- Cross-check, time-domain probes about the undeformed wing (alpha 0, no gravity, so the",
        f"  disturbance sees the linear system): crossing at **{_fmt(lf['flutter_speed'], '.1f')} m/s,"
        f" {_fmt(lf['flutter_frequency_hz'], '.1f')} Hz**.",
        "",
        "| speed (m/s) | growth rate (1/s) | frequency (Hz) | signal |",
        "|---|---|---|---|",
    ]
    for p in lf["probes"]:
        lines.append(f"| {p['speed']:.1f} | {p['growth_rate']:+.3f} | {p['frequency_hz']:.2f} | {p['signal']} |")
    nl, li = d["static_nonlinear"], d["static_linear"]
    lines += [
        "",
        "## Static tip displacement, linear vs nonlinear, 10-18 m/s at 3 deg (Fig. 18)",
        "",
        "Paper: the nonlinear (strain-based) results agree with the test; the linear ones (Nastran",
        "SOL 144) are larger, increasingly with speed; about 20 % of the span at 18 m/s.",
        "",
        "| speed (m/s) | nonlinear Uz (m) | Uz / L | linear Uz (m) | Uz / L | nonlinear tip Ux (m) | twist (deg) | CL |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for a, b in zip(nl["points"], li["points"]):
        lines.append(
            f"| {a['speed']:.0f} | {a['tip_displacement'][2]:.4f} | {a['tip_displacement'][2] / L:.1%} | "
            f"{b['tip_displacement'][2]:.4f} | {b['tip_displacement'][2] / L:.1%} | {a['tip_displacement'][0]:.4f} | "
            f"{a['tip_twist_deg']:.2f} | {a['CL']:.3f} |")
    last = nl["points"][-1]
    ks = ", ".join(f"{k:.3f}" for k in last["curvature_at_stations"])
    lines += [
        "",
        "![tip Uz vs speed](figures/static_tip_uz.png)",
        "",
        "## Shape and curvature at 18 m/s (Figs. 19-20)",
        "",
        f"Tip displacement {last['tip_displacement'][2]:.3f} m = {last['tip_displacement'][2] / L:.1%} of the span",
        f"(paper: about 20 %). Flap curvature kappa2 at s/L = 0.1, 0.3, 0.5, 0.7, 0.9: {ks} 1/m",
        "(negative = bending toward +Z: kappa2 is the rotation rate about G2, the downstream chord axis).",
        "",
        "![shape and curvature](figures/static_shape_curvature.png)",
        "",
    ]
    fl = d["flutter"]
    th, te = PAPER["nonlinear_flutter_theory"], PAPER["nonlinear_flutter_test"]
    lines += [
        "## Nonlinear flutter at 3 deg, hung wing (Figs. 21-22)",
        "",
        f"Paper: theory {th[0]} m/s at {th[1]} Hz, test {te[0]} m/s at {te[1]} Hz; far below the linear 31 m/s.",
        "",
        f"**Ours (a prediction, nothing tuned to it): {_fmt(fl['flutter_speed'], '.2f')} m/s at "
        f"{_fmt(fl['flutter_frequency_hz'], '.2f')} Hz** (status `{fl['status']}`, {len(fl['probes'])} probes of "
        f"{fl['settings']['duration']:g} s at dt = {fl['settings']['dt']:g} s; search wall time "
        f"{fl.get('stage_wall_time', fl.get('wall_time', float('nan'))) / 60:.1f} min).",
        "",
        "| speed (m/s) | growth rate (1/s) | frequency (Hz) | signal | static tip Uz (m) |",
        "|---|---|---|---|---|",
    ]
    for p in sorted(fl["probes"], key=lambda p: p["speed"]):
        lines.append(f"| {p['speed']:.3f} | {p['growth_rate']:+.4f} | {p['frequency_hz']:.2f} | {p['signal']} | "
                     f"{p['static_tip_displacement'][2]:.4f} |")
    if fl.get("lco"):
        lc = fl["lco"]
        lines += ["", f"End of the fastest unstable search probe ({lc['speed']:.2f} m/s, {fl['settings']['duration']:g} s): "
                  f"tip Uz amplitude {lc['tip_uz']:.4g} m, "
                  f"Uy {lc['tip_uy']:.4g} m, twist {lc['tip_twist_deg']:.3g} deg "
                  f"({'saturated: a limit cycle' if lc['saturated'] else 'still growing at the end of the probe'})."]
    lc = d.get("lco")
    if lc:
        if lc.get("saturation_window") is not None:
            k = lc["saturation_window"]
            lines += ["", f"Limit cycle: a {lc['duration']:.0f} s transient at {lc['speed']:.2f} m/s (5 % above the boundary; "
                      f"growth {lc['growth_rate']:+.2f} 1/s at {lc['frequency_hz']:.2f} Hz) stops growing in the window "
                      f"{k}-{k + 1} s with a tip Uz amplitude of {lc['tip_uz_amplitude']:.4f} m, Uy {lc['tip_uy_amplitude']:.4f} m "
                      f"and twist {lc['tip_twist_amplitude_deg']:.1f} deg; later windows reach {lc['later_max_tip_uz']:.4f} m "
                      "(the limit cycle is not periodic: bursts, see the figure; 1 s window amplitudes "
                      + ", ".join(f"{a:.3f}" for a in lc["window_amplitudes"]["uz"]) + " m)"
                      + (f"; the run stopped early: {lc['failure']}" if lc.get("failure") else "") + "."]
        else:
            lines += ["", f"At {lc['speed']:.2f} m/s the oscillation had not saturated after {lc['duration']:.0f} s."]
        lines += ["", "![limit cycle](figures/flutter_lco.png)"]
    conv = d.get("convergence")
    if conv:
        lines += ["", "The predicted boundary under refinement (each numerical parameter in turn; search from 17 m/s,",
                  "1 m/s scan, 0.05 m/s bracket):", "",
                  "| case | flutter speed (m/s) | frequency (Hz) | probes | wall (s) |", "|---|---|---|---|---|"]
        for r in conv["rows"]:
            lines.append(f"| {r['case']} | {_fmt(r['flutter_speed'], '.2f')} | {_fmt(r['flutter_frequency_hz'], '.2f')} | "
                         f"{r['probes']} | {r['wall_time']:.0f} |")
    lines += [
        "",
        "![growth rate](figures/flutter_growth.png)",
        "",
        "![transients and FFT](figures/flutter_transients.png)",
        "",
    ]
    gu = d["gust"]
    lines += [
        "## Gust response at 14 m/s, 1-3 Hz (Figs. 25-26, Table 3)",
        "",
        "Paper: the 1 Hz gust (near the first bending mode) gives a much larger tip amplitude than 2",
        "and 3 Hz; the curvature amplitudes near the root fall as the frequency rises; Table 3's",
        "numbers are lost. Gust amplitude a_m = 5 deg through the rig's blade model.",
        "",
        "| f (Hz) | w_g (m/s) | tip Uz amplitude (m) | tip Uz mean (m) | kappa2 amplitude at s/L = 0.1, 0.3, 0.5, 0.7, 0.9 (1/m) |",
        "|---|---|---|---|---|",
    ]
    for c in gu["cases"]:
        ks = ", ".join(f"{k:.4f}" for k in c["curvature_amplitude"])
        lines.append(f"| {c['frequency_hz']:g} | {c['gust_amplitude']:.3f} | {c['tip_uz_amplitude']:.5f} | "
                     f"{c['tip_uz_mean']:.4f} | {ks} |")
    lines += [
        "",
        "![tip Uz and FFT](figures/gust_tip_uz.png)",
        "",
        "![curvatures](figures/gust_curvature.png)",
        "",
    ]
    extra = ROOT / "docs" / "reproduction_discussion.md"
    if extra.exists():
        lines += [extra.read_text().rstrip(), ""]
    path.write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="regenerate docs/reproduction.md")
    ap.add_argument("--config", default=str(ROOT / "config" / "meng2021.yaml"))
    ap.add_argument("--reuse", action="store_true", help="reuse the stages' JSON in docs/figures/data when present")
    ap.add_argument("--quick", action="store_true", help="short transients (smoke run)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    cfg = load_config(args.config)
    fig = args.out / "figures"
    data = fig / "data"
    fig.mkdir(parents=True, exist_ok=True)
    from .aeroelastic_plots import plot_flutter, plot_gust, plot_lco, plot_static, plot_vg

    d: dict[str, dict[str, Any]] = {}
    d["tip_load"], _ = _stage("tip_load", data, args.reuse, lambda: tip_load(cfg))
    d["modes"], _ = _stage("modes", data, args.reuse, lambda: modes(cfg))
    d["linear_flutter"], _ = _stage("linear_flutter", data, args.reuse, lambda: linear_flutter_time_domain(cfg, args.quick))
    # The eigenvalue analysis is the linear-flutter command's (`flexwing analyze flutter-linear CONFIG
    # --speeds 10 45 --json docs/figures/data/flutter_linear.json`); shown when its JSON is there.
    fl_path = data / "flutter_linear.json"
    if fl_path.exists():
        d["flutter_linear"] = json.loads(fl_path.read_text())
        plot_vg(fig, d["flutter_linear"])
    speeds = [10.0, 12.0, 14.0, 16.0, 18.0]
    keep: dict[str, Any] = {}

    def static(linear: bool) -> dict[str, Any]:
        doc, res = static_sweep(cfg, speeds, linear=linear)
        keep["linear" if linear else "nonlinear"] = res
        return doc

    d["static_nonlinear"], fresh_nl = _stage("static_nonlinear", data, args.reuse, lambda: static(False))
    d["static_linear"], fresh_li = _stage("static_linear", data, args.reuse, lambda: static(True))
    if fresh_nl and fresh_li:
        model = build_model(cfg)
        kap = model.beam.full_strains(keep["nonlinear"][-1].q)[:, 4]
        plot_static(fig, keep["nonlinear"], keep["linear"], kap)
    fset = FlutterSettings(duration=1.5 if args.quick else 3.0, dt=cfg.run.dt)

    def flutter() -> dict[str, Any]:
        doc, res = flutter_search(cfg, 14.0, 30.0, fset, tolerance=0.1, max_probes=3 if args.quick else 8,
                                  scan_step=4.0 if args.quick else 1.0)
        plot_flutter(fig, res)
        return doc

    d["flutter"], _ = _stage("flutter", data, args.reuse, flutter)
    d["flutter"] = boundary_from_records(d["flutter"])

    def lco() -> dict[str, Any]:
        v = round(1.05 * (d["flutter"]["flutter_speed"] or 26.0), 2)
        p = run_probe(build_model(cfg), v, FlutterSettings(duration=4.0 if args.quick else 12.0, dt=cfg.run.dt))
        h = p.history
        plot_lco(fig, p)
        # half peak-to-peak in 1 s windows; the limit cycle is the first window after which the
        # amplitude grows by less than 20 % per second (0.18 1/s: well below the exponential growth
        # of the transient's linear phase, > 0.3 1/s 5 % above the boundary)
        edges = np.arange(h.t[0], h.t[-1] + 1e-9, 1.0)
        amp = {}
        for key, x in (("uz", h.tip_displacement[:, 2]), ("uy", h.tip_displacement[:, 1]),
                       ("twist_deg", np.degrees(h.tip_twist))):
            amp[key] = [0.5 * float(np.ptp(x[(h.t >= a) & (h.t < b)])) for a, b in zip(edges[:-1], edges[1:])]
        uz = amp["uz"]
        k = next((i for i in range(len(uz) - 1) if uz[i] > 1e-3 and uz[i + 1] < 1.2 * uz[i]), None)
        return {"speed": v, "duration": float(h.t[-1]), "failure": h.failure, "growth_rate": p.probe.growth_rate,
                "frequency_hz": p.probe.frequency_hz, "window_amplitudes": amp, "saturation_window": k,
                "tip_uz_amplitude": None if k is None else uz[k], "tip_uy_amplitude": None if k is None else amp["uy"][k],
                "tip_twist_amplitude_deg": None if k is None else amp["twist_deg"][k],
                "later_max_tip_uz": None if k is None else max(uz[k:])}

    d["lco"], _ = _stage("lco", data, args.reuse, lco)

    def convergence() -> dict[str, Any]:
        """The predicted boundary under refinement of each numerical parameter in turn."""
        from dataclasses import replace as dc_replace

        from flexwing_ros.config import config_from_dict, to_dict

        base = to_dict(cfg)

        def variant(**changes: Any) -> Config:
            raw = json.loads(json.dumps(base))
            for path, value in changes.items():
                node = raw
                keys = path.split(".")
                for k in keys[:-1]:
                    node = node[k]
                node[keys[-1]] = value
            return config_from_dict(raw)

        cases = [
            ("baseline", cfg, fset),
            ("dt = 1 ms", cfg, dc_replace(fset, dt=0.001)),
            ("dt = 4 ms", cfg, dc_replace(fset, dt=0.004)),
            ("8 chordwise panels", variant(**{"aero.chordwise_panels": 8}), fset),
            ("32 elements", variant(**{"wing.elements": 32}), fset),
            ("wake 40 chords", variant(**{"aero.wake_length_chords": 40.0}), fset),
            ("strong coupling (3 sub-iterations)", cfg, dc_replace(fset, subiterations=3)),
            ("probe 6 s", cfg, dc_replace(fset, duration=6.0)),
        ]
        rows = []
        for label, c, st in (cases[:2] if args.quick else cases):
            t0 = time.perf_counter()
            doc, _ = flutter_search(c, 17.0, 21.0, st, tolerance=0.05, max_probes=6, scan_step=1.0)
            rows.append({"case": label, "flutter_speed": doc["flutter_speed"], "flutter_frequency_hz": doc["flutter_frequency_hz"],
                         "probes": len(doc["probes"]), "wall_time": time.perf_counter() - t0})
            log.info("convergence %s: %s m/s %s Hz", label, doc["flutter_speed"], doc["flutter_frequency_hz"])
        return {"rows": rows}

    d["convergence"], _ = _stage("flutter_convergence", data, args.reuse, convergence)

    def convergence_strong() -> dict[str, Any]:
        """The strongly coupled boundary under time-step refinement."""
        from dataclasses import replace as dc_replace

        rows = []
        for dt in ((0.004, 0.002) if args.quick else (0.004, 0.002, 0.001)):
            st = dc_replace(fset, dt=dt, subiterations=3)
            t0 = time.perf_counter()
            doc, _ = flutter_search(cfg, 17.0, 21.0, st, tolerance=0.05, max_probes=6, scan_step=1.0)
            rows.append({"case": f"strong coupling, dt = {dt * 1e3:g} ms", "flutter_speed": doc["flutter_speed"],
                         "flutter_frequency_hz": doc["flutter_frequency_hz"], "probes": len(doc["probes"]),
                         "wall_time": time.perf_counter() - t0})
        return {"rows": rows}

    strong, _ = _stage("flutter_convergence_strong", data, args.reuse, convergence_strong)
    d["convergence"] = {"rows": d["convergence"]["rows"] + strong["rows"]}

    def gust() -> dict[str, Any]:
        freqs = [1.0, 2.0, 3.0]
        amps: list[float | None]
        if importlib.util.find_spec("flexwing_ros.core.rig.gust_generator") is not None:
            amps = [None] * 3  # the rig's blade model (gust_amplitude)
        else:
            amps = [RIG_GUST_14MS[f] for f in freqs]
        cases = []
        docs = []
        for f, a in zip(freqs, amps):
            doc, cs = gust_campaign(cfg, 14.0, [f], duration=3.0 if args.quick else 8.0, dt=0.004, amplitude=a)
            cases += cs
            docs += doc["cases"]
        plot_gust(fig, cases)
        return {"speed": 14.0, "cases": docs, "settings": {"duration": 8.0, "dt": 0.004}}

    d["gust"], _ = _stage("gust", data, args.reuse, gust)
    write_report(args.out / "reproduction.md", cfg, d)
    print(f"wrote {args.out / 'reproduction.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
