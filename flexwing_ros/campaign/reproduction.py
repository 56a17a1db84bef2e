"""Regenerate docs/reproduction.md: our results beside Meng et al. (2021), figure by figure.

Usage::

    python -m flexwing_ros.campaign.reproduction [--config config/meng2021.yaml] [--reuse] [--quick]

Every stage writes its numbers to ``docs/figures/data/<stage>.json`` and its figures to
``docs/figures/``; ``--reuse`` takes a stage's numbers from its JSON when present (the long stages
are the flutter searches and the gust runs, ~10-20 min on 2 cores) and keeps its figures as they
are. ``--quick`` shortens the transients (for a smoke run; not for the committed report).
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from dataclasses import replace as dc_replace
from pathlib import Path
from typing import Any

import numpy as np

from flexwing_ros.analysis.aeroelastic import boundary_from_records, flutter_search, gust_campaign, static_sweep
from flexwing_ros.assembly import build_model
from flexwing_ros.outputs import write_json
from flexwing_ros.config import Config, config_from_dict, load_config, to_dict
from flexwing_ros.core.aeroelastic.flutter import FlutterSettings, run_probe
from flexwing_ros.core.beam import BeamLoads, modal_analysis, solve_static
from flexwing_ros.campaign.plots import save_figure

log = logging.getLogger(__name__)
ROOT = Path(__file__).resolve().parents[2]

#: What the paper reports (its text; its tables did not survive in our copy).
PAPER = {
    "first_bending_hz": "near 1 Hz (Table 2 lost)",
    "linear_flutter_speed": 31.0, "linear_flutter_frequency_hz": 14.2,
    "tip_deflection_18ms_fraction": 0.20,
    "nonlinear_flutter_theory": (17.6, 7.5), "nonlinear_flutter_test": (18.5, 7.6),
}



@dataclass(frozen=True)
class CampaignSettings:
    """The lengths and grids of every stage; ``quick`` shortens them for a smoke run.

    Each stage records the settings it ran with, so a quick run's JSON says it was one.
    """

    quick: bool = False

    @property
    def linear_probe_duration(self) -> float:
        return 1.0 if self.quick else 1.6

    def flutter(self, dt: float) -> FlutterSettings:
        return FlutterSettings(duration=1.5 if self.quick else 3.0, dt=dt)

    @property
    def flutter_max_probes(self) -> int:
        return 3 if self.quick else 8

    @property
    def flutter_scan_step(self) -> float:
        return 4.0 if self.quick else 1.0

    @property
    def lco_duration(self) -> float:
        return 4.0 if self.quick else 12.0

    @property
    def gust_duration(self) -> float:
        return 3.0 if self.quick else 8.0

    gust_dt: float = 0.004
    gust_speed: float = 14.0
    gust_frequencies: tuple[float, ...] = (1.0, 2.0, 3.0)
    static_speeds: tuple[float, ...] = (10.0, 12.0, 14.0, 16.0, 18.0)


def _stage(name: str, data_dir: Path, reuse: bool, compute: Callable[[], dict[str, Any]]) -> tuple[dict[str, Any], bool]:
    """The stage's document: from its JSON when ``reuse`` and present, else computed and written."""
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
    st = FlutterSettings(duration=CampaignSettings(quick).linear_probe_duration, dt=cfg.run.dt, skip=0.3)
    probes = []
    for v in (28.0, 30.0, 32.0):
        p = run_probe(m, v, st)
        probes.append({"speed": v, "growth_rate": p.probe.growth_rate, "frequency_hz": p.probe.frequency_hz,
                       "signal": p.signal, "rates": p.rates, "frequencies_hz": p.frequencies})
    return {"probes": probes, **linear_crossing(probes)}


def linear_crossing(probes: list[dict[str, Any]]) -> dict[str, Any]:
    """The crossing of the linear cross-check's probe records: bracketed by the last stable speed
    below the first unstable one, interpolated on the mode unstable there, followed across the
    probes (:func:`~flexwing_ros.core.aeroelastic.boundary.tracked_boundary`); ``flutter_speed``
    None and status "mode-lost" (the bracket kept) when that mode cannot be followed."""
    from flexwing_ros.core.aeroelastic.boundary import Probe, tracked_boundary

    lo = hi = None
    unstable = [p for p in probes if p["growth_rate"] > 0]
    if unstable:
        first = min(p["speed"] for p in unstable)
        lo = max((p for p in probes if p["growth_rate"] <= 0 and p["speed"] < first), key=lambda p: p["speed"], default=None)
        hi = min(unstable, key=lambda p: p["speed"])
    if lo is None or hi is None:
        return {"flutter_speed": None, "flutter_frequency_hz": None, "bracket": None,
                "status": "unstable-at-low-end" if unstable else "stable-in-range", "mode_tracking": None}
    b = tracked_boundary((lo["speed"], hi["speed"]), [
        Probe(p["speed"], p["growth_rate"], p["frequency_hz"],
              {"signal": p["signal"], "rates": p["rates"], "frequencies": p["frequencies_hz"]}) for p in probes])
    return {"flutter_speed": b.speed, "flutter_frequency_hz": b.frequency_hz, "bracket": list(b.bracket or ()),
            "status": b.status, "mode_tracking": None if b.tracking is None else b.tracking.record()}


def static_stage(cfg: Config, speeds: tuple[float, ...], linear: bool, keep: dict[str, Any]) -> dict[str, Any]:
    """Fig. 18: the static sweep; its results objects are kept in ``keep`` for the figure."""
    doc, res = static_sweep(cfg, list(speeds), linear=linear)
    keep["linear" if linear else "nonlinear"] = res
    return doc


def flutter_stage(cfg: Config, s: CampaignSettings, fig: Path) -> dict[str, Any]:
    """Figs. 21-22: the nonlinear flutter search of the hung wing at 3 deg."""
    doc, res = flutter_search(cfg, 14.0, 30.0, s.flutter(cfg.run.dt), tolerance=0.1, max_probes=s.flutter_max_probes,
                              scan_step=s.flutter_scan_step)
    from flexwing_ros.analysis.aeroelastic_plots import plot_flutter

    plot_flutter(fig, res)
    return doc


def window_amplitudes(t: np.ndarray, x: np.ndarray, window: float = 1.0) -> list[float]:
    """Half peak-to-peak of ``x`` in consecutive windows of ``window`` seconds from ``t[0]``."""
    edges = np.arange(t[0], t[-1] + 1e-9, window)
    return [0.5 * float(np.ptp(x[(t >= a) & (t < b)])) for a, b in zip(edges[:-1], edges[1:])]


def saturation_window(uz: list[float]) -> int | None:
    """The first window after which the amplitude grows by less than 20 % per window (or None).

    20 % per second (0.18 1/s) is well below the exponential growth of the transient's linear
    phase, > 0.3 1/s 5 % above the boundary; windows below 1 mm are still the start-up.
    """
    return next((i for i in range(len(uz) - 1) if uz[i] > 1e-3 and uz[i + 1] < 1.2 * uz[i]), None)


def lco_stage(cfg: Config, s: CampaignSettings, flutter_speed: float | None, fig: Path) -> dict[str, Any]:
    """The limit cycle: a long transient 5 % above the predicted boundary."""
    v = round(1.05 * (flutter_speed or 26.0), 2)
    p = run_probe(build_model(cfg), v, FlutterSettings(duration=s.lco_duration, dt=cfg.run.dt))
    h = p.history
    from flexwing_ros.analysis.aeroelastic_plots import plot_lco

    plot_lco(fig, p)
    amp = {key: window_amplitudes(h.t, x) for key, x in (
        ("uz", h.tip_displacement[:, 2]), ("uy", h.tip_displacement[:, 1]), ("twist_deg", np.degrees(h.tip_twist)))}
    uz = amp["uz"]
    k = saturation_window(uz)
    return {"speed": v, "duration": float(h.t[-1]), "failure": h.failure, "growth_rate": p.probe.growth_rate,
            "frequency_hz": p.probe.frequency_hz, "window_amplitudes": amp, "saturation_window": k,
            "tip_uz_amplitude": None if k is None else uz[k], "tip_uy_amplitude": None if k is None else amp["uy"][k],
            "tip_twist_amplitude_deg": None if k is None else amp["twist_deg"][k],
            "later_max_tip_uz": None if k is None else max(uz[k:])}


def config_variant(cfg: Config, **changes: Any) -> Config:
    """``cfg`` with dotted-path settings replaced, e.g. ``{"aero.chordwise_panels": 8}``."""
    raw = json.loads(json.dumps(to_dict(cfg)))
    for path, value in changes.items():
        node = raw
        keys = path.split(".")
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value
    return config_from_dict(raw)


def _boundary_row(label: str, cfg: Config, st: FlutterSettings) -> dict[str, Any]:
    t0 = time.perf_counter()
    doc, _ = flutter_search(cfg, 17.0, 21.0, st, tolerance=0.05, max_probes=6, scan_step=1.0)
    log.info("convergence %s: %s m/s %s Hz", label, doc["flutter_speed"], doc["flutter_frequency_hz"])
    return {"case": label, "flutter_speed": doc["flutter_speed"], "flutter_frequency_hz": doc["flutter_frequency_hz"],
            "probes": len(doc["probes"]), "wall_time": time.perf_counter() - t0}


def convergence_stage(cfg: Config, s: CampaignSettings) -> dict[str, Any]:
    """The predicted boundary under refinement of each numerical parameter in turn."""
    fset = s.flutter(cfg.run.dt)
    cases = [
        ("baseline", cfg, fset),
        ("dt = 1 ms", cfg, dc_replace(fset, dt=0.001)),
        ("dt = 4 ms", cfg, dc_replace(fset, dt=0.004)),
        ("8 chordwise panels", config_variant(cfg, **{"aero.chordwise_panels": 8}), fset),
        ("32 elements", config_variant(cfg, **{"wing.elements": 32}), fset),
        ("wake 40 chords", config_variant(cfg, **{"aero.wake_length_chords": 40.0}), fset),
        ("strong coupling (3 sub-iterations)", cfg, dc_replace(fset, subiterations=3)),
        ("probe 6 s", cfg, dc_replace(fset, duration=6.0)),
    ]
    return {"rows": [_boundary_row(label, c, st) for label, c, st in (cases[:2] if s.quick else cases)]}


def convergence_strong_stage(cfg: Config, s: CampaignSettings) -> dict[str, Any]:
    """The strongly coupled boundary under time-step refinement."""
    fset = s.flutter(cfg.run.dt)
    dts = (0.004, 0.002) if s.quick else (0.004, 0.002, 0.001)
    return {"rows": [_boundary_row(f"strong coupling, dt = {dt * 1e3:g} ms", cfg, dc_replace(fset, dt=dt, subiterations=3))
                     for dt in dts]}


def gust_stage(cfg: Config, s: CampaignSettings, fig: Path) -> dict[str, Any]:
    """Figs. 25-26: the gust responses, the gust amplitude at the wing from the rig's blade model."""
    cases, docs = [], []
    for f in s.gust_frequencies:
        doc, cs = gust_campaign(cfg, s.gust_speed, [f], duration=s.gust_duration, dt=s.gust_dt)
        cases += cs
        docs += doc["cases"]
    from flexwing_ros.analysis.aeroelastic_plots import plot_gust

    plot_gust(fig, cases)
    return {"speed": s.gust_speed, "cases": docs, "settings": {"duration": s.gust_duration, "dt": s.gust_dt}}


#: the speeds of the eigenvalue analysis about each speed's own equilibrium
EACH_SPEEDS = (15.0, 24.0, 19)
#: where the reproduction's campaigns keep their results (``--resume`` reuses them)
CAMPAIGNS = ROOT / "campaigns"


def linear_each_stage(cfg: Config, s: CampaignSettings) -> dict[str, Any]:
    """p-k about each speed's own static aeroelastic equilibrium (analyze flutter-linear --about each)."""
    from flexwing_ros.analysis.linear_flutter import each_result_json, run_linear_flutter_each

    lo, hi, n = EACH_SPEEDS
    doc = each_result_json(run_linear_flutter_each(cfg, np.linspace(lo, hi, 5 if s.quick else n)))
    return {**doc, "command": f"flexwing analyze flutter-linear CONFIG --speeds {lo:g} {hi:g} --points {n} --about each"}


#: the brackets of the state-space boundary at dt = 4, 2, 1, 0.5 ms (each holds its step's onset:
#: the time domain's 18.19, 18.00, 17.90 m/s, then about half the last difference lower); the
#: Richardson limit is taken on the three finest (0.5 ms: 4,000 states, ~1.5 min per speed)
STATE_SPACE_BRACKETS = ((0.004, 18.0, 18.4), (0.002, 17.9, 18.2), (0.001, 17.8, 18.05), (0.0005, 17.8, 17.9))


def state_space_stage(cfg: Config, s: CampaignSettings) -> dict[str, Any]:
    """The flutter boundary as the eigenvalues of the linearized coupled step, under dt refinement
    (the strongly coupled time domain's steps and one finer), and the Richardson limit of the three
    finest."""
    from flexwing_ros.analysis.aeroelastic import FORMAL_ORDER, REFINEMENT_RATIO
    from flexwing_ros.analysis.linear_flutter import state_space_boundary
    from flexwing_ros.core.richardson import richardson

    rows = []
    for dt, lo, hi in STATE_SPACE_BRACKETS[:2] if s.quick else STATE_SPACE_BRACKETS:
        t0 = time.perf_counter()
        row = state_space_boundary(cfg, lo, hi, dt, subiterations=3)
        row["wall_time"] = time.perf_counter() - t0
        log.info("state space, dt = %g ms: %s m/s %s Hz", dt * 1e3, row["speed"], row["frequency_hz"])
        rows.append(row)
    out: dict[str, Any] = {"rows": rows, "subiterations": 3,
                           "command": "flexwing analyze flutter-linear CONFIG --about each --method state-space "
                                      "--dt DT --speeds LO HI"}
    if len(rows) >= 3:
        for key in ("speed", "frequency_hz"):
            e = richardson([r[key] for r in rows[-3:]], ratio=REFINEMENT_RATIO, formal_order=FORMAL_ORDER)
            out[f"converged_{key}"] = e.value
            out[f"{key}_uncertainty"] = e.uncertainty
            out[f"{key}_order"] = e.order
            out[f"{key}_status"] = e.status
    return out


#: the speeds of the state-space sweep about each equilibrium (at run.dt, 2 ms: ~2.5 min)
STATE_SPACE_EACH_SPEEDS = (16.0, 24.0, 9)


def state_space_each_stage(cfg: Config, s: CampaignSettings) -> dict[str, Any]:
    """The coupled step's eigenvalues about each speed's equilibrium at run.dt, tracked across speeds
    (analyze flutter-linear --about each --method state-space)."""
    from flexwing_ros.analysis.linear_flutter import each_result_json, run_linear_flutter_each

    lo, hi, n = STATE_SPACE_EACH_SPEEDS
    doc = each_result_json(run_linear_flutter_each(cfg, np.linspace(lo, hi, 3 if s.quick else n),
                                                   method="state-space", dt=cfg.run.dt, subiterations=3))
    return {**doc, "dt": cfg.run.dt, "subiterations": 3,
            "command": f"flexwing analyze flutter-linear CONFIG --speeds {lo:g} {hi:g} --points {n} --about each "
                       "--method state-space"}


def _campaign(name: str) -> Path:
    """Run (or resume) config/campaigns/<name>.yaml into campaigns/<name> with the command line
    (a subprocess: the campaign's case runner belongs to the commands layer); returns its directory."""
    import subprocess
    import sys

    out = CAMPAIGNS / name
    cmd = [sys.executable, "-m", "flexwing_ros.cli", "campaign", str(ROOT / "config" / "campaigns" / f"{name}.yaml"),
           "--out", str(out)] + (["--resume"] if (out / "results.parquet").exists() else [])
    log.info("campaign %s: %s", name, " ".join(cmd[2:]))
    done = subprocess.run(cmd, cwd=ROOT)
    if done.returncode not in (0, 1):  # 1: some case failed, which the summary counts
        raise RuntimeError(f"`flexwing campaign {name}` exited with status {done.returncode}")
    return out


def uq_stage(s: CampaignSettings, fig: Path) -> dict[str, Any]:
    """The nonlinear boundary over the estimated inputs: config/campaigns/flutter-uq.yaml (64 cases)."""
    from flexwing_ros.campaign import uq

    if s.quick:
        return {"skipped": "a quick run does not run the 64-case campaign"}
    out = _campaign("flutter-uq")
    summary = uq.summarize(out, ["flutter_speed", "flutter_frequency_hz"])
    import pyarrow.parquet as pq

    uq.plot(summary, pq.read_table(out / "results.parquet").to_pylist(), fig / "flutter_uq.png")
    return {**summary, "campaign": "config/campaigns/flutter-uq.yaml"}


def linear_targets_stage(s: CampaignSettings, fig: Path) -> dict[str, Any]:
    """Both linear targets: config/campaigns/linear-targets.yaml (GJ x tip-bar inertia, eigenvalues)."""
    from flexwing_ros.campaign import linear_targets as lt

    if s.quick:
        return {"skipped": "a quick run does not run the sweep"}
    import pyarrow.parquet as pq

    out = _campaign("linear-targets")
    cells = lt._cells(pq.read_table(out / "results.parquet").to_pylist())
    lt.plot(cells, fig / "linear_targets.png")
    return {"cells": cells, **lt.verdict(cells), "campaign": "config/campaigns/linear-targets.yaml"}


def plot_each_beside_time_domain(each: dict[str, Any], probes: list[dict[str, Any]], path: Path,
                                 state_space: dict[str, Any] | None = None) -> Path:
    """The V-g and V-f branches about each equilibrium beside the time-domain probes (their growth
    rate sigma as damping g = 2 sigma / omega, the p-k convention), onset and restabilization marked;
    with ``state_space`` (an ``--about each --method state-space`` document), its flutter branch too."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_g, ax_f) = plt.subplots(2, 1, sharex=True, figsize=(7.0, 7.0))
    for br in each["branches"]:
        g = np.array([np.nan if x is None else x for x in br["damping"]], float)
        lost = set(br.get("tracking_lost_at") or [])
        keep = np.array([v not in lost for v in br["speed"]])
        v = np.array(br["speed"], float)
        label = f"p-k branch {br['mode'] + 1} ({br['kind']} at {v[0]:g} m/s)"
        ax_g.plot(np.where(keep, v, np.nan), np.where(keep, g, np.nan), ".-", label=label)
        ax_f.plot(np.where(keep, v, np.nan), np.where(keep, np.array(br["frequency_hz"], float), np.nan), ".-")
    if state_space and state_space.get("flutter_branch") is not None:
        br = state_space["branches"][state_space["flutter_branch"]]
        g = np.array([np.nan if x is None else x for x in br["damping"]], float)
        label = f"coupled step's eigenvalues, dt = {state_space['dt'] * 1e3:g} ms ({br['kind']} branch)"
        ax_g.plot(br["speed"], g, "kx--", lw=0.9, ms=6, label=label)
        ax_f.plot(br["speed"], np.array(br["frequency_hz"], float), "kx--", lw=0.9, ms=6)
    td = sorted((p for p in probes if p.get("frequency_hz")), key=lambda p: p["speed"])
    v_td = [p["speed"] for p in td]
    ax_g.plot(v_td, [2 * p["growth_rate"] / (2 * np.pi * p["frequency_hz"]) for p in td], "ks", ms=5,
              label="time domain (transient probes, g = 2 sigma / omega)")
    ax_f.plot(v_td, [p["frequency_hz"] for p in td], "ks", ms=5)
    for key, style in (("flutter_speed", "--"), ("restabilization_speed", ":")):
        if each.get(key) is not None:
            for ax in (ax_g, ax_f):
                ax.axvline(each[key], color="r", ls=style, lw=0.9)
    if each.get("restabilization_speed") is None and each.get("restabilization_bracket"):
        ax_g.axvspan(*each["restabilization_bracket"], color="r", alpha=0.1, label="restabilization (bracket)")
    ax_g.axhline(0.0, color="k", lw=0.8)
    ax_g.set_ylim(-0.35, 0.15)
    ax_g.set_ylabel("damping g")
    ax_f.set_ylabel("frequency (Hz)")
    ax_f.set_xlabel("speed (m/s)")
    ax_g.legend(fontsize=7, loc="lower left")
    ax_g.set_title("Flutter about each speed's own equilibrium: p-k branches, the coupled step's eigenvalues and "
                   "time-domain probes", fontsize=8)
    return save_figure(fig, path)


def converged_boundary(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The strongly coupled boundary at dt = 4, 2, 1 ms extrapolated to dt -> 0 (core.richardson)."""
    from flexwing_ros.core.richardson import richardson

    by = {r["case"]: r for r in rows}
    seq = [by.get(f"strong coupling, dt = {ms} ms") for ms in (4, 2, 1)]
    if any(r is None for r in seq):
        return None
    v = richardson([r["flutter_speed"] for r in seq])
    f = richardson([r["flutter_frequency_hz"] for r in seq])
    return {"speeds": [r["flutter_speed"] for r in seq], "frequencies_hz": [r["flutter_frequency_hz"] for r in seq],
            "speed": v.value, "speed_uncertainty": v.uncertainty, "speed_order": v.order, "speed_status": v.status,
            "frequency_hz": f.value, "frequency_uncertainty_hz": f.uncertainty, "frequency_status": f.status}


def _fmt(x: Any, spec: str = ".3g") -> str:
    return "n/a" if x is None else format(x, spec)


# ------------------------------------------------------------------------------------------------
# The report: rendered from the stage documents alone.

def _intro(cfg: Config) -> list[str]:
    return [
        "# Reproduction of Meng, Wan, Xie & An (Chinese J. Aeronautics, 2021)",
        "",
        "Regenerate with `python -m flexwing_ros.campaign.reproduction` (add `--reuse` to keep the",
        "long stages' numbers from `docs/figures/data/`). Our model is the reconstructed wing of",
        f"`config/meng2021.yaml` (span {cfg.wing.span} m, chord {cfg.wing.chord} m, {cfg.wing.elements} elements,",
        f"{cfg.aero.chordwise_panels if cfg.aero else '?'} chordwise panels; its derivation is in docs/meng2021.md). The paper's tables did",
        "not survive in our copy, so where it gives only a figure we compare with what its text states.",
        "",
    ]


def _headline_section(d: dict[str, dict[str, Any]]) -> list[str]:
    """What the model predicts, first: the converged boundary with its numerical uncertainty, its
    band over the estimated inputs, the frequency beside the test's, and what was calibrated."""
    th, te = PAPER["nonlinear_flutter_theory"], PAPER["nonlinear_flutter_test"]
    conv = converged_boundary((d.get("convergence") or {}).get("rows", []))
    base = next((r for r in (d.get("convergence") or {}).get("rows", []) if r["case"] == "baseline"), None)
    lines = ["## The prediction, first", ""]
    lines += ["The model is calibrated on three of the paper's results (first bending near 1 Hz, the linear",
              "flutter speed 31 m/s, the ~20 % tip deflection at 18 m/s: docs/meng2021.md), so those are not",
              "predictions, and the nonlinear boundary is conditional on them: the deflection target nearly",
              "fixes it. Nothing was tuned to the nonlinear boundary or to any frequency.", ""]
    if conv and conv["speed"] is not None:
        lines.append(f"- **Nonlinear flutter boundary (converged in the time step): {conv['speed']:.1f} m/s "
                     f"+- {conv['speed_uncertainty']:.2f} m/s, at {conv['frequency_hz']:.1f} Hz "
                     f"+- {conv['frequency_uncertainty_hz']:.2f} Hz.** Strongly coupled (3 sub-iterations) at dt = 4, 2, 1 ms: "
                     + ", ".join(f"{v:.2f}" for v in conv["speeds"]) + f" m/s (observed order {conv['speed_order']:.2f}); "
                     "the Richardson limit, with Roache's grid convergence index (1.25 x the extrapolation's "
                     "correction) as its numerical uncertainty (`flexwing analyze flutter CONFIG --speeds 15 22 --converged`).")
    if base:
        lines.append(f"- The paper's scheme (loosely coupled, dt = 2 ms) gives {base['flutter_speed']:.2f} m/s at "
                     f"{base['flutter_frequency_hz']:.2f} Hz: the converged value above is the model's answer, this one "
                     "the same model's with the scheme's time-step error.")
    uq = d.get("flutter_uq") or {}
    outs = {o["output"]: o for o in uq.get("outputs", [])}
    if "flutter_speed" in outs and outs["flutter_speed"]["cases"]:
        o, of = outs["flutter_speed"], outs.get("flutter_frequency_hz")
        top = ", ".join(f"{x['input']} ({x['rank_correlation']:+.2f})" for x in o["sensitivities"] if x["significant"])
        lines.append(f"- **Over the ranges of the estimated inputs** (a {o['cases']}-case Latin hypercube, strongly coupled "
                     f"at dt = 1 ms; docs/meng2021.md gives the ranges): median {o['median']:.1f} m/s, 5-95 % band "
                     f"{o['band_5_95'][0]:.1f}-{o['band_5_95'][1]:.1f} m/s"
                     + (f"; frequency median {of['median']:.1f} Hz, band {of['band_5_95'][0]:.1f}-{of['band_5_95'][1]:.1f} Hz"
                        if of and of["cases"] else "")
                     + f". Most sensitive to (rank correlation): {top or 'none significant'}. The band is several "
                     "times the numerical uncertainty: the estimated inputs, not the numerics, bound what the model "
                     "can say (dt = 1 ms sits about 0.1 m/s above the dt -> 0 limit).")
    if conv and conv["frequency_hz"] is not None:
        f = conv["frequency_hz"]
        lines.append(f"- **Frequency, the comparison the calibration did not pin:** {f:.1f} Hz against the test's "
                     f"{te[1]} Hz ({100 * (f / te[1] - 1):+.0f} %) and the paper's theory {th[1]} Hz "
                     f"({100 * (f / th[1] - 1):+.0f} %).")
        lines.append(f"- Speed against the paper: theory {th[0]} m/s, test {te[0]} m/s. The agreement in speed lies "
                     "inside the calibration's own ambiguity (docs/meng2021.md), so it is not evidence by itself.")
    each = d.get("flutter_linear_each") or {}
    if each.get("flutter_speed") is not None:
        rs = each.get("restabilization_bracket")
        lines.append(f"- Cross-check by eigenvalues about each speed's own equilibrium (`{each.get('command', 'analyze flutter-linear --about each')}`): "
                     f"onset {each['flutter_speed']:.2f} m/s at {each['flutter_frequency_hz']:.2f} Hz"
                     + (f", restabilization at {each['restabilization_speed']:.2f} m/s"
                        if each.get("restabilization_speed") is not None else
                        f", restabilization between {rs[0]:g} and {rs[1]:g} m/s" if rs else "")
                     + "; p-k with the damping matrix the time domain integrates (docs/linear_flutter.md).")
    ss = d.get("flutter_state_space") or {}
    if ss.get("converged_speed") is not None:
        rows = ss["rows"]
        lines.append("- **The boundary is the linear instability of the time-domain model:** the eigenvalues of its "
                     "coupled step, linearized about each speed's equilibrium (the UVLM's bound and wake circulations "
                     f"as states; `{ss['command']}`), reach the unit circle at "
                     + ", ".join(f"{r['speed']:.3f}" for r in rows) + " m/s at dt = "
                     + ", ".join(f"{r['dt'] * 1e3:g}" for r in rows) + " ms (the time-domain searches' speeds to "
                     f"0.02 m/s at the steps both ran), with the limit of the three finest {ss['converged_speed']:.2f} "
                     f"+- {ss['speed_uncertainty']:.2f} m/s at {ss['converged_frequency_hz']:.2f} Hz (observed order "
                     f"{ss['speed_order']:.2f}"
                     + ("; not within 10 % of the formal 1, so extrapolated with order 1 and Roache's factor 3"
                        if ss.get("speed_status") == "order-mismatch" else "")
                     + "; no transient, no fit: docs/linear_flutter.md).")
    lt = d.get("linear_targets") or {}
    if "cells" in lt:
        lines.append(f"- The paper's linear flutter speed and frequency cannot both be met by a defensible reconstruction "
                     f"({lt['defensible_and_both']} of {len(lt['cells'])} swept cases; docs/meng2021.md): the model keeps "
                     "the speed (calibrated) and gives up the frequency (12.0 Hz against 14.2 Hz).")
    if "flutter_speed" in outs:
        lines += ["", "![the boundary over the estimated inputs](figures/flutter_uq.png)"]
    if each.get("branches"):
        sse = d.get("flutter_state_space_each") or {}
        ss_text = ""
        if sse.get("flutter_speed") is not None:
            ss_text = (f" The coupled step's eigenvalues at dt = {sse['dt'] * 1e3:g} ms (crosses) put the onset at "
                       f"{sse['flutter_speed']:.2f} m/s" + (f" and the restabilization at {sse['restabilization_speed']:.2f} m/s"
                                                          if sse.get("restabilization_speed") is not None else "")
                       + ": the time domain's own boundary and hump at that step.")
        lines += ["", "The eigenvalues about each equilibrium beside the time-domain probes (their growth rate as "
                  "g = 2 sigma / omega): the probes lie on the tracked torsion branch through the onset, the "
                  "hump and its fall back through zero." + ss_text, "",
                  "![p-k about each equilibrium and the time-domain probes](figures/flutter_linear_each.png)"]
    return lines + [""]


def _tip_load_section(tl: dict[str, Any]) -> list[str]:
    lines = [
        "## Tip load on the wing model (Figs. 13-14)",
        "",
        "Static vertical tip force on the wing's spar and tip bar (no air, no gravity, root clamped).",
        "The paper shows the curves against Nastran (its values are only plotted); ours:",
        "",
        "| F (N) | tip Uz (m) | tip Ux (m) |",
        "|---|---|---|",
    ]
    lines += [f"| {r['force']:.1f} | {r['tip_uz']:.4f} | {r['tip_ux']:.4f} |" for r in tl["rows"]]
    return lines


def _modes_section(md: dict[str, Any]) -> list[str]:
    lines = [
        "",
        "## Modes (Table 2)",
        "",
        "Table 2 is lost; the text says the first bending frequency is \"quite low\" (the calibration",
        "input is near 1 Hz).",
        "",
        "| mode | no gravity (Hz) | kind | hung, gravity along the span (Hz) | kind |",
        "|---|---|---|---|---|",
    ]
    ng, hu = md["no_gravity"], md["hung"]
    lines += [f"| {k + 1} | {ng['frequencies_hz'][k]:.3f} | {ng['kinds'][k]} | {hu['frequencies_hz'][k]:.3f} | {hu['kinds'][k]} |"
              for k in range(len(ng["frequencies_hz"]))]
    return lines


def _linear_flutter_section(lf: dict[str, Any], fli: dict[str, Any] | None) -> list[str]:
    if fli:
        eig = ["- `flexwing analyze flutter-linear` (eigenvalues of the linearized beam with a frequency-domain",
               f"  lattice, {len(fli.get('modes', []))} modes, about the undeformed wing): **{_fmt(fli['flutter_speed'], '.1f')} m/s at",
               f"  {_fmt(fli['flutter_frequency_hz'], '.1f')} Hz**, divergence {_fmt(fli.get('divergence_speed'), '.1f')} m/s. Source: "
               + fli.get("source", "docs/figures/data/flutter_linear.json") + ".",
               "", "![V-g and V-f](figures/flutter_linear_vg.png)", ""]
    else:
        eig = ["- `flexwing analyze flutter-linear` (eigenvalues of the linearized beam + UVLM): not in this",
               "  report (no docs/figures/data/flutter_linear.json when it was generated; the command above writes it)."]
    lines = [
        "",
        "## Linear flutter (Fig. 17)",
        "",
        "Paper: 31 m/s at 14.2 Hz (Nastran SOL 145, five modes, doublet lattice); the speed is a calibration",
        "target of our model (docs/meng2021.md), so ours is not a prediction of it. Regenerate the",
        "eigenvalue result with `flexwing analyze flutter-linear config/meng2021.yaml --speeds 10 45",
        "--json docs/figures/data/flutter_linear.json`.",
        "",
        *eig,
        "- Cross-check, time-domain probes about the undeformed wing (alpha 0, no gravity, so the",
        *_linear_crossing_text(lf),
        "",
        "| speed (m/s) | growth rate (1/s) | frequency (Hz) | signal |",
        "|---|---|---|---|",
    ]
    lines += [f"| {p['speed']:.1f} | {p['growth_rate']:+.3f} | {p['frequency_hz']:.2f} | {p['signal']} |" for p in lf["probes"]]
    return lines


def _linear_crossing_text(lf: dict[str, Any]) -> list[str]:
    if lf.get("status") == "mode-lost":
        lo, hi = lf["bracket"]
        why = (lf.get("mode_tracking") or {}).get("reason", "")
        return [f"  disturbance sees the linear system): the growth rate changes sign between **{lo:.1f} and {hi:.1f} m/s**,",
                f"  but the mode that is unstable at {hi:.1f} m/s could not be followed to {lo:.1f} m/s ({why}), so no",
                "  crossing is interpolated."]
    return [f"  disturbance sees the linear system): crossing at **{_fmt(lf['flutter_speed'], '.1f')} m/s,"
            f" {_fmt(lf['flutter_frequency_hz'], '.1f')} Hz**."]


def _static_section(nl: dict[str, Any], li: dict[str, Any], span: float) -> list[str]:
    lines = [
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
            f"| {a['speed']:.0f} | {a['tip_displacement'][2]:.4f} | {a['tip_displacement'][2] / span:.1%} | "
            f"{b['tip_displacement'][2]:.4f} | {b['tip_displacement'][2] / span:.1%} | {a['tip_displacement'][0]:.4f} | "
            f"{a['tip_twist_deg']:.2f} | {a['CL']:.3f} |")
    last = nl["points"][-1]
    ks = ", ".join(f"{k:.3f}" for k in last["curvature_at_stations"])
    lines += [
        "",
        "![tip Uz vs speed](figures/static_tip_uz.png)",
        "",
        f"## Shape and curvature at {last['speed']:.0f} m/s (Figs. 19-20)",
        "",
        f"Tip displacement {last['tip_displacement'][2]:.3f} m = {last['tip_displacement'][2] / span:.1%} of the span",
        f"(paper: about 20 %). Flap curvature kappa2 at s/L = 0.1, 0.3, 0.5, 0.7, 0.9: {ks} 1/m",
        "(negative = bending toward +Z: kappa2 is the rotation rate about G2, the downstream chord axis).",
        "",
        "![shape and curvature](figures/static_shape_curvature.png)",
        "",
    ]
    return lines


def _lco_lines(lc: dict[str, Any]) -> list[str]:
    if lc.get("saturation_window") is None:
        lines = ["", f"At {lc['speed']:.2f} m/s the oscillation had not saturated after {lc['duration']:.0f} s."]
    else:
        k = lc["saturation_window"]
        lines = ["", f"Large-amplitude oscillation (not a valid limit cycle of the model): a {lc['duration']:.0f} s transient at {lc['speed']:.2f} m/s (5 % above the boundary; "
                 f"growth {lc['growth_rate']:+.2f} 1/s at {lc['frequency_hz']:.2f} Hz) stops growing in the window "
                 f"{k}-{k + 1} s with a tip Uz amplitude of {lc['tip_uz_amplitude']:.4f} m, Uy {lc['tip_uy_amplitude']:.4f} m "
                 f"and twist {lc['tip_twist_amplitude_deg']:.1f} deg; later windows reach {lc['later_max_tip_uz']:.4f} m "
                 "(the limit cycle is not periodic: bursts, see the figure; 1 s window amplitudes "
                 + ", ".join(f"{a:.3f}" for a in lc["window_amplitudes"]["uz"]) + " m)"
                 + (f"; the run stopped early: {lc['failure']}" if lc.get("failure") else "") + "."]
        lines += ["", "At that twist the tip is far past attached flow and the trailing edge several wake rows "
                  "off the fixed wake, so the amplitude is outside what the model can predict. `flexwing analyze lco` "
                  "sweeps the branch up and down and marks where each run leaves the model's validity "
                  "(docs/aeroelastic.md, \"Limit cycles\"): on this wing the model's bifurcation is subcritical with "
                  "hysteresis, but every sustained oscillation lies outside its validity, so it cannot tell the real "
                  "wing's limit-cycle amplitude, nor whether its flutter is sub- or supercritical."]
    return lines + ["", "![limit cycle](figures/flutter_lco.png)"]


def _flutter_section(fl: dict[str, Any], lc: dict[str, Any] | None, conv: dict[str, Any] | None) -> list[str]:
    th, te = PAPER["nonlinear_flutter_theory"], PAPER["nonlinear_flutter_test"]
    lines = [
        "## Nonlinear flutter at 3 deg, hung wing (Figs. 21-22)",
        "",
        f"Paper: theory {th[0]} m/s at {th[1]} Hz, test {te[0]} m/s at {te[1]} Hz; far below the linear 31 m/s.",
        "",
        f"**Ours at the paper's scheme (loosely coupled, dt = 2 ms; conditional on the calibration, not tuned to it): "
        f"{_fmt(fl['flutter_speed'], '.2f')} m/s at "
        f"{_fmt(fl['flutter_frequency_hz'], '.2f')} Hz** (status `{fl['status']}`, {len(fl['probes'])} probes of "
        f"{fl['settings']['duration']:g} s at dt = {fl['settings']['dt']:g} s; search wall time "
        f"{fl.get('stage_wall_time', fl.get('wall_time', float('nan'))) / 60:.1f} min).",
        "",
        "| speed (m/s) | growth rate (1/s) | frequency (Hz) | signal | static tip Uz (m) |",
        "|---|---|---|---|---|",
    ]
    lines += [f"| {p['speed']:.3f} | {p['growth_rate']:+.4f} | {p['frequency_hz']:.2f} | {p['signal']} | "
              f"{p['static_tip_displacement'][2]:.4f} |" for p in sorted(fl["probes"], key=lambda p: p["speed"])]
    if fl.get("lco"):
        e = fl["lco"]
        lines += ["", f"End of the fastest unstable search probe ({e['speed']:.2f} m/s, {fl['settings']['duration']:g} s): "
                  f"tip Uz amplitude {e['tip_uz']:.4g} m, Uy {e['tip_uy']:.4g} m, twist {e['tip_twist_deg']:.3g} deg "
                  f"({'saturated: a limit cycle' if e['saturated'] else 'still growing at the end of the probe'})."]
    if lc:
        lines += _lco_lines(lc)
    if conv:
        lines += ["", "The predicted boundary under refinement (each numerical parameter in turn; search from 17 m/s,",
                  "1 m/s scan, 0.05 m/s bracket):", "",
                  "| case | flutter speed (m/s) | frequency (Hz) | probes | wall (s) |", "|---|---|---|---|---|"]
        lines += [f"| {r['case']} | {_fmt(r['flutter_speed'], '.2f')} | {_fmt(r['flutter_frequency_hz'], '.2f')} | "
                  f"{r['probes']} | {r['wall_time']:.0f} |" for r in conv["rows"]]
    return lines + ["", "![growth rate](figures/flutter_growth.png)", "", "![transients and FFT](figures/flutter_transients.png)", ""]


def _gust_section(gu: dict[str, Any], blade_amplitude_deg: float) -> list[str]:
    lines = [
        f"## Gust response at {gu['speed']:g} m/s, 1-3 Hz (Figs. 25-26, Table 3)",
        "",
        "Paper: the 1 Hz gust (near the first bending mode) gives a much larger tip amplitude than 2",
        "and 3 Hz; the curvature amplitudes near the root fall as the frequency rises; Table 3's",
        f"numbers are lost. Gust amplitude a_m = {blade_amplitude_deg:g} deg through the rig's blade model.",
        "",
        "| f (Hz) | w_g (m/s) | tip Uz amplitude (m) | tip Uz mean (m) | kappa2 amplitude at s/L = 0.1, 0.3, 0.5, 0.7, 0.9 (1/m) |",
        "|---|---|---|---|---|",
    ]
    for c in gu["cases"]:
        ks = ", ".join(f"{k:.4f}" for k in c["curvature_amplitude"])
        lines.append(f"| {c['frequency_hz']:g} | {c['gust_amplitude']:.3f} | {c['tip_uz_amplitude']:.5f} | "
                     f"{c['tip_uz_mean']:.4f} | {ks} |")
    return lines + ["", "![tip Uz and FFT](figures/gust_tip_uz.png)", "", "![curvatures](figures/gust_curvature.png)", ""]


def render_report(cfg: Config, d: dict[str, dict[str, Any]], discussion: str | None = None) -> str:
    """docs/reproduction.md from the stage documents ``d`` (and the config's description of the wing)."""
    lines = _intro(cfg)
    lines += _headline_section(d)
    lines += _tip_load_section(d["tip_load"])
    lines += _modes_section(d["modes"])
    lines += _linear_flutter_section(d["linear_flutter"], d.get("flutter_linear"))
    lines += _static_section(d["static_nonlinear"], d["static_linear"], cfg.wing.span)
    lines += _flutter_section(d["flutter"], d.get("lco"), d.get("convergence"))
    lines += _gust_section(d["gust"], cfg.gust.blade_amplitude_deg)
    if discussion:
        lines += [discussion.rstrip(), ""]
    return "\n".join(lines) + "\n"


def write_report(path: Path, cfg: Config, d: dict[str, dict[str, Any]]) -> None:
    """Write :func:`render_report`, with docs/reproduction_discussion.md appended when present."""
    extra = ROOT / "docs" / "reproduction_discussion.md"
    path.write_text(render_report(cfg, d, extra.read_text() if extra.exists() else None))


def run_campaign(cfg: Config, out: Path, s: CampaignSettings, reuse: bool) -> dict[str, dict[str, Any]]:
    """Every stage in turn (each from its JSON under ``out/figures/data`` when ``reuse``); the figures too."""
    from flexwing_ros.analysis.aeroelastic_plots import plot_static, plot_vg

    fig = out / "figures"
    data = fig / "data"
    fig.mkdir(parents=True, exist_ok=True)
    d: dict[str, dict[str, Any]] = {}
    d["tip_load"], _ = _stage("tip_load", data, reuse, lambda: tip_load(cfg))
    d["modes"], _ = _stage("modes", data, reuse, lambda: modes(cfg))
    d["linear_flutter"], _ = _stage("linear_flutter", data, reuse, lambda: linear_flutter_time_domain(cfg, s.quick))
    # re-derived from the probes (as the flutter stage's boundary is below): a reused older document
    # gets the tracked crossing too
    d["linear_flutter"] = {**d["linear_flutter"], **linear_crossing(d["linear_flutter"]["probes"])}
    # The eigenvalue analysis is the linear-flutter command's (`flexwing analyze flutter-linear CONFIG
    # --speeds 10 45 --json docs/figures/data/flutter_linear.json`); shown when its JSON is there.
    fl_path = data / "flutter_linear.json"
    if fl_path.exists():
        d["flutter_linear"] = json.loads(fl_path.read_text())
        plot_vg(fig, d["flutter_linear"])
    keep: dict[str, Any] = {}
    d["static_nonlinear"], fresh_nl = _stage("static_nonlinear", data, reuse, lambda: static_stage(cfg, s.static_speeds, False, keep))
    d["static_linear"], fresh_li = _stage("static_linear", data, reuse, lambda: static_stage(cfg, s.static_speeds, True, keep))
    if fresh_nl and fresh_li:
        kap = build_model(cfg).beam.full_strains(keep["nonlinear"][-1].q)[:, 4]
        plot_static(fig, keep["nonlinear"], keep["linear"], kap)
    d["flutter"], _ = _stage("flutter", data, reuse, lambda: flutter_stage(cfg, s, fig))
    d["flutter"] = boundary_from_records(d["flutter"])
    d["lco"], _ = _stage("lco", data, reuse, lambda: lco_stage(cfg, s, d["flutter"]["flutter_speed"], fig))
    conv, _ = _stage("flutter_convergence", data, reuse, lambda: convergence_stage(cfg, s))
    strong, _ = _stage("flutter_convergence_strong", data, reuse, lambda: convergence_strong_stage(cfg, s))
    d["convergence"] = {"rows": conv["rows"] + strong["rows"]}
    d["gust"], _ = _stage("gust", data, reuse, lambda: gust_stage(cfg, s, fig))
    d["flutter_linear_each"], _ = _stage("flutter_linear_each", data, reuse, lambda: linear_each_stage(cfg, s))
    d["flutter_state_space"], _ = _stage("flutter_state_space", data, reuse, lambda: state_space_stage(cfg, s))
    d["flutter_state_space_each"], _ = _stage("flutter_state_space_each", data, reuse,
                                              lambda: state_space_each_stage(cfg, s))
    td = list(d["flutter"]["probes"])
    upper = data / "flutter_upper_branch.json"
    if upper.exists():  # the probes of the search that bracketed from both ends (14-30 m/s)
        td += json.loads(upper.read_text())["probes"]
    plot_each_beside_time_domain(d["flutter_linear_each"], td, fig / "flutter_linear_each.png",
                                 d["flutter_state_space_each"])
    d["flutter_uq"], _ = _stage("flutter_uq", data, reuse, lambda: uq_stage(s, fig))
    d["linear_targets"], _ = _stage("linear_targets", data, reuse, lambda: linear_targets_stage(s, fig))
    return d


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="regenerate docs/reproduction.md")
    ap.add_argument("--config", default=str(ROOT / "config" / "meng2021.yaml"))
    ap.add_argument("--reuse", action="store_true", help="reuse the stages' JSON in docs/figures/data when present")
    ap.add_argument("--quick", action="store_true", help="short transients (smoke run)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    cfg = load_config(args.config)
    d = run_campaign(cfg, args.out, CampaignSettings(quick=args.quick), args.reuse)
    write_report(args.out / "reproduction.md", cfg, d)
    print(f"wrote {args.out / 'reproduction.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
