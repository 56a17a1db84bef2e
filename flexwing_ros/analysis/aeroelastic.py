"""The paper's aeroelastic analyses on a config: static aeroelastic sweep, flutter search, gust campaign.

Each returns the JSON document of its CLI command (its keys are an interface scripts rely on) together
with the core results, so that the CLI, the reproduction report and the tests share one code path.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from flexwing_ros.config import Config
from flexwing_ros.core.aero import SinusoidalGust
from flexwing_ros.core.aeroelastic.flutter import (
    FlutterProbe, FlutterResult, FlutterSettings, flutter_boundary, probe_from_static,
)
from flexwing_ros.core.aeroelastic.lco import (
    ATTACHED_FLOW_ALPHA_DEG, WAKE_ROW_EXCURSION, LCORun, LCOSettings, LCOSweep, lco_sweep, run_lco,
)
from flexwing_ros.core.aeroelastic.gust_response import CURVATURE_STATIONS, GustCase, curvature_at, gust_response
from flexwing_ros.core.aeroelastic.model import AeroelasticModel
from flexwing_ros.core.aeroelastic.static import StaticAeroResult, solve_static_aero
from flexwing_ros.core.richardson import richardson
from flexwing_ros.errors import ConvergenceError, UsageError

from flexwing_ros.assembly import build_model, gust_amplitude

log = logging.getLogger(__name__)


# ------------------------------------------------------------------------------------ static
def static_point(model: AeroelasticModel, res: StaticAeroResult) -> dict[str, Any]:
    """The JSON record of one static aeroelastic equilibrium."""
    beam = model.beam
    kap = beam.full_strains(res.q)[:, 4]
    # The fixed, flat wake and attached flow of the UVLM stop meaning much once the tip section has
    # turned far from the root's (a tip slope beyond 45 deg, or a tip moving upstream of the root):
    # such an equilibrium is computed but flagged, never passed off as a valid answer.
    tangent = res.kinematics.rotations[-1][:, 0]
    slope_deg = math.degrees(math.acos(max(-1.0, min(1.0, float(tangent[0])))))
    warnings = []
    if slope_deg > 45.0:
        warnings.append(f"tip slope {slope_deg:.0f} deg: beyond the fixed-wake, attached-flow model")
    if res.kinematics.positions[-1][0] < 0.5 * model.span:
        warnings.append("the tip has folded back past half the span: far beyond divergence")
    return {
        "speed": res.speed,
        "tip_displacement": res.tip_displacement.tolist(),
        "tip_twist_deg": math.degrees(res.tip_twist),
        "lift": res.loads.lift,
        "CL": res.loads.CL,
        "shape": res.kinematics.positions.tolist(),
        "curvature_flap": kap.tolist(),
        "curvature_stations": list(CURVATURE_STATIONS),
        "curvature_at_stations": curvature_at(model, kap, np.asarray(CURVATURE_STATIONS)).tolist(),
        "iterations": res.iterations,
        "converged": res.converged,
        "tip_slope_deg": slope_deg,
        "warnings": warnings,
    }


def static_sweep(
    cfg: Config,
    speeds: Sequence[float],
    *,
    linear: bool = False,
    model: AeroelasticModel | None = None,
    on_point: Callable[[int, StaticAeroResult], None] | None = None,
) -> tuple[dict[str, Any], list[StaticAeroResult]]:
    """Static aeroelastic equilibria at ``speeds`` (each warm-started from the previous one)."""
    model = build_model(cfg) if model is None else model
    out: list[StaticAeroResult] = []
    q = None
    for k, v in enumerate(speeds):
        if not v > 0:
            raise UsageError(f"speeds must be > 0, got {v}")
        r = solve_static_aero(model, float(v), linear=linear, q0=q)
        q = r.q
        out.append(r)
        if on_point is not None:
            on_point(k, r)
    doc = {
        "config": cfg.name,
        "linear": linear,
        "root_alpha_deg": cfg.wing.root_alpha_deg,
        "span": cfg.wing.span,
        "points": [static_point(model, r) for r in out],
    }
    return doc, out


# ------------------------------------------------------------------------------------ flutter
def probe_record(p: FlutterProbe) -> dict[str, Any]:
    return {
        "speed": p.probe.speed,
        "growth_rate": p.probe.growth_rate,
        "frequency_hz": p.probe.frequency_hz,
        "signal": p.signal,
        "rates": p.rates,
        "frequencies_hz": p.frequencies,
        "static_tip_displacement": p.static.tip_displacement.tolist(),
        "end_amplitude": {"tip_uz": p.amplitude[0], "tip_uy": p.amplitude[1], "tip_twist_deg": math.degrees(p.amplitude[2])},
        "wall_time": p.history.wall_time,
    }


def flutter_search(
    cfg: Config,
    low: float,
    high: float,
    settings: FlutterSettings,
    *,
    tolerance: float = 0.1,
    max_probes: int = 10,
    scan_step: float | None = None,
    model: AeroelasticModel | None = None,
    on_probe: Callable[[FlutterProbe], None] | None = None,
    workers: int = 1,
    scheduler: str | None = None,
) -> tuple[dict[str, Any], FlutterResult]:
    """The time-domain nonlinear flutter boundary between ``low`` and ``high`` m/s.

    ``workers`` > 1 runs the scan's transients on that many workers of an embedded Dask cluster,
    ``scheduler`` on the workers of that Dask scheduler: the same probes and numbers as
    ``workers`` 1 (see :func:`~flexwing_ros.core.aeroelastic.flutter.flutter_boundary`)."""
    if not 0 < low < high:
        raise UsageError(f"need 0 < LO < HI, got {low} {high}")
    model = build_model(cfg) if model is None else model
    search = functools.partial(flutter_boundary, model, low, high, settings, tolerance=tolerance,
                               max_probes=max_probes, scan_step=scan_step, on_probe=on_probe)
    if workers > 1 or scheduler is not None:
        from flexwing_ros.cluster import dask_client

        with dask_client(workers, scheduler) as (client, info):
            [shared] = client.scatter([model], broadcast=True, hash=False)  # sent once, not with each probe

            def submit(v: float, st: FlutterSettings, static: Any) -> Any:
                return client.submit(probe_from_static, shared, v, st, static, pure=False)

            res = search(workers=max(1, int(info["workers"])), submit=submit)
    else:
        res = search()
    b = res.boundary
    doc = {
        "config": cfg.name,
        "flutter_speed": b.speed,
        "flutter_frequency_hz": b.frequency_hz,
        "method": "time-domain",
        "status": b.status,
        "bracket": None if b.bracket is None else list(b.bracket),
        # which mode the crossing was interpolated on, or why it was not ("mode-lost")
        "mode_tracking": None if b.tracking is None else b.tracking.record(),
        "probes": [probe_record(p) for p in res.probes],
        # the limit-cycle amplitude only where the oscillation has saturated (the last two seconds
        # of the fastest unstable probe within 10 %); otherwise null, with the still-growing
        # amplitude at the end of that probe under "lco" for information
        "lco_amplitude": float(res.lco_amplitude[0]) if res.lco_amplitude is not None and res.lco_saturated else None,
        "lco_saturated": bool(res.lco_saturated),
        "lco": None if res.lco_amplitude is None else {
            "speed": res.lco_speed, "tip_uz": res.lco_amplitude[0], "tip_uy": res.lco_amplitude[1],
            "tip_twist_deg": math.degrees(res.lco_amplitude[2]), "saturated": res.lco_saturated,
        },
        "scan_step": scan_step,
        "settings": {"duration": settings.duration, "dt": settings.dt, "disturbance": settings.disturbance,
                     "skip": settings.skip, "subiterations": settings.subiterations},
        "wall_time": sum(p.history.wall_time for p in res.probes),
    }
    return doc, res


#: The dt refinement of :func:`flutter_convergence`: each step half the previous one.
REFINEMENT_RATIO = 2.0
#: The coupled scheme's order of accuracy in dt: the loose coupling lags the loads by one step, and
#: with the predictor-corrector what stays first order is the UVLM's time discretization (the wake
#: shed in rows |V| dt long); docs/reproduction.md measures 0.93 with 3 sub-iterations on meng2021.
FORMAL_ORDER = 1.0


def convergence_steps(dt: float) -> tuple[float, float, float]:
    """The three time steps of :func:`flutter_convergence` about ``dt``: 2 dt, dt, dt / 2.

    The given step stays in the sequence (the search the user would run anyway, whose keys the JSON
    keeps), one coarser step costs half of it and one finer twice: 3.5 searches' worth of time
    steps, where dt, dt / 2, dt / 4 would cost 7."""
    r = REFINEMENT_RATIO
    return (dt * r, dt, dt / r)


def flutter_convergence(
    cfg: Config,
    low: float,
    high: float,
    settings: FlutterSettings,
    *,
    model: AeroelasticModel | None = None,
    on_search: Callable[[int, float], Callable[[FlutterProbe], None] | None] | None = None,
    **search: Any,
) -> tuple[dict[str, Any], FlutterResult | None]:
    """The flutter boundary at dt = 2, 1 and 1/2 ``settings.dt`` and its Richardson limit dt -> 0.

    Each step runs :func:`flutter_search` (the same range, search options ``search`` and
    sub-iterations); :func:`~flexwing_ros.core.richardson.richardson` gives the observed order,
    the extrapolated speed and frequency and their uncertainty. A search that finds no crossing,
    or fails, leaves its step without a value: nothing is extrapolated then, and the reason is
    recorded. Returns the document of the search at ``settings.dt`` (every key of
    :func:`flutter_search`) with ``converged_flutter_speed``, ``converged_flutter_frequency_hz``,
    ``numerical_uncertainty`` (m/s), ``numerical_uncertainty_frequency_hz`` and ``convergence``
    (the steps, one record per search, the orders, corrections, safety factors and statuses),
    and that search's result (None when it failed).

    ``on_search(k, dt)`` is called before the k-th search and returns its ``on_probe`` (or None).
    """
    model = build_model(cfg) if model is None else model
    steps = convergence_steps(settings.dt)
    runs: list[dict[str, Any]] = []
    base: tuple[dict[str, Any], FlutterResult] | None = None
    for k, dt in enumerate(steps):
        st = dataclasses.replace(settings, dt=dt)
        on_probe = None if on_search is None else on_search(k, dt)
        t0 = time.perf_counter()
        try:
            doc, res = flutter_search(cfg, low, high, st, model=model, on_probe=on_probe, **search)
        except UsageError:
            raise
        except (ConvergenceError, ValueError, FloatingPointError) as exc:  # a computation that failed
            log.warning("flutter search at dt = %g s failed: %s", dt, exc)
            runs.append({"dt": dt, "speed": None, "frequency_hz": None, "status": "failed", "reason": str(exc),
                         "bracket": None, "probe_count": 0, "search_wall_time": time.perf_counter() - t0})
            continue
        if k == 1:
            base = (doc, res)
        found = doc["flutter_speed"] is not None
        runs.append({"dt": dt, "speed": doc["flutter_speed"], "frequency_hz": doc["flutter_frequency_hz"],
                     "status": doc["status"],
                     "reason": None if found else f"no crossing in [{low:g}, {high:g}] m/s ({doc['status']})",
                     "bracket": doc["bracket"], "probe_count": len(doc["probes"]),
                     "search_wall_time": time.perf_counter() - t0})
    speed = richardson([r["speed"] for r in runs], ratio=REFINEMENT_RATIO, formal_order=FORMAL_ORDER)
    freq = richardson([r["frequency_hz"] for r in runs], ratio=REFINEMENT_RATIO, formal_order=FORMAL_ORDER)
    warnings = []
    for r in runs:
        if r["reason"]:
            warnings.append(f"dt = {r['dt']:g} s: {r['reason']}")
    tol = search.get("tolerance")
    diffs = [abs(b["speed"] - a["speed"]) for a, b in zip(runs, runs[1:])
             if a["speed"] is not None and b["speed"] is not None]
    if tol is not None and diffs and min(diffs) < tol:
        warnings.append(f"the speeds at consecutive steps differ by {min(diffs):.3g} m/s, less than the search "
                        f"tolerance {tol:g} m/s: the observed order is at the mercy of the search; give a smaller "
                        "--tolerance")
    convergence = {
        "dt_sequence": list(steps),
        "refinement_ratio": REFINEMENT_RATIO,
        "formal_order": FORMAL_ORDER,
        "subiterations": settings.subiterations,
        "runs": runs,
        "speed_status": speed.status, "speed_reason": speed.reason, "speed_order": speed.order,
        "speed_order_used": speed.order_used, "speed_correction": speed.correction,
        "speed_safety_factor": speed.safety_factor,
        "frequency_status": freq.status, "frequency_reason": freq.reason, "frequency_order": freq.order,
        "frequency_order_used": freq.order_used, "frequency_correction_hz": freq.correction,
        "frequency_safety_factor": freq.safety_factor,
        "uncertainty_definition": "safety factor x |extrapolated - finest-step value| (Roache's grid convergence "
                                  "index of the finest step): 1.25 where the observed order is within 10 % of the "
                                  "formal one, else 3 with the order min(max(0.5, p), formal)",
        "warnings": warnings,
    }
    if base is not None:
        out, res = dict(base[0]), base[1]
    else:  # the search at the given step failed: its keys, empty
        out, res = {"config": cfg.name, "flutter_speed": None, "flutter_frequency_hz": None, "method": "time-domain",
                    "status": "failed", "bracket": None, "probes": [], "lco_amplitude": None, "lco_saturated": False,
                    "lco": None, "scan_step": search.get("scan_step"),
                    "settings": {"duration": settings.duration, "dt": settings.dt, "disturbance": settings.disturbance,
                                 "skip": settings.skip, "subiterations": settings.subiterations},
                    "wall_time": 0.0}, None
    out.update(converged_flutter_speed=speed.value, converged_flutter_frequency_hz=freq.value,
               numerical_uncertainty=speed.uncertainty, numerical_uncertainty_frequency_hz=freq.uncertainty,
               convergence=convergence)
    return out, res


# ------------------------------------------------------------------------------------ gust
def gust_campaign(
    cfg: Config,
    speed: float,
    frequencies: Sequence[float],
    *,
    duration: float,
    dt: float,
    subiterations: int = 0,
    amplitude: float | None = None,
    model: AeroelasticModel | None = None,
    callback: Callable[[int, float, int, int], None] | None = None,
    workers: int = 1,
    scheduler: str | None = None,
) -> tuple[dict[str, Any], list[GustCase]]:
    """Steady gust responses at ``speed`` for each frequency (the paper's Figs. 25-26, Table 3).

    ``amplitude`` (m/s) overrides the gust amplitude at the wing (default :func:`gust_amplitude`).
    ``callback(case_index, frequency, step, n_steps)`` reports progress. ``workers`` > 1 (an
    embedded Dask cluster) or ``scheduler`` (a Dask scheduler's address) runs the frequencies in
    parallel, each from the same static equilibrium: the same cases and numbers as one by one
    (progress is then reported once per finished frequency).
    """
    model = build_model(cfg) if model is None else model
    for f in frequencies:
        if not f > 0:
            raise UsageError(f"frequencies must be > 0, got {f}")
    static = solve_static_aero(model, speed)
    le_y = float(model.layout.xi[0])
    jobs = []
    for f in frequencies:
        w = gust_amplitude(cfg, speed, f) if amplitude is None else float(amplitude)
        field = SinusoidalGust(amplitude=w, frequency_hz=float(f), convection_speed=float(speed),
                               reference_y=le_y, start_time=0.0)
        jobs.append((speed, field, float(f), {"gust_amplitude": w, "duration": duration, "dt": dt,
                                              "subiterations": subiterations, "static": static}))
    cases: list[GustCase] = []
    if (workers > 1 or scheduler is not None) and len(jobs) > 1:
        from flexwing_ros.cluster import dask_client

        with dask_client(workers, scheduler) as (client, _):
            [shared] = client.scatter([model], broadcast=True, hash=False)
            futures = [client.submit(gust_response, shared, *job[:3], pure=False, **job[3]) for job in jobs]
            for i, fut in enumerate(futures):
                cases.append(fut.result())
                if callback is not None:
                    callback(i, jobs[i][2], 1, 1)
    else:
        for i, (v, field, f, kw) in enumerate(jobs):
            cb = None if callback is None else (lambda k, n, s, i=i, f=f: callback(i, f, k, n))
            cases.append(gust_response(model, v, field, f, callback=cb, **kw))
    doc = {
        "config": cfg.name,
        "speed": speed,
        "curvature_stations": list(CURVATURE_STATIONS),
        "cases": [
            {
                "frequency_hz": c.frequency_hz,
                "gust_amplitude": c.gust_amplitude,
                "tip_uz_amplitude": c.tip_uz_amplitude,
                "tip_uz_mean": c.tip_uz_mean,
                "curvature_amplitude": c.curvature_amplitude.tolist(),
                "curvature_mean": c.curvature_mean.tolist(),
                "fit_periods": c.periods,
                "wall_time": c.history.wall_time,
            }
            for c in cases
        ],
        "settings": {"duration": duration, "dt": dt, "subiterations": subiterations},
    }
    return doc, cases


# ------------------------------------------------------------------------------------ limit cycles
#: How the down sweep starts each speed (the JSON's ``down_sweep``).
DOWN_SWEEP_START = ("each speed continued from the previous (faster) speed's final state of the same disturbance's "
                    "chain, taken at mid-stroke of its last window (the tip nearest its mean); the UVLM restarted "
                    "steady on the wing there, its fixed wake laid at the new speed's static equilibrium; the first "
                    "down speed continues from the up sweep's fastest")


def _first_loss(v: Any) -> tuple[float | None, float | None, float | None]:
    """(time, tip Uz amplitude, twist amplitude) when a transient first left the model (either limit)."""
    return v.lost_at, v.lost_at_tip_uz_amplitude, v.lost_at_twist_amplitude


def _limit_record(limit: tuple[float | None, float | None, float | None] | None, name: str) -> dict[str, Any]:
    """When (s) and at what size (tip Uz m, twist deg) a transient first passed one validity limit."""
    t, uz, tw = limit if limit is not None else (None, None, None)
    return {f"{name}_lost_at": t, f"{name}_lost_tip_uz_amplitude": uz,
            f"{name}_lost_twist_amplitude_deg": None if tw is None else math.degrees(tw)}


def lco_record(model: AeroelasticModel, run: LCORun) -> dict[str, Any]:
    """The JSON record of one transient of :func:`lco_analysis` (a ``branches`` entry)."""
    v = run.validity
    static_warnings = static_point(model, run.static)["warnings"]
    reasons = list(v.reasons) + [f"static equilibrium: {w}" for w in static_warnings]
    h = run.history
    return {
        "direction": run.direction,
        "speed": run.speed,
        "amplitude_in": run.amplitude_in,
        "dt": run.dt,
        "state": run.heave.state,
        "tip_uz_amplitude": run.heave.amplitude,
        "twist_amplitude_deg": math.degrees(run.twist_amplitude),
        "growth_rate": run.heave.growth_rate if math.isfinite(run.heave.growth_rate) else None,
        "window_amplitudes": list(run.heave.window_amplitudes),
        "static_tip_displacement": run.static.tip_displacement.tolist(),
        "static_tip_twist_deg": math.degrees(run.static.tip_twist),
        "alpha_max_deg": v.alpha_max_deg,
        "alpha_geometric_max_deg": v.alpha_geometric_max_deg,
        "te_excursion": v.te_excursion,
        "wake_row_length": v.wake_row_length,
        "te_excursion_rows": v.te_excursion / v.wake_row_length,
        # when (s) and at what size of oscillation the transient first left the model, anywhere in it
        **_limit_record(_first_loss(v), "validity"),
        "validity_lost_by": v.lost_by,
        "validity_limits": {name: {"t": lt, "tip_uz_amplitude": la,
                                   "twist_amplitude_deg": None if lw is None else math.degrees(lw)}
                            for name, (lt, la, lw) in v.limits.items()},
        "valid": not reasons,
        "invalid_reason": "; ".join(reasons) if reasons else None,
        "failure": h.failure,
        "wall_time": h.wall_time,
    }


#: The amplitudes :func:`dt_convergence_record` extrapolates: (JSON key of a run, what it is). The
#: end amplitudes are a limit cycle's only where every run ends on one. The size at which the
#: growing oscillation passed the attached-flow limit is read during the growth, so it compares
#: across any end state; the fixed-wake limit is not extrapolated: it is one wake row, |V| dt, so
#: it tightens with the step by construction.
LCO_CONVERGED_KEYS = (("tip_uz_amplitude", "end amplitude, tip Uz, m"),
                       ("twist_amplitude_deg", "end amplitude, tip twist, deg"),
                       ("attached_flow_lost_tip_uz_amplitude", "tip Uz amplitude when attached flow was left, m"),
                       ("attached_flow_lost_twist_amplitude_deg", "twist amplitude when attached flow was left, deg"))


def dt_convergence_record(runs: Sequence[LCORun]) -> dict[str, Any]:
    """The ``dt_convergence`` record of ``analyze lco``: one speed and disturbance at dt, dt / 2, ...

    ``status``: ``compared`` when every run ends on a limit cycle, ``not-a-cycle`` when they all end
    alike otherwise (the amplitudes are then a transient's), ``state-changed`` when the time step
    decides the end state. ``relative_change_*`` compare the two finest runs. With three runs or
    more, the three finest are extrapolated (Richardson, first order: the coupled scheme's
    :data:`FORMAL_ORDER`) for each amplitude A of :data:`LCO_CONVERGED_KEYS`: the end amplitudes
    only when ``compared``, the size at which attached flow was left always (it is read during
    the growth); keys ``extrapolated_A``, ``A_uncertainty``, ``A_order``, ``A_status``,
    ``A_reason``."""
    def rel(a: float | None, b: float | None) -> float | None:
        if a is None or b is None:
            return None
        return abs(b - a) / max(abs(a), abs(b)) if max(abs(a), abs(b)) > 0 else None

    states = [r.heave.state for r in runs]
    if all(s == "lco" for s in states):
        status, reason = "compared", None
    elif len(set(states)) == 1:
        status, reason = "not-a-cycle", f"every run ends '{states[0]}': the amplitudes are transients'"
    else:
        status, reason = "state-changed", ("the end state changes with the time step ("
                                           + ", ".join(f"dt {r.dt * 1e3:g} ms '{r.heave.state}'" for r in runs)
                                           + "): the time step decides the state here")
    recs = [{"dt": r.dt, "state": r.heave.state, "tip_uz_amplitude": r.heave.amplitude,
             "twist_amplitude_deg": math.degrees(r.twist_amplitude),
             "growth_rate": r.heave.growth_rate if math.isfinite(r.heave.growth_rate) else None,
             # the size at which the growing oscillation left the model: read in the growth,
             # before any saturation, so comparable even where the end states differ
             **_limit_record(_first_loss(r.validity), "validity"),
             **_limit_record(r.validity.limits.get("attached_flow"), "attached_flow"),
             **_limit_record(r.validity.limits.get("fixed_wake"), "fixed_wake"),
             "wall_time": r.history.wall_time} for r in runs]
    same = status == "compared"
    fine, finest = recs[-2], recs[-1]
    out: dict[str, Any] = {
        "status": status,
        "reason": reason,
        "speed": runs[0].speed,
        "amplitude_in": runs[0].amplitude_in,
        "dt_sequence": [r.dt for r in runs],
        "runs": recs,
        "relative_change_tip_uz": rel(fine["tip_uz_amplitude"], finest["tip_uz_amplitude"]),
        "relative_change_twist": rel(fine["twist_amplitude_deg"], finest["twist_amplitude_deg"]),
        "relative_change_validity_lost_tip_uz": rel(fine["validity_lost_tip_uz_amplitude"],
                                                    finest["validity_lost_tip_uz_amplitude"]),
        "relative_change_attached_flow_lost_tip_uz": rel(fine["attached_flow_lost_tip_uz_amplitude"],
                                                         finest["attached_flow_lost_tip_uz_amplitude"]),
    }
    if len(runs) == 2:
        # first order in dt (the coupled scheme's, FORMAL_ORDER), not verified by a third step
        out["extrapolated_tip_uz_amplitude"] = 2 * finest["tip_uz_amplitude"] - fine["tip_uz_amplitude"] if same else None
        out["extrapolated_twist_amplitude_deg"] = (2 * finest["twist_amplitude_deg"] - fine["twist_amplitude_deg"]
                                                   if same else None)
        return out
    # flat keys, one set per amplitude (the units map gives each key one unit: a record per
    # amplitude would put an order and an amplitude under one key)
    for key, what in LCO_CONVERGED_KEYS:
        if key in ("tip_uz_amplitude", "twist_amplitude_deg") and not same:
            e = None
            status, reason = "not-a-cycle", "the runs do not all end on a limit cycle: no end amplitude to converge"
        elif all(r[key] is None for r in recs[-3:]):
            e = None
            status, reason = "missing", "no run passed the attached-flow limit"
        else:
            e = richardson([r[key] for r in recs[-3:]], ratio=REFINEMENT_RATIO, formal_order=FORMAL_ORDER)
            status, reason = e.status, e.reason
        out[f"extrapolated_{key}"] = None if e is None else e.value
        out[f"{key}_uncertainty"] = None if e is None else e.uncertainty
        out[f"{key}_order"] = None if e is None else e.order
        out[f"{key}_status"] = status
        out[f"{key}_reason"] = f"{what}: {reason}"
    return out


def lco_analysis(
    cfg: Config,
    speeds: Sequence[float],
    amplitudes: Sequence[float],
    settings: LCOSettings,
    *,
    model: AeroelasticModel | None = None,
    convergence_speed: float | None = None,
    check_convergence: bool = True,
    convergence_levels: int = 2,
    on_run: Callable[[LCORun], None] | None = None,
) -> tuple[dict[str, Any], LCOSweep, list[LCORun]]:
    """Limit-cycle amplitude against speed, up and down (:func:`~flexwing_ros.core.aeroelastic.lco.lco_sweep`),
    the kind of bifurcation and the hysteresis, the model's validity along each cycle, and the
    amplitude's time-step convergence at one speed (dt, dt / 2, ... : ``convergence_levels`` steps).

    The convergence check runs at ``convergence_speed`` (default: the lowest up-sweep speed where
    the smallest disturbance ends on a limit cycle, else the lowest where any does), from its
    static equilibrium with the smallest disturbance, at dt / 2, dt / 4, ..., beside the sweep's
    run at dt (:func:`dt_convergence_record` reads them). Returns the JSON document, the sweep and
    the convergence runs ([dt run, dt / 2 run, ...] or []).
    """
    if convergence_levels < 2:
        raise UsageError(f"--convergence-levels must be >= 2 (dt and dt / 2 at least), got {convergence_levels}")
    speeds = [float(v) for v in speeds]
    if not speeds or any(not v > 0 for v in speeds) or any(b <= a for a, b in zip(speeds, speeds[1:])):
        raise UsageError(f"speeds must be positive and increasing, got {speeds}")
    if not amplitudes or any(not (math.isfinite(a) and a > 0) for a in amplitudes):
        raise UsageError(f"amplitudes must be positive, got {list(amplitudes)}")
    if convergence_speed is not None and not any(abs(v - convergence_speed) < 1e-9 for v in speeds):
        raise UsageError(f"--convergence-speed {convergence_speed:g} is not one of the sweep's speeds {speeds}")
    model = build_model(cfg) if model is None else model
    amplitudes = sorted(float(a) for a in amplitudes)
    t0 = time.perf_counter()
    sweep = lco_sweep(model, speeds, amplitudes, settings, on_run=on_run)
    bif = sweep.bifurcation()
    records = [lco_record(model, r) for r in sweep.runs]
    conv: dict[str, Any]
    conv_runs: list[LCORun] = []
    small = amplitudes[0]
    ups = [r for r in sweep.runs if r.direction == "up"]
    if convergence_speed is None:
        pick = [r for r in ups if r.heave.state == "lco" and r.amplitude_in == small] or \
               [r for r in ups if r.heave.state == "lco"]
        base = min(pick, key=lambda r: r.speed) if pick else None
    else:
        base = next((r for r in ups if abs(r.speed - convergence_speed) < 1e-9 and r.amplitude_in == small), None)
    if not check_convergence:
        conv = {"status": "skipped", "reason": "not asked for"}
    elif base is None:
        conv = {"status": "skipped", "reason": "no transient of the up sweep ended on a limit cycle"}
    else:
        conv_runs = [base]
        for k in range(1, convergence_levels):
            fine = run_lco(model, base.speed, dataclasses.replace(settings, dt=settings.dt / REFINEMENT_RATIO ** k),
                           base.static,
                           amplitude_in=base.amplitude_in)
            if on_run is not None:
                on_run(fine)
            conv_runs.append(fine)
        conv = dt_convergence_record(conv_runs)
    sustained_invalid = [r for r in records if r["direction"] == "up" and r["state"] != "decay" and not r["valid"]]
    sustained_valid = [r for r in records if r["direction"] == "up" and r["state"] != "decay" and r["valid"]]
    doc = {
        "config": cfg.name,
        "speeds": speeds,
        "amplitudes": amplitudes,
        "settings": {"duration": settings.duration, "dt": settings.dt, "subiterations": settings.subiterations,
                     "window": settings.window, "rate_tolerance": settings.rate_tolerance,
                     "decay_fraction": settings.decay_fraction, "fit_windows": settings.fit_windows,
                     "floor": settings.floor, "irregular_windows": settings.irregular_windows,
                     "irregular_jump": settings.irregular_jump},
        "disturbance": "initial rate of every bending strain (kappa2, kappa3), 1/(m s), about the static equilibrium",
        "down_sweep": DOWN_SWEEP_START,
        "criteria": {
            "attached_flow_alpha_deg": ATTACHED_FLOW_ALPHA_DEG,
            "attached_flow": "the tip section's effective angle of attack (root angle + tip twist - atan(tip heave "
                             "rate / V)) stays within this over the last window: a thin section near Re 1e5 stalls "
                             "statically at 8-11 deg, and the UVLM has no separation",
            "wake_row_excursion": WAKE_ROW_EXCURSION,
            "fixed_wake": "the trailing edge's largest excursion normal to the fixed wake's sheet from where the "
                          "wake was laid (the static equilibrium's trailing edge) stays within this many wake rows (|V| dt): the first row, joining the moving edge "
                          "to the fixed sheet, is then tilted less than 45 deg",
            "static": "the static equilibrium's own warnings (tip slope beyond 45 deg, tip folded back)",
        },
        "branches": records,
        "bifurcation": bif.kind,
        "bifurcation_reason": bif.reason,
        # whether every transient that did not decay stayed within the model: if not, the kind (and
        # any hysteresis) is the model's, at amplitudes where it no longer stands for the wing
        "bifurcation_within_validity": all(r["valid"] for r in records if r["state"] != "decay"),
        "onset_speed": bif.onset_speed,
        "last_decay_speed": bif.last_decay_speed,
        "zero_amplitude_speed": bif.zero_amplitude_speed,
        "hysteresis": bif.hysteresis,
        "validity": {
            # the smallest oscillation (tip Uz, half peak-to-peak over a window) at which any transient
            # left the model: the amplitudes the model can be trusted with lie below it
            # (over the up sweep: its transients start from rest at the equilibrium and grow through it)
            "smallest_invalid_tip_uz_amplitude": min((r["validity_lost_tip_uz_amplitude"] for r in records
                                                      if r["direction"] == "up"
                                                      and r["validity_lost_tip_uz_amplitude"] is not None), default=None),
            "smallest_invalid_twist_amplitude_deg": min((r["validity_lost_twist_amplitude_deg"] for r in records
                                                         if r["direction"] == "up"
                                                         and r["validity_lost_twist_amplitude_deg"] is not None),
                                                        default=None),
            "first_invalid_speed": min((r["speed"] for r in sustained_invalid), default=None),
            "last_valid_speed": max((r["speed"] for r in sustained_valid), default=None),
            "invalid_count": sum(1 for r in records if not r["valid"]),
        },
        "dt_convergence": conv,
        "wall_time": time.perf_counter() - t0,
    }
    return doc, sweep, conv_runs


def boundary_from_records(doc: dict[str, Any]) -> dict[str, Any]:
    """Re-derive ``flutter_speed``, ``flutter_frequency_hz``, ``bracket``, ``status`` and
    ``mode_tracking`` of a flutter JSON from its probes (the same bracketing and mode tracking as
    :func:`flutter_search`), e.g. for an older JSON."""
    from flexwing_ros.core.aeroelastic.boundary import Probe, tracked_boundary

    probes = tuple(Probe(p["speed"], p["growth_rate"], p["frequency_hz"],
                         {"signal": p["signal"], "rates": p["rates"], "frequencies": p["frequencies_hz"]})
                   for p in doc["probes"])
    stable = [p for p in probes if p.growth_rate <= 0]
    unstable = [p for p in probes if p.growth_rate > 0]
    if not stable or not unstable:
        return doc
    first = min(u.speed for u in unstable)  # the lowest unstable speed: the boundary lies below it
    lo = max((p for p in stable if p.speed < first), key=lambda p: p.speed, default=None)
    if lo is None:
        return doc
    hi = min((p for p in unstable if p.speed > lo.speed), key=lambda p: p.speed)
    b = tracked_boundary((lo.speed, hi.speed), probes)
    out = dict(doc)
    out.update(flutter_speed=b.speed, flutter_frequency_hz=b.frequency_hz, bracket=list(b.bracket or ()),
               status=b.status, mode_tracking=None if b.tracking is None else b.tracking.record())
    return out


__all__ = ["FORMAL_ORDER", "LCO_CONVERGED_KEYS", "REFINEMENT_RATIO", "boundary_from_records", "convergence_steps", "flutter_convergence",
           "flutter_search", "gust_campaign", "lco_analysis", "lco_record", "probe_record", "static_point", "static_sweep"]
