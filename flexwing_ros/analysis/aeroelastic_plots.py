"""Figures of the aeroelastic analyses (matplotlib, Agg backend, small PNGs)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from flexwing_ros.core.aeroelastic.flutter import FlutterResult
from flexwing_ros.core.aeroelastic.gust_response import GustCase
from flexwing_ros.core.aeroelastic.signals import spectrum
from flexwing_ros.core.aeroelastic.static import StaticAeroResult


def _plt():  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:  # type: ignore[no-untyped-def]
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    _plt().close(fig)
    return path


def plot_static(out: Path, nonlinear: Sequence[StaticAeroResult], linear: Sequence[StaticAeroResult] = (),
                curvature: np.ndarray | None = None) -> list[Path]:
    """Tip Uz vs speed (Fig. 18); shape and flap curvature (per element, 1/m) at the fastest speed
    (Figs. 19-20)."""
    plt = _plt()
    paths = []
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for res, label, st in ((nonlinear, "nonlinear", "o-"), (linear, "linear", "s--")):
        if res:
            ax.plot([r.speed for r in res], [r.tip_displacement[2] for r in res], st, label=label)
    ax.set_xlabel("speed (m/s)")
    ax.set_ylabel("tip Uz (m)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    paths.append(_save(fig, out / "static_tip_uz.png"))
    if nonlinear:
        r = nonlinear[-1]
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(8, 3.2))
        d = r.displacements
        s = np.linspace(0, 1, d.shape[0])
        for k, lab, st in ((2, "Uz", "o-"), (0, "Ux", "^-"), (1, "Uy", "v-")):
            a1.plot(s, d[:, k], st, ms=3, label=lab)
        a1.set_xlabel("s / L")
        a1.set_ylabel("displacement (m)")
        a1.set_title(f"{r.speed:g} m/s")
        a1.legend()
        a1.grid(True, alpha=0.3)
        if curvature is not None:
            n = curvature.size
            a2.step(np.linspace(0, 1, n + 1), np.append(curvature, curvature[-1]), where="post")
            a2.plot((np.arange(n) + 0.5) / n, curvature, "o", ms=3)
        a2.set_xlabel("s / L")
        a2.set_ylabel("flap curvature kappa2 (1/m)")
        a2.grid(True, alpha=0.3)
        paths.append(_save(fig, out / "static_shape_curvature.png"))
    return paths


def plot_flutter(out: Path, res: FlutterResult) -> list[Path]:
    """Growth rate vs speed, and the transients bracketing the boundary with their FFT (Figs. 21-22)."""
    plt = _plt()
    paths = []
    probes = sorted(res.probes, key=lambda p: p.probe.speed)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(8, 3.2))
    a1.plot([p.probe.speed for p in probes], [p.probe.growth_rate for p in probes], "o-")
    a1.axhline(0, color="k", lw=0.8)
    a1.set_xlabel("speed (m/s)")
    a1.set_ylabel("growth rate (1/s)")
    a1.grid(True, alpha=0.3)
    a2.plot([p.probe.speed for p in probes], [p.probe.frequency_hz for p in probes], "o-")
    a2.set_xlabel("speed (m/s)")
    a2.set_ylabel("frequency (Hz)")
    a2.grid(True, alpha=0.3)
    paths.append(_save(fig, out / "flutter_growth.png"))
    b = res.boundary
    if b.bracket is not None:
        pick = [min(probes, key=lambda p: abs(p.probe.speed - v)) for v in b.bracket]
    else:
        pick = probes[-2:]
    fig, axes = plt.subplots(3, 2, figsize=(9, 6.5), sharex="col")
    for p in pick:
        h = p.history
        lab = f"{p.probe.speed:.2f} m/s"
        sig = [h.tip_displacement[:, 2], h.tip_displacement[:, 1], np.degrees(h.tip_twist)]
        for k, (x, name) in enumerate(zip(sig, ("tip Uz (m)", "tip Uy (m)", "tip twist (deg)"))):
            axes[k, 0].plot(h.t, x, lw=0.8, label=lab)
            axes[k, 0].set_ylabel(name)
            f, a = spectrum(h.t, x)
            keep = f <= 30
            axes[k, 1].plot(f[keep], a[keep], lw=0.8, label=lab)
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("frequency (Hz)")
    axes[0, 0].legend(fontsize=7)
    for a in axes.flat:
        a.grid(True, alpha=0.3)
    paths.append(_save(fig, out / "flutter_transients.png"))
    return paths


def plot_lco(out: Path, probe) -> Path:  # type: ignore[no-untyped-def]
    """Tip Uz, Uy and twist of a long transient above the flutter boundary (the limit cycle)."""
    plt = _plt()
    h = probe.history
    fig, axes = plt.subplots(3, 1, figsize=(8, 5.5), sharex=True)
    for a, x, name in zip(axes, (h.tip_displacement[:, 2], h.tip_displacement[:, 1], np.degrees(h.tip_twist)),
                          ("tip Uz (m)", "tip Uy (m)", "tip twist (deg)")):
        a.plot(h.t, x, lw=0.7)
        a.set_ylabel(name)
        a.grid(True, alpha=0.3)
    axes[0].set_title(f"{probe.probe.speed:.2f} m/s")
    axes[-1].set_xlabel("t (s)")
    return _save(fig, out / "flutter_lco.png")


def plot_vg(out: Path, doc: dict) -> Path:  # type: ignore[type-arg]
    """V-g and V-f branches of a ``flexwing analyze flutter-linear`` JSON (the paper's Fig. 17)."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(8, 3.2))
    for b in doc["branches"]:
        lab = f"mode {b['mode'] + 1} ({b.get('kind', '')})"
        a1.plot(b["speed"], b["damping"], lw=1, label=lab)
        a2.plot(b["speed"], b["frequency_hz"], lw=1, label=lab)
    a1.axhline(0, color="k", lw=0.8)
    a1.set_ylim(-1.0, 0.5)
    a1.set_xlabel("speed (m/s)")
    a1.set_ylabel("damping g")
    a2.set_xlabel("speed (m/s)")
    a2.set_ylabel("frequency (Hz)")
    a1.legend(fontsize=7)
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    return _save(fig, out / "flutter_linear_vg.png")


def plot_gust(out: Path, cases: Sequence[GustCase]) -> list[Path]:
    """Curvature histories at the FBG stations (Fig. 25) and tip Uz with its FFT (Fig. 26)."""
    plt = _plt()
    paths = []
    n = len(cases)
    fig, axes = plt.subplots(n, 2, figsize=(9, 2.6 * n), squeeze=False)
    for i, c in enumerate(cases):
        h = c.history
        axes[i, 0].plot(h.t, h.tip_displacement[:, 2], lw=0.8)
        axes[i, 0].set_ylabel(f"{c.frequency_hz:g} Hz: tip Uz (m)")
        f, a = spectrum(h.t[h.t >= h.t[-1] / 2], h.tip_displacement[h.t >= h.t[-1] / 2, 2])
        keep = f <= 10
        axes[i, 1].plot(f[keep], a[keep], lw=0.8)
        axes[i, 1].set_ylabel("amplitude (m)")
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("frequency (Hz)")
    for a in axes.flat:
        a.grid(True, alpha=0.3)
    paths.append(_save(fig, out / "gust_tip_uz.png"))
    fig, axes = plt.subplots(n, 1, figsize=(6, 2.4 * n), squeeze=False)
    for i, c in enumerate(cases):
        for j, s in enumerate(c.stations):
            axes[i, 0].plot(c.history.t, c.curvature_series[:, j], lw=0.8, label=f"s/L={s:g}")
        axes[i, 0].set_ylabel(f"{c.frequency_hz:g} Hz: kappa2 (1/m)")
        axes[i, 0].grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=5)
    axes[-1, 0].set_xlabel("t (s)")
    paths.append(_save(fig, out / "gust_curvature.png"))
    return paths


__all__ = ["plot_lco", "plot_vg", "plot_flutter", "plot_gust", "plot_static"]


def plot_lco_branches(out: Path, doc: dict, sweep, conv: Sequence = ()) -> list[Path]:  # type: ignore[type-arg, no-untyped-def]
    """Limit-cycle amplitude (tip Uz, twist) against speed from an ``analyze lco`` document: the up
    sweep filled, the down sweep open; circles saturated, triangles down decayed, triangles up still
    growing, squares irregular (bursting); a red cross on every transient outside the model's validity
    (``invalid_reason``), the speeds of the sustained ones shaded, and a red dotted line at the
    smallest oscillation at which a transient left the model. And
    the tip Uz transients of the smallest disturbance on the up sweep (with the dt / 2 check)."""
    plt = _plt()
    paths = []
    marker = {"lco": "o", "decay": "v", "growing": "^", "irregular": "s"}
    amps = sorted({b["amplitude_in"] for b in doc["branches"]})
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for key, ax, label in (("tip_uz_amplitude", axes[0], "tip Uz amplitude (m)"),
                           ("twist_amplitude_deg", axes[1], "tip twist amplitude (deg)")):
        for i, a in enumerate(amps):
            col = colours[i % len(colours)]
            for direction, fill, ls in (("up", col, "-"), ("down", "none", "--")):
                pts = sorted((b for b in doc["branches"] if b["amplitude_in"] == a and b["direction"] == direction),
                             key=lambda b: b["speed"])
                if not pts:
                    continue
                ax.plot([b["speed"] for b in pts], [b[key] for b in pts], ls, color=col, lw=0.8,
                        label=f"{direction}, from {a:g} 1/(m s)")
                for b in pts:
                    ax.plot(b["speed"], b[key], marker[b["state"]], mfc=fill, mec=col, ms=6)
                    if not b["valid"]:
                        ax.plot(b["speed"], b[key], "x", color="red", ms=9, mew=1.2)
        bad = [b["speed"] for b in doc["branches"] if b["state"] != "decay" and not b["valid"]]
        if bad:
            ax.axvspan(min(bad), max(bad) + 1e-9, color="red", alpha=0.07, lw=0)
        limit = doc["validity"][{"tip_uz_amplitude": "smallest_invalid_tip_uz_amplitude",
                                 "twist_amplitude_deg": "smallest_invalid_twist_amplitude_deg"}[key]]
        if limit is not None:  # the size of oscillation at which the transients left the model
            ax.axhline(limit, color="red", ls=":", lw=1.0)
        ax.set_xlabel("speed (m/s)")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=6)
    fig.suptitle(f"{doc['bifurcation']}; red x / shade: outside the model (attached flow, fixed wake); "
                 "red dotted: the size at which the model was left", fontsize=8)
    paths.append(_save(fig, out / "lco_amplitude.png"))
    small = amps[0] if amps else None
    runs = [r for r in sweep.runs if r.direction == "up" and r.amplitude_in == small]
    if runs:
        fig, ax = plt.subplots(figsize=(8, 3.6))
        for r in runs:
            h = r.history
            ax.plot(h.t, h.tip_displacement[:, 2], lw=0.7, label=f"{r.speed:g} m/s ({r.heave.state})")
        for r in list(conv)[1:]:
            h = r.history
            ax.plot(h.t, h.tip_displacement[:, 2], "k:", lw=0.7, label=f"{r.speed:g} m/s, dt {r.dt * 1e3:g} ms")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("tip Uz (m)")
        ax.set_title(f"up sweep from {small:g} 1/(m s)", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6)
        paths.append(_save(fig, out / "lco_transients.png"))
    return paths
