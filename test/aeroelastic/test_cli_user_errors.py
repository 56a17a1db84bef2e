"""User mistakes in the aeroelastic analyses are one-line errors with exit 2 (no traceback)."""

from __future__ import annotations

from pathlib import Path

import pytest

CONFIG = Path(__file__).resolve().parents[2] / "config" / "meng2021.yaml"


@pytest.mark.parametrize(("args", "message"), [
    (["gust", CONFIG, "--speed", "-14", "--frequencies", "2"], "--speed must be a positive number"),
    (["gust", CONFIG, "--speed", "14", "--frequencies", "2", "--duration", "-1"], "--duration must be a positive number"),
    (["gust", CONFIG, "--speed", "14", "--frequencies", "2", "--duration", "0.1"], "shorter than two periods"),
    (["gust", CONFIG, "--speed", "14", "--frequencies", "2", "--dt", "0"], "--dt must be a positive number"),
    (["gust", CONFIG, "--speed", "14", "--frequencies", "0"], "--frequencies must be a positive number"),
    (["flutter", CONFIG, "--speeds", "14", "20", "--scan-step", "-1"], "--scan-step must be >= 0"),
    (["flutter", CONFIG, "--speeds", "14", "20", "--duration", "0"], "--duration must be a positive number"),
    (["static-aero", CONFIG, "--speeds", "-3"], "--speeds must be a positive number"),
    (["lco", CONFIG, "--speeds", "17", "21", "--step", "0"], "--step must be a positive number"),
    (["lco", CONFIG, "--speeds", "17", "21", "--step", "1", "--amplitudes", "-0.1"],
     "--amplitudes must be a positive number"),
    (["lco", CONFIG, "--speeds", "21", "17", "--step", "1"], "need LO <= HI"),
    (["lco", CONFIG, "--speeds", "17", "21", "--step", "1", "--duration", "2"], "duration >= fit_windows x window"),
    (["flutter-linear", CONFIG, "--speeds", "10", "40", "--about", "deformed", "--equilibrium-speed", "-3"],
     "--equilibrium-speed must be a positive number"),
    (["flutter-linear", CONFIG, "--speeds", "16", "24", "--about", "each", "--force-law", "eq55"],
     "--force-law eq55 needs --steady-terms"),
    (["flutter-linear", CONFIG, "--speeds", "16", "24", "--method", "state-space"],
     "--method state-space needs --about each"),
    (["flutter-linear", CONFIG, "--speeds", "16", "24", "--about", "each", "--method", "state-space",
      "--steady-terms"], "are p-k options"),
    (["flutter-linear", CONFIG, "--speeds", "16", "24", "--about", "each", "--method", "state-space",
      "--wake-delay", "centroid"], "are p-k options"),
    (["flutter-linear", CONFIG, "--speeds", "16", "24", "--about", "each", "--dt", "0.001"],
     "--dt and --subiterations are options of --method state-space"),
    (["flutter-linear", CONFIG, "--speeds", "16", "24", "--about", "each", "--subiterations", "1"],
     "--dt and --subiterations are options of --method state-space"),
    (["flutter-linear", CONFIG, "--speeds", "16", "24", "--about", "each", "--method", "state-space", "--dt", "-1"],
     "--dt must be a positive number"),
    (["lco", CONFIG, "--speeds", "17", "21", "--step", "1", "--convergence-levels", "1"],
     "--convergence-levels must be >= 2"),
])
def test_bad_arguments_exit_2_with_one_line(run_cli, args, message):
    code, _, err = run_cli("analyze", *args)
    assert code == 2 and message in err and err.count("\n") == 1 and "Traceback" not in err


def test_static_aero_far_beyond_divergence_is_flagged(run_cli, tmp_path):
    """At 50 m/s (divergence ~38 m/s) the 'equilibrium' folds the tip back: computed, but flagged."""
    import json

    code, out, err = run_cli("analyze", "static-aero", CONFIG, "--speeds", "18", "50", "--json", tmp_path / "s.json")
    assert code == 0
    points = json.loads((tmp_path / "s.json").read_text())["points"]
    assert points[0]["warnings"] == [] and points[0]["tip_slope_deg"] < 45.0  # 18 m/s: a valid 21 % deflection
    assert points[1]["warnings"] and "warning at 50 m/s" in err
