"""The ``units`` map of every ``--json`` output: the unit of each key the document holds.

One table for all commands: a key means the same thing wherever it appears (``speed`` is m/s in
flutter, gust and static-aero alike). :func:`with_units` adds ``units``, listing exactly the keys
of the document (nested ones included) that are in the table. Names and flags (strings, booleans)
have no unit; a number without one is a count, marked ``count``; ``1`` marks a dimensionless ratio.

A mapping under a key that has a unit holds numbers of that unit, keyed by what each is of:
``"rates": {"tip_uz": -1.56, "tip_twist": -0.9}`` are growth rates (1/s) by signal, not
displacements. Its inner keys are not looked up (``tip_uz`` alone is m, elsewhere).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

#: key -> unit, for every number any command writes (frames: B for vectors, docs/frames.md).
KEY_UNITS: dict[str, str] = {
    # shared
    "speed": "m/s", "speeds": "m/s", "span": "m", "density": "kg/m^3", "dt": "s", "duration": "s", "t": "s",
    "wall_time": "s", "wall_time_s": "s", "search_wall_time": "s", "elapsed_s": "s", "setup_time": "s",
    "sim_time": "s", "iterations": "count", "newton_iterations": "count", "subiterations": "count",
    "workers": "count", "samples": "count", "steps": "count", "messages": "count", "overruns": "count",
    "residual": "1 (scaled norm)", "frequency_hz": "Hz", "frequencies_hz": "Hz",
    # modal
    "energy_fractions": "1 (fraction of the mode's strain energy per kind)",
    "axial": "1 (energy fraction)", "chord": "1 (energy fraction)", "flap": "1 (energy fraction)",
    "torsion": "1 (energy fraction)",
    # static / transient (beam)
    "tip_displacement": "m (x, y, z in B)", "tip_rotation_vector": "rad (rotation vector in B)",
    "load_steps": "1 (fraction of the full load)", "tip_displacement_history": "m (x, y, z in B, per load step)",
    "force": "N (in B)", "moment": "N m (in B)",
    # aero
    "CL": "1", "CDi": "1", "CDi_trefftz": "1", "CM": "1", "lift": "N", "drag": "N", "spanwise_cl": "1",
    "spanwise_stations": "m (span station)", "alpha_deg": "deg", "panels": "count (chordwise, spanwise)",
    "reference_area": "m^2", "reference_chord": "m", "wake_rows": "count",
    # static-aero
    "root_alpha_deg": "deg", "tip_twist_deg": "deg", "shape": "m (node positions in B)",
    "curvature_flap": "1/m (kappa2 per element)", "curvature_stations": "1 (fraction of span)",
    "curvature_at_stations": "1/m", "tip_slope_deg": "deg",
    # flutter (time domain)
    "flutter_speed": "m/s", "flutter_frequency_hz": "Hz", "bracket": "m/s", "growth_rate": "1/s", "rates": "1/s",
    "static_tip_displacement": "m (x, y, z in B)", "tip_uz": "m", "tip_uy": "m", "lco_amplitude": "m (tip Uz)",
    "scan_step": "m/s", "fit_window_s": "s", "disturbance": "1/(m s) (initial bending strain rate)", "skip": "s",
    "max_frequency_jump": "1 (fraction of the frequency)", "same_mode_fraction": "1 (fraction of the frequency)",
    "unique_ratio": "1 (ratio of frequency distances)",
    # flutter --converged (the dt refinement and its Richardson extrapolation)
    "converged_flutter_speed": "m/s", "converged_flutter_frequency_hz": "Hz",
    "numerical_uncertainty": "m/s (of converged_flutter_speed)", "numerical_uncertainty_frequency_hz": "Hz",
    "dt_sequence": "s", "refinement_ratio": "1", "formal_order": "1 (order of accuracy in dt)",
    "probe_count": "count", "speed_order": "1 (observed order in dt)", "speed_order_used": "1 (order in dt)",
    "speed_correction": "m/s", "speed_safety_factor": "1", "frequency_order": "1 (observed order in dt)",
    "frequency_order_used": "1 (order in dt)", "frequency_correction_hz": "Hz", "frequency_safety_factor": "1",
    # flutter-linear
    "flutter_branch": "count (branch index)", "flutter_reduced_frequency": "1 (k = omega c / (2 V))",
    "divergence_speed": "m/s", "reduced_frequency_range": "1 (k)", "damping": "1 (g = 2 Re(s) / Im(s))",
    "mode": "count (mode index)", "below_speed": "m/s",
    "restabilization_speed": "m/s", "restabilization_frequency_hz": "Hz", "mac": "1 (modal assurance criterion)",
    "tracking_lost_at": "m/s", "flutter_bracket": "m/s", "restabilization_bracket": "m/s", "branch": "count (branch index)",
    # lco (limit cycles against speed)
    "amplitudes": "1/(m s) (initial bending strain rate)", "amplitude_in": "1/(m s) (initial bending strain rate)",
    "twist_amplitude_deg": "deg (half peak-to-peak of the tip twist, last window)",
    "window_amplitudes": "m (half peak-to-peak of tip Uz per window, oldest first)", "window": "s",
    "rate_tolerance": "1/s", "decay_fraction": "1 (fraction of the largest window amplitude)", "fit_windows": "count", "irregular_windows": "count",
    "irregular_jump": "1 (fraction of the window amplitude)",
    "floor": "m (tip Uz amplitude)", "static_tip_twist_deg": "deg", "alpha_max_deg": "deg",
    "alpha_geometric_max_deg": "deg", "te_excursion": "m (normal to the fixed wake's sheet)", "wake_row_length": "m (|V| dt)",
    "te_excursion_rows": "1 (wake rows)", "attached_flow_alpha_deg": "deg", "wake_row_excursion": "1 (wake rows)",
    "onset_speed": "m/s", "last_decay_speed": "m/s", "zero_amplitude_speed": "m/s",
    "up_down_differ_speeds": "m/s", "coexisting_speeds": "m/s", "up_lowest_sustained_speed": "m/s",
    "down_lowest_sustained_speed": "m/s", "first_invalid_speed": "m/s", "last_valid_speed": "m/s",
    "invalid_count": "count", "validity_lost_at": "s",
    "validity_lost_tip_uz_amplitude": "m (half peak-to-peak over the window ending then)",
    "validity_lost_twist_amplitude_deg": "deg (half peak-to-peak over the window ending then)",
    "smallest_invalid_tip_uz_amplitude": "m (half peak-to-peak)",
    "smallest_invalid_twist_amplitude_deg": "deg (half peak-to-peak)",
    "relative_change_tip_uz": "1 (|A(finest) - A(next)| / max, the two finest steps)",
    "relative_change_twist": "1 (|A(finest) - A(next)| / max, the two finest steps)",
    "relative_change_validity_lost_tip_uz": "1 (the two finest steps)",
    "relative_change_attached_flow_lost_tip_uz": "1 (the two finest steps)",
    "extrapolated_tip_uz_amplitude": "m (dt -> 0, first order)",
    "extrapolated_twist_amplitude_deg": "deg (dt -> 0, first order)",
    **{f"{limit}_lost_at": "s" for limit in ("attached_flow", "fixed_wake")},
    **{f"{limit}_lost_tip_uz_amplitude": "m (half peak-to-peak over the window ending then)"
       for limit in ("attached_flow", "fixed_wake")},
    **{f"{limit}_lost_twist_amplitude_deg": "deg (half peak-to-peak over the window ending then)"
       for limit in ("attached_flow", "fixed_wake")},
    "extrapolated_attached_flow_lost_tip_uz_amplitude": "m (dt -> 0, three finest steps)",
    "extrapolated_attached_flow_lost_twist_amplitude_deg": "deg (dt -> 0, three finest steps)",
    **{f"{a}_uncertainty": u for a, u in (("tip_uz_amplitude", "m (Roache's GCI)"), ("twist_amplitude_deg", "deg (Roache's GCI)"),
                                          ("attached_flow_lost_tip_uz_amplitude", "m (Roache's GCI)"),
                                          ("attached_flow_lost_twist_amplitude_deg", "deg (Roache's GCI)"))},
    **{f"{a}_order": "1 (observed order in dt)" for a in ("tip_uz_amplitude", "twist_amplitude_deg",
                                                           "attached_flow_lost_tip_uz_amplitude",
                                                           "attached_flow_lost_twist_amplitude_deg")},
    # gust
    "gust_amplitude": "m/s", "tip_uz_amplitude": "m", "tip_uz_mean": "m", "curvature_amplitude": "1/m",
    "curvature_mean": "1/m", "fit_periods": "count",
    # compare
    "tip_rms_error": "m", "tip_max_error": "m", "tip_peak_truth": "m", "tip_oscillation_amplitude": "m",
    "tip_rms_error_fraction_of_peak": "1", "phase_lag": "s", "stations": "1 (fraction of span)",
    "station_rms_errors": "m", "station_max_errors": "m",
    # sdt-study: every error is in % of the true tip deflection (docs/sdt.md)
    "ei": "N m^2", "thickness": "m", "seeds": "count", "gratings": "errors in % of the true tip deflection",
    "deflection": "errors in % of the true tip deflection", "noise": "errors in % of the true tip deflection",
    "layouts": "errors in % of the true tip deflection", "discretization": "errors in % of the true tip deflection",
    "surrogate": "errors in % of the true tip deflection", "gust": "errors in % of the true tip deflection",
}


def _covered(key: Any, value: Any) -> bool:
    """A mapping of numbers under a key with a unit: that unit covers every number in it."""
    return isinstance(value, Mapping) and str(key) in KEY_UNITS


def _keys(doc: Any, found: dict[str, None]) -> None:
    if isinstance(doc, Mapping):
        for key, value in doc.items():
            found.setdefault(str(key), None)
            if not _covered(key, value):
                _keys(value, found)
    elif isinstance(doc, (list, tuple)):
        for item in doc:
            _keys(item, found)


def _numeric(value: Any) -> bool:
    if isinstance(value, bool):
        return False
    if isinstance(value, (int, float)):
        return True
    return isinstance(value, list) and any(_numeric(v) for v in value)


def numeric_keys(doc: Any, found: set[str] | None = None) -> set[str]:
    """Every key of a JSON document (nested too, ``units`` left out) that holds a number or numbers:
    the keys its ``units`` map must name."""
    found = set() if found is None else found
    if isinstance(doc, Mapping):
        for key, value in doc.items():
            if key == "units":
                continue
            if _numeric(value) or _covered(key, value):
                found.add(str(key))
            if not _covered(key, value):
                numeric_keys(value, found)
    elif isinstance(doc, (list, tuple)):
        for item in doc:
            numeric_keys(item, found)
    return found


def units_for(doc: Mapping[str, Any]) -> dict[str, str]:
    """The unit of every key of ``doc`` (nested too) that :data:`KEY_UNITS` knows, in order."""
    found: dict[str, None] = {}
    _keys(doc, found)
    return {k: KEY_UNITS[k] for k in found if k in KEY_UNITS}


def with_units(doc: Mapping[str, Any]) -> dict[str, Any]:
    """``doc`` with its ``units`` map (its other keys unchanged)."""
    return {**doc, "units": units_for(doc)}


__all__ = ["KEY_UNITS", "numeric_keys", "units_for", "with_units"]
