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
    #: s, the first stamp of /gust/field with a non-zero gust at the wing; None: it never came
    gust_arrival: float | None = None
    #: why a gust may not have come: "none" (no gust), or when it was due (from the config)
    gust_due: str = "none"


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
    arrival = None
    for m in read_messages(bag, ["/wing/state", "/sdt/shape", "/gust/field"]):
        try:
            msg = m.decode()
        except BagError as exc:
            raise BagError(f"{bag}: {exc}") from None
        stamp = time_to_ns(msg.header.stamp)
        if m.topic == "/gust/field":
            if arrival is None and msg.w_ref != 0.0:
                arrival = stamp * 1e-9
            continue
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
    return ComparisonData(t, stations, truth, sdt, str(first.method), cfg.wing.span, arrival, _gust_due(cfg))


def _gust_due(cfg: Any) -> str:
    """When the config's gust reaches the wing, in words: a sinusoidal gust starts at the end
    of the settle time and convects over gust.distance; 1-cos and sampled gusts are given at the
    wing itself."""
    from flexwing_ros.config import tunnel_speed

    g = cfg.gust
    if g is None or g.kind == "none" or cfg.tunnel is None:
        return "none"
    start = cfg.tunnel.settle_time
    if g.kind == "sinusoidal":
        travel = g.distance / tunnel_speed(cfg.tunnel, start)
        return (f"the blades start at tunnel.settle_time = {start:g} s and their gust needs about "
                f"gust.distance / speed = {travel:.3g} s more to reach the wing")
    if g.kind == "one_minus_cosine":
        return f"the gust starts at tunnel.settle_time = {start:g} s"
    nonzero = [row[0] for row in g.samples if row[1] != 0.0]
    return f"the first non-zero gust sample is at t = {nonzero[0]:g} s" if nonzero else "every gust sample is zero"


#: The unit of each number in ``flexwing compare --json``: Uz (flapwise) errors unless in ``chordwise``.
COMPARE_UNITS = {
    "samples": "count (SDT scans matched with a truth state)", "tip_rms_error": "m", "tip_max_error": "m",
    "tip_peak_truth": "m", "tip_oscillation_amplitude": "m", "tip_rms_error_fraction_of_peak": "1",
    "phase_lag": "s", "stations": "1 (fraction of span)", "station_rms_errors": "m", "station_max_errors": "m",
    "chordwise": "m (Uy: tip_rms_error, tip_max_error, tip_peak_truth)",
}


def comparison_metrics(data: ComparisonData) -> dict[str, Any]:
    """The JSON of ``flexwing compare``: tip errors (m), peak truth, per-station errors, phase lag."""
    uniform = data.t.size > 2 and np.allclose(np.diff(data.t), np.diff(data.t).mean(), rtol=1e-6)
    metrics: RunMetrics = compare_run(data.t if uniform else np.arange(data.t.size, dtype=float),
                                      data.truth[:, :, 2], data.sdt[:, :, 2])
    chord = compare_run(data.t if uniform else np.arange(data.t.size, dtype=float), data.truth[:, :, 1], data.sdt[:, :, 1])
    oscillates = metrics.oscillation_amplitude > max(10 * metrics.tip_rms_error, 1e-3 * metrics.peak_truth)
    note = None
    if not uniform:
        note = "the SDT scans are not evenly spaced in time"
    elif not oscillates:
        end = float(data.t[-1])
        if data.gust_due == "none":
            note = "there is no gust (gust.kind none) and the tip does not oscillate above the SDT error"
        elif data.gust_arrival is None or data.gust_arrival >= end:
            note = (f"the run ended at {end:.3f} s, before the gust reached the wing ({data.gust_due}): "
                    "run longer")
        else:
            note = (f"the tip's oscillation ({metrics.oscillation_amplitude * 1e3:.3g} mm half peak-to-peak, gust at "
                    f"the wing from {data.gust_arrival:.3f} s) is not above 10 x the SDT's rms error "
                    f"({metrics.tip_rms_error * 1e3:.3g} mm)")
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
        "phase_lag": metrics.phase_lag if uniform and oscillates else None,
        "phase_lag_note": note,  # why phase_lag is null (None when it was measured)
        "stations": data.stations,
        "station_rms_errors": metrics.station_rms_errors,
        "station_max_errors": metrics.station_max_errors,
        "chordwise": {"tip_rms_error": chord.tip_rms_error, "tip_max_error": chord.tip_max_error,
                      "tip_peak_truth": chord.peak_truth},
        "units": COMPARE_UNITS,
    }


@dataclass(frozen=True)
class Instruments:
    """What the rig's instruments recorded, for the figures of ``flexwing compare --plots``; an
    instrument the run did not have is None."""

    adxl: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None  # t, measured (T,3), t_state, exact (S,3); m/s^2, S
    fbg: tuple[np.ndarray, list[str], np.ndarray, np.ndarray] | None  # t, grating ids, shift (T,G) nm, valid (T,G)
    servo: tuple[np.ndarray, np.ndarray, np.ndarray] | None  # t, commanded, achieved blade angle (rad)
    field: tuple[np.ndarray, np.ndarray] | None  # t, w_ref at the wing's leading edge (m/s)


def load_instruments(bag: str | Path) -> Instruments:
    """The ADXL345 (Imu, m/s^2 in its frame) beside the exact specific force at the sensor (from
    each /wing/state, as the ADXL345 node computes it before its filter, quantization and noise),
    the FBG wavelength shifts, the gust servo and the gust at the wing. The caller has verified
    the bag (load_comparison)."""
    from flexwing_ros.config import bag_config

    cfg = bag_config(bag)
    topics = ["/sensors/adxl345/imu", "/sensors/fbg", "/gust/servo", "/gust/field"]
    station = None
    if cfg.sensors is not None and cfg.sensors.adxl345 is not None and not cfg.wing.rigid:
        from flexwing_ros.assembly import adxl345, structural_model
        from flexwing_ros.core.rig.adxl345 import StationForce

        beam = structural_model(cfg).beam
        sensor = adxl345(cfg)
        e, sigma = beam.locate(np.array([sensor.settings.station * cfg.wing.span]))
        station = StationForce(int(e[0]), float(sigma[0]), beam.sections.initial_curvature[int(e[0])],
                               sensor.offset_G, np.asarray(cfg.wing.gravity, dtype=float), sensor.C_GS)
        topics.append("/wing/state")
    rows: dict[str, list[Any]] = {t: [] for t in topics}
    for m in read_messages(bag, topics):
        msg = m.decode()
        t = time_to_ns(msg.header.stamp) * 1e-9
        if m.topic == "/sensors/adxl345/imu":
            a = msg.linear_acceleration
            rows[m.topic].append((t, a.x, a.y, a.z))
        elif m.topic == "/wing/state":
            f = station(msg.strains, msg.strain_rates, msg.strain_accelerations, msg.positions,  # type: ignore[misc]
                        msg.orientations, msg.angular_velocities, msg.accelerations, msg.angular_accelerations)
            rows[m.topic].append((t, *f))
        elif m.topic == "/sensors/fbg":
            shift = np.asarray(msg.wavelengths, float) - np.asarray(msg.nominal_wavelengths, float)
            rows[m.topic].append((t, list(msg.grating_ids), shift, np.asarray(msg.valid, bool)))
        elif m.topic == "/gust/servo":
            rows[m.topic].append((t, msg.commanded_angle, msg.blade_angle))
        else:
            rows[m.topic].append((t, msg.w_ref))

    def table(topic: str) -> np.ndarray | None:
        return np.array(rows[topic], dtype=float) if rows.get(topic) else None

    imu, exact = table("/sensors/adxl345/imu"), table("/wing/state")
    adxl = (imu[:, 0], imu[:, 1:], exact[:, 0], exact[:, 1:]) if imu is not None and exact is not None else None
    fbg = None
    if rows["/sensors/fbg"]:
        scans = rows["/sensors/fbg"]
        ids = scans[0][1]
        same = [r for r in scans if r[1] == ids]  # the grating layout is fixed for a run
        fbg = (np.array([r[0] for r in same]), ids, np.array([r[2] for r in same]), np.array([r[3] for r in same]))
    servo = table("/gust/servo")
    field = table("/gust/field")
    return Instruments(adxl, fbg, (servo[:, 0], servo[:, 1], servo[:, 2]) if servo is not None else None,
                       (field[:, 0], field[:, 1]) if field is not None else None)


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def comparison_plots(data: ComparisonData, out: Path, bag: str | Path | None = None) -> list[Path]:
    """Tip Uz over time (SDT and truth), its error, the spanwise shape at the peak, the SDT error
    along the span and, given the ``bag``, a figure per instrument (:func:`instrument_plots`)."""
    plt = _pyplot()
    paths = []
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(data.t, data.truth[:, -1, 2] * 1e3, label="truth (solver)", lw=1.5)
    a1.plot(data.t, data.sdt[:, -1, 2] * 1e3, "--", label=f"SDT ({data.method})", lw=1.2)
    a1.set_ylabel("tip Uz (mm)")
    # above the axes, never over the signal (the gust's troughs fill every corner of the plot)
    a1.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=2, frameon=False, borderaxespad=0.2)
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
    # SDT error along the span, over the whole run
    err = data.sdt - data.truth
    fig, ax = plt.subplots(figsize=(8, 4))
    for c, (comp, name) in enumerate(((2, "Uz flapwise"), (1, "Uy chordwise"))):
        rms = np.sqrt(np.mean(err[:, :, comp] ** 2, axis=0)) * 1e3
        peak = np.max(np.abs(err[:, :, comp]), axis=0) * 1e3
        ax.plot(x, rms, "o-", color=f"C{c}", label=f"{name}: rms")
        ax.plot(x, peak, "^:", color=f"C{c}", label=f"{name}: max |error|")
    ax.set_xlabel("span station (m)")
    ax.set_ylabel("|SDT - truth| (mm)")
    ax.set_xlim(0, data.span)
    ax.set_ylim(bottom=0)
    ax.set_title(f"SDT ({data.method}) error along the span, {data.t.size} scans")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    paths.append(out / "sdt_error_span.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)
    if bag is not None:
        paths.extend(instrument_plots(load_instruments(bag), out))
    return paths


def instrument_plots(inst: Instruments, out: Path) -> list[Path]:
    """adxl345.png (each axis against the exact specific force), fbg_wavelengths.png (the shift of
    every grating), gust.png (servo angles and the gust at the wing)."""
    plt = _pyplot()
    paths = []
    if inst.adxl is not None:
        t, meas, ts, exact = inst.adxl
        fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
        for i, (ax, axis) in enumerate(zip(axes, "xyz")):
            ax.plot(t, meas[:, i], color="C1", lw=0.8, alpha=0.7, label="ADXL345 (filtered, quantized, noisy)")
            # on top: the truth stays visible through the sensor's noise
            ax.plot(ts, exact[:, i], color="k", lw=1.2, zorder=3, label="exact specific force at the sensor")
            ax.set_ylabel(f"{axis}$_S$ (m/s$^2$)")
            ax.grid(alpha=0.3)
        axes[0].legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=2, frameon=False, fontsize=8)
        axes[-1].set_xlabel("time (s)")
        fig.tight_layout()
        paths.append(out / "adxl345.png")
        fig.savefig(paths[-1], dpi=120)
        plt.close(fig)
    if inst.fbg is not None:
        t, ids, shift, valid = inst.fbg
        fig, ax = plt.subplots(figsize=(8, 4.5))
        for g, name in enumerate(ids):
            y = np.where(valid[:, g], shift[:, g] * 1e3, np.nan)  # dropped-out peaks left as gaps
            ax.plot(t, y, lw=1, label=name)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("Bragg wavelength shift (pm)")
        ax.set_title("FBG gratings: measured minus nominal wavelength")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=min(5, len(ids)), loc="lower left", bbox_to_anchor=(0.0, 1.08), frameon=False)
        fig.tight_layout()
        paths.append(out / "fbg_wavelengths.png")
        fig.savefig(paths[-1], dpi=120)
        plt.close(fig)
    if inst.servo is not None or inst.field is not None:
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
        if inst.servo is not None:
            t, cmd, ach = inst.servo
            a1.plot(t, np.degrees(cmd), color="0.5", lw=1.5, label="commanded")
            a1.plot(t, np.degrees(ach), color="C0", lw=1, label="achieved (servo, linkage)")
            a1.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=2, frameon=False, fontsize=8)
        a1.set_ylabel("blade angle (deg)")
        a1.grid(alpha=0.3)
        if inst.field is not None:
            t, w = inst.field
            a2.plot(t, w, color="C2", lw=1)
        a2.set_ylabel("gust at the wing's\nleading edge (m/s)")
        a2.set_xlabel("time (s)")
        a2.grid(alpha=0.3)
        fig.tight_layout()
        paths.append(out / "gust.png")
        fig.savefig(paths[-1], dpi=120)
        plt.close(fig)
    return paths


__all__ = ["COMPARE_UNITS", "ComparisonData", "Instruments", "comparison_metrics", "comparison_plots", "instrument_plots",
           "load_comparison", "load_instruments"]
