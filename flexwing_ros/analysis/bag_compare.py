"""SDT against truth from a recorded tunnel run (``flexwing compare``).

The truth is the structural solver's own state (/wing/state): at every SDT output station its
displacement comes from the exact kinematics of the constant-strain beam (the bag's config rebuilds
the same beam). The SDT shape (/sdt/shape) carries the stamp of the FBG scan it was built from,
which is the stamp of the beam state that scan sampled, so the two are matched stamp by stamp.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flexwing_ros.bag import read_messages, verify_bag
from flexwing_ros.core.rig.compare import RunMetrics, compare_run
from flexwing_ros.errors import BagError
from flexwing_ros.msgs import time_to_ns


@dataclass(frozen=True)
class ComparisonData:
    """Matched histories: times (T,), stations (K,), displacements (T, K, 3) of truth and SDT."""

    t: np.ndarray
    stations: np.ndarray
    truth: np.ndarray
    sdt: np.ndarray
    method: str
    span: float


def load_comparison(bag: str | Path) -> ComparisonData:
    """Read a bag's /wing/state and /sdt/shape and evaluate the truth at the SDT stations.

    Raises:
        BagError: the bag is missing data, a chunk fails its CRC or a message does not decode
            (never numbers from damaged data).
    """
    from flexwing_ros.assembly import structural_model
    from flexwing_ros.config import bag_config
    from flexwing_ros.convert import beam_state_of

    cfg = bag_config(bag)
    verify_bag(bag)  # every chunk's CRC first: a damaged chunk is an error naming its topics and times
    beam = structural_model(cfg).beam
    states: dict[int, Any] = {}
    shapes: dict[int, Any] = {}
    for m in read_messages(bag, ["/wing/state", "/sdt/shape"]):
        try:
            msg = m.decode()
        except BagError as exc:
            raise BagError(f"{bag}: {exc}") from None
        stamp = time_to_ns(msg.header.stamp)
        (states if m.topic == "/wing/state" else shapes)[stamp] = msg
    if not shapes:
        raise BagError(f"{bag} has no /sdt/shape messages (was the SDT node running?)")
    if not states:
        raise BagError(f"{bag} has no /wing/state messages: no truth to compare with")
    stamps = sorted(set(shapes) & set(states))
    if not stamps:
        raise BagError(f"{bag}: no /sdt/shape stamp matches a /wing/state stamp")
    first = shapes[stamps[0]]
    stations = np.asarray(first.stations, dtype=float)
    s = stations * cfg.wing.span
    x0 = beam.kinematics_at(np.zeros(beam.n_dof), None, None, s).positions
    truth = np.empty((len(stamps), s.size, 3))
    sdt = np.empty_like(truth)
    for i, stamp in enumerate(stamps):
        st = beam_state_of(beam, states[stamp])
        truth[i] = beam.kinematics_at(st.q, None, None, s).positions - x0
        sdt[i] = np.asarray(shapes[stamp].displacements, dtype=float).reshape(-1, 3)
    t = np.array(stamps, dtype=float) * 1e-9
    return ComparisonData(t, stations, truth, sdt, str(first.method), cfg.wing.span)


def comparison_metrics(data: ComparisonData) -> dict[str, Any]:
    """The JSON of ``flexwing compare``: tip errors (m), peak truth, per-station errors, phase lag."""
    uniform = data.t.size > 2 and np.allclose(np.diff(data.t), np.diff(data.t).mean(), rtol=1e-6)
    metrics: RunMetrics = compare_run(data.t if uniform else np.arange(data.t.size, dtype=float),
                                      data.truth[:, :, 2], data.sdt[:, :, 2])
    chord = compare_run(data.t if uniform else np.arange(data.t.size, dtype=float), data.truth[:, :, 1], data.sdt[:, :, 1])
    return {
        "method": data.method,
        "samples": metrics.samples,
        "tip_rms_error": metrics.tip_rms_error,
        "tip_max_error": metrics.tip_max_error,
        "tip_peak_truth": metrics.peak_truth,
        "tip_oscillation_amplitude": metrics.oscillation_amplitude,
        "tip_rms_error_fraction_of_peak": metrics.tip_rms_fraction,
        # a lag means something only for a real oscillation: one well above the SDT error and the
        # numerical noise floor (otherwise the correlation peak is wherever the noise puts it)
        "phase_lag": metrics.phase_lag if uniform and metrics.oscillation_amplitude > max(
            10 * metrics.tip_rms_error, 1e-3 * metrics.peak_truth) else None,
        "stations": data.stations,
        "station_rms_errors": metrics.station_rms_errors,
        "station_max_errors": metrics.station_max_errors,
        "chordwise": {"tip_rms_error": chord.tip_rms_error, "tip_max_error": chord.tip_max_error,
                      "tip_peak_truth": chord.peak_truth},
    }


def comparison_plots(data: ComparisonData, out: Path) -> list[Path]:
    """Tip Uz over time (SDT and truth), its error, and the spanwise shape at the peak."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(data.t, data.truth[:, -1, 2] * 1e3, label="truth (solver)", lw=1.5)
    a1.plot(data.t, data.sdt[:, -1, 2] * 1e3, "--", label=f"SDT ({data.method})", lw=1.2)
    a1.set_ylabel("tip Uz (mm)")
    a1.legend()
    a1.grid(alpha=0.3)
    a2.plot(data.t, (data.sdt[:, -1, 2] - data.truth[:, -1, 2]) * 1e3, color="C3", lw=1)
    a2.set_ylabel("SDT - truth (mm)")
    a2.set_xlabel("time (s)")
    a2.grid(alpha=0.3)
    fig.tight_layout()
    paths.append(out / "tip_uz.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)
    k = int(np.argmax(np.abs(data.truth[:, -1, 2])))
    fig, ax = plt.subplots(figsize=(8, 4))
    x = data.stations * data.span
    ax.plot(np.concatenate([[0], x]), np.concatenate([[0], data.truth[k, :, 2]]) * 1e3, "o-", label="truth")
    ax.plot(np.concatenate([[0], x]), np.concatenate([[0], data.sdt[k, :, 2]]) * 1e3, "s--", label="SDT")
    ax.set_xlabel("span station (m)")
    ax.set_ylabel("Uz (mm)")
    ax.set_title(f"spanwise shape at the peak tip deflection, t = {data.t[k]:.3f} s")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    paths.append(out / "shape_at_peak.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)
    return paths


__all__ = ["ComparisonData", "comparison_metrics", "comparison_plots", "load_comparison"]
