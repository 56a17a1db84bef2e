"""`flexwing config schema` lists allowed values and YAML defaults; `config check` reports every error."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from flexwing_ros.config import DEFAULT_CONFIG, config_from_dict, parse_yaml, schema_lines
from flexwing_ros.errors import ConfigError

REPO = Path(__file__).resolve().parent.parent


def _line(key: str) -> str:
    return next(line for line in schema_lines() if line.startswith(key + " "))


def test_schema_text_lists_the_allowed_values_of_every_enumerated_key():
    assert _line("gust.kind").endswith("[one of: sinusoidal, one_minus_cosine, sampled, none]")
    assert "[one of: curvature, curvature_linear, ko]" in _line("sdt.method")
    assert "[one of: horseshoe, none]" in _line("aero.far_wake")
    assert "[one of: inproc, dds, ros]" in _line("run.transport")
    assert "[one of: linear, element]" in _line("sensors.fbg.strain_field")
    assert "[one of: 2, 4, 8, 16]" in _line("sensors.adxl345.range_g")
    assert "[items each one of: flap, flap+, flap-, edge, edge+, edge-]" in _line("sensors.fbg.faces")
    assert "[items each one of: tunnel, gust_generator, aero, structure," in _line("run.dds.containers")


def test_schema_text_prints_defaults_as_yaml():
    assert _line("wing.section[].EA").startswith("wing.section[].EA (default null):")
    assert _line("wing.rigid").startswith("wing.rigid (default false):")
    assert _line("gust.finite_span").startswith("gust.finite_span (default true):")
    assert _line("gust.kind").startswith("gust.kind (default sinusoidal):")
    assert _line("sensors.fbg.stations").startswith("sensors.fbg.stations (default [0.1, 0.3, 0.5, 0.7, 0.9]):")
    assert not any("None" in line.split(":")[0] or "'" in line.split(":")[0] for line in schema_lines())


def test_json_schema_lists_the_enums_and_validates_the_shipped_configs(run_cli):
    code, out, _ = run_cli("config", "schema", "--format", "json")
    assert code == 0
    doc = json.loads(out)
    gust = doc["properties"]["gust"]["anyOf"][0]["properties"]
    assert gust["kind"]["enum"] == ["sinusoidal", "one_minus_cosine", "sampled", "none"]
    assert doc["properties"]["run"]["properties"]["transport"]["enum"] == ["inproc", "dds", "ros"]
    jsonschema = pytest.importorskip("jsonschema")
    jsonschema.Draft202012Validator.check_schema(doc)
    for path in sorted((REPO / "config").glob("*.yaml")):
        jsonschema.validate(yaml.safe_load(path.read_text()), doc)
    bad = yaml.safe_load(DEFAULT_CONFIG.read_text())
    bad["gust"]["kind"] = "square"
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, doc)
    bad = yaml.safe_load(DEFAULT_CONFIG.read_text())
    bad.setdefault("sensors", {}).setdefault("fbg", {})["faces"] = ["top"]  # config check refuses it too
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, doc)


BAD = """\
name: bad
wing:
  span: 1.0
  chord: 0.1
  elements: -3
  spna: 1
  section: {EA: 1.0e7, GJ: 1.0, EI_flap: 1.0, EI_chord: 1.0, mass: 1.0}
gust:
  kind: square
sensors:
  adxl345:
    range_g: 3
run:
  transport: carrier-pigeon
"""


def test_config_check_reports_every_error_one_line_each(tmp_path, run_cli):
    path = tmp_path / "bad.yaml"
    path.write_text(BAD)
    code, out, err = run_cli("config", "check", path)
    assert code == 2 and out == ""
    lines = err.splitlines()
    assert "Traceback" not in err
    errors = [line for line in lines if line.startswith("flexwing: error: ")]
    keys = [line.removeprefix(f"flexwing: error: {path}: ").split(":")[0] for line in errors]
    assert keys == ["wing.spna", "wing.elements", "gust.kind", "sensors.adxl345.range_g", "run.transport"]
    assert lines[-1] == f"flexwing: 5 errors in {path}"


def test_other_commands_and_the_api_still_name_the_first_error(tmp_path, run_cli):
    path = tmp_path / "bad.yaml"
    path.write_text(BAD)
    code, _out, err = run_cli("run", path, "--duration", "0.01")
    assert code == 2 and err.count("\n") == 1 and "wing.spna: unknown key" in err
    with pytest.raises(ConfigError) as info:
        config_from_dict(parse_yaml(BAD, "bad"))  # YAML 1.2, as configs are read
    assert str(info.value).startswith("wing.spna: unknown key")
    assert len(info.value.errors) == 5


def test_a_valid_section_beside_a_wrong_one_is_still_cross_checked():
    data = yaml.safe_load(DEFAULT_CONFIG.read_text())
    data["tunnel"]["schedule"] = [{"t": 0.0, "speed": 10.0}]  # beside speed: exactly one of the two
    data["gust"]["kind"] = "square"
    with pytest.raises(ConfigError) as info:
        config_from_dict(data)
    assert [e.split(":")[0] for e in info.value.errors] == ["tunnel", "gust.kind"]
