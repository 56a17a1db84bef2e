"""Every `--json` output carries a `units` map naming the unit of each of its numeric keys."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from flexwing_ros.commands.units import KEY_UNITS, numeric_keys, units_for, with_units

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "config" / "meng2021.yaml"
SMALL = ROOT / "test" / "nodes" / "small.yaml"


CASES = {
    "modal": ["modal", CONFIG, "--modes", "3"],
    "static": ["static", CONFIG, "--tip-force", "0", "0", "1", "--steps", "2"],
    "transient": ["transient", SMALL, "--tip-force-amplitude", "0", "0", "0.1", "--frequency", "5", "--duration", "0.01"],
    "aero": ["aero", CONFIG, "--speed", "14", "--alpha-deg", "3", "--unsteady", "0.01"],
    "static-aero": ["static-aero", SMALL, "--speeds", "10"],
    "flutter-linear": ["flutter-linear", SMALL, "--speeds", "10", "12", "--points", "2", "--modes", "2"],
    "flutter-linear-each": ["flutter-linear", SMALL, "--speeds", "10", "12", "--points", "2", "--modes", "2",
                            "--about", "each"],
    "flutter-linear-state-space": ["flutter-linear", SMALL, "--speeds", "10", "12", "--points", "2", "--modes", "2",
                                   "--about", "each", "--method", "state-space", "--dt", "0.004"],
    "lco": ["lco", SMALL, "--speeds", "10", "11", "--step", "1", "--amplitudes", "0.02", "--duration", "0.3",
            "--window", "0.1", "--convergence-speed", "10"],
    "gust": ["gust", "SINUSOIDAL", "--speed", "14", "--frequencies", "50", "--duration", "0.04"],
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_analysis_json_has_a_unit_for_every_number(name, run_cli, tmp_path):
    import yaml

    out = tmp_path / "a.json"
    sinusoidal = tmp_path / "sinusoidal.yaml"  # the small wing in a sinusoidal gust
    data = yaml.safe_load(SMALL.read_text())
    data["gust"] = {"kind": "sinusoidal", "frequency_hz": 50.0}
    sinusoidal.write_text(yaml.safe_dump(data))
    args = [sinusoidal if a == "SINUSOIDAL" else a for a in CASES[name]]
    code, _, err = run_cli("analyze", *args, "--json", out)
    assert code == 0, err
    doc = json.loads(out.read_text())
    missing = numeric_keys(doc, set()) - set(doc["units"])
    assert not missing, f"{name}: no unit for {sorted(missing)}"
    assert all(doc["units"][k] == KEY_UNITS[k] for k in doc["units"])


def test_a_mapping_under_a_key_with_a_unit_has_that_unit():
    """flutter's per-signal rates: 1/s by signal name, while tip_uz itself (an amplitude) is m."""
    doc = {"rates": {"tip_uz": -1.56, "tip_twist": -0.9}, "frequencies_hz": {"tip_uz": 9.9}}
    assert units_for(doc) == {"rates": "1/s", "frequencies_hz": "Hz"}
    assert numeric_keys(doc, set()) == {"rates", "frequencies_hz"}
    doc["end_amplitude"] = {"tip_uz": 0.01}
    assert units_for(doc) == {"rates": "1/s", "frequencies_hz": "Hz", "tip_uz": "m"}  # end_amplitude's own keys


def test_units_map_lists_only_the_keys_present():
    doc = {"speed": 14.0, "cases": [{"frequency_hz": 2.0, "name": "x"}], "label": "a"}
    assert units_for(doc) == {"speed": "m/s", "frequency_hz": "Hz"}
    assert with_units(doc)["speed"] == 14.0 and list(with_units(doc))[-1] == "units"
