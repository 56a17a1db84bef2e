"""Section G of the SDT accuracy study: the paper's gust case through the coupled solver.

The tunnel graph (the same nodes ``flexwing run`` uses: static aeroelastic equilibrium, then the
UVLM-beam time domain in the gust of the rig's generator) is run at 14 m/s for each gust
frequency; the recorded truth strains are then read again, offline, by FBG interrogators of several noise levels (the
grating model and seed of the FBG node, scans numbered from the start of the gust phase, so the
noise draws are not the recorded run's) and rebuilt by every SDT method, against the
truth displacements at the SDT output stations from the exact beam kinematics.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from flexwing_ros.config import Config, load_config
from flexwing_ros.core.rig.compare import compare_run
from flexwing_ros.core.rig.sdt import METHODS, output_fractions


def gust_case_study(
    cfg: Config | str | Path,
    *,
    frequencies: tuple[float, ...] = (1.0, 2.0, 3.0),
    gust_duration: float = 3.0,
    noise_pm: tuple[float, ...] = (0.0, 1.0, 5.0),
    progress: Any = None,
    workers: int = 1,
    scheduler: str | None = None,
) -> dict[str, Any]:
    """Run the gust case for each frequency and score every SDT method at each noise level.

    Returns rows ``{frequency_hz, noise_pm, method, tip_rms_pct_of_peak, tip_rms_pct_of_amplitude,
    tip_max_error_mm, peak_truth_mm, amplitude_mm, phase_lag_ms}`` (the error over the gust phase,
    after the tunnel's settling time). ``workers`` > 1 (an embedded Dask cluster) or ``scheduler``
    runs the frequencies in parallel, one tunnel run each: the same rows, in the same order.
    """
    base = load_config(cfg) if not isinstance(cfg, Config) else cfg
    settle = base.tunnel.settle_time if base.tunnel is not None else 0.0
    duration = settle + gust_duration
    rows: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    if (workers > 1 or scheduler is not None) and len(frequencies) > 1:
        from flexwing_ros.cluster import dask_client

        with dask_client(workers, scheduler) as (client, _):
            futures = [client.submit(frequency_rows, base, f, duration, noise_pm, pure=False) for f in frequencies]
            for f, fut in zip(frequencies, futures):
                rows += fut.result()
                if progress is not None:
                    progress(f)
    else:
        for f in frequencies:
            rows += frequency_rows(base, f, duration, noise_pm)
            if progress is not None:
                progress(f)
    return {"rows": rows, "speed": base.tunnel.speed if base.tunnel else None, "gust_duration": gust_duration,
            "settle": settle, "elapsed_s": time.perf_counter() - t0, "config": base.name,
            "stations": list(base.sensors.fbg.stations)}


def frequency_rows(base: Config, f: float, duration: float, noise_pm: tuple[float, ...]) -> list[dict[str, Any]]:
    """The tunnel run at gust frequency ``f`` and its SDT scores at each noise level and method."""
    from flexwing_ros import assembly
    from flexwing_ros.assembly import structural_model
    from flexwing_ros.bag import read_topic
    from flexwing_ros.convert import beam_state_of
    from flexwing_ros.tunnel_graph import run_tunnel

    settle = base.tunnel.settle_time if base.tunnel is not None else 0.0
    beam = structural_model(base).beam
    span = base.wing.span
    s_edges = np.linspace(0.0, span, base.wing.elements + 1)
    out_fr = output_fractions(base.sdt.output_stations if base.sdt else 20)
    s_out = out_fr * span
    x0 = beam.kinematics_at(np.zeros(beam.n_dof), None, None, s_out).positions
    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        cfg_f = replace(base, gust=replace(base.gust, frequency_hz=f), run=replace(base.run, duration=duration))
        bag = Path(tmp) / f"gust-{f:g}hz"
        run_tunnel(cfg_f, bag)
        states = [beam_state_of(beam, m) for m in read_topic(bag, "/wing/state")]
    keep = [st for st in states if st.t >= settle - 1e-9]
    t = np.array([st.t for st in keep])
    truth = np.array([beam.kinematics_at(st.q, None, None, s_out).positions - x0 for st in keep])
    strains = [beam.full_strains(st.q) for st in keep]
    for noise in noise_pm:
        fbg_cfg = replace(cfg_f, sensors=replace(cfg_f.sensors, fbg=replace(cfg_f.sensors.fbg, noise_pm=noise)))
        fbg = assembly.fbg_interrogator(fbg_cfg)
        measured = np.array([fbg.measure(k, tk, fbg.surface_strains(e, s_edges)).strains
                             for k, (tk, e) in enumerate(zip(t, strains))])
        for method in METHODS:
            sdt = assembly.shape_sensing(replace(cfg_f, sdt=replace(cfg_f.sdt, method=method)))
            rec = np.array([sdt.reconstruct(row).displacements for row in measured])
            m = compare_run(t, truth[:, :, 2], rec[:, :, 2])
            rows.append({
                "frequency_hz": f, "noise_pm": noise, "method": method,
                "tip_rms_pct_of_peak": 100 * m.tip_rms_fraction,
                "tip_rms_pct_of_amplitude": 100 * m.tip_rms_fraction_of_amplitude,
                "tip_max_error_mm": 1e3 * m.tip_max_error, "peak_truth_mm": 1e3 * m.peak_truth,
                "amplitude_mm": 1e3 * m.oscillation_amplitude, "phase_lag_ms": 1e3 * m.phase_lag,
            })
    return rows


def render_gust_section(res: dict[str, Any] | None) -> str:
    """Markdown of section G."""
    s = ["## G. The gust case (coupled solver)\n"]
    if res is None:
        s.append("_Not run (`--no-gust`)._\n")
        return "\n".join(s)
    s.append(
        f"The tunnel graph of `{res['config']}` (`flexwing run`'s nodes: static aeroelastic equilibrium, then the "
        f"UVLM-beam time domain in the rig's gust) at {res['speed']:g} m/s, {res['gust_duration']:g} s of gust after "
        f"{res['settle']:g} s of settling, gratings at {res['stations']} (the paper's five), the FBG model of the run "
        "with the noise below (1 pm quantization). Errors of tip Uz over the gust phase; 'peak' is the largest tip "
        "deflection (static plus oscillation), 'amplitude' half its peak-to-peak. Goal: tip RMS <= 2 % of the peak.\n"
    )
    s.append("| gust Hz | noise pm | method | tip RMS % of peak | tip RMS % of amplitude | max error mm | peak mm | amplitude mm | lag ms |")
    s.append("|---|---|---|---|---|---|---|---|---|")
    for r in res["rows"]:
        s.append(f"| {r['frequency_hz']:g} | {r['noise_pm']:g} | {r['method']} | {r['tip_rms_pct_of_peak']:.3f} | "
                 f"{r['tip_rms_pct_of_amplitude']:.2f} | {r['tip_max_error_mm']:.3f} | {r['peak_truth_mm']:.1f} | "
                 f"{r['amplitude_mm']:.2f} | {r['phase_lag_ms']:+.3f} |")
    best = [r for r in res["rows"] if r["method"] == "curvature" and r["noise_pm"] == 1.0]
    if best:
        worst = max(best, key=lambda r: r["tip_rms_pct_of_peak"])
        verdict = "meets" if worst["tip_rms_pct_of_peak"] <= 2.0 else "misses"
        s.append(f"\nWith `curvature` and 1 pm noise the worst case is {worst['tip_rms_pct_of_peak']:.2f} % of the peak "
                 f"({worst['frequency_hz']:g} Hz): the paper's layout {verdict} the 2 % goal on the gust case.\n")
    s.append(f"_Gust-case time: {res['elapsed_s']:.0f} s._\n")
    return "\n".join(s)


__all__ = ["gust_case_study", "render_gust_section"]
