"""Config input that is valid YAML 1.2 is read as such; input that would make a run (or the
loader itself) unbounded is refused in one line with its key path, before anything large exists."""

from __future__ import annotations

import copy
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from flexwing_ros.config import (
    DEFAULT_CONFIG, GUST_SAMPLES_MAX, MAX_FILE_BYTES, MAX_YAML_NODES, MEMORY_BOUND, config_from_dict, dump_yaml, estimate_run,
    json_schema, load_config, parse_yaml, schema_lines,
)
from flexwing_ros.errors import ConfigError

REPO = Path(__file__).resolve().parent.parent


def _base() -> dict:
    return yaml.safe_load(DEFAULT_CONFIG.read_text())


def _write(tmp_path: Path, text: str, name: str = "c.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _default_text_with(old: str, new: str) -> str:
    text = DEFAULT_CONFIG.read_text()
    assert text.count(old) == 1, old
    return text.replace(old, new)


# --- YAML 1.2 numbers ------------------------------------------------------------------------


@pytest.mark.parametrize(("written", "value"), [("1e7", 1e7), ("1.1e7", 1.1e7), ("2.0e4", 2.0e4), ("1E+7", 1e7)])
def test_yaml_12_exponent_numbers_are_floats(tmp_path, written, value):
    # YAML 1.1 (PyYAML) read these as strings: "expected a number, got the string '1.1e7'"
    text = _default_text_with("EA: 1.1025e+7 ", f"EA: {written} ").replace("GJ: 3.09 ", f"GJ: {written} ")
    sec = load_config(_write(tmp_path, text)).wing.section[0]
    assert sec.EA == value and sec.GJ == value and isinstance(sec.EA, float)


def test_yaml_12_negative_exponent_number_is_a_float(tmp_path):
    text = _default_text_with("    faces: [flap]\n", "    faces: [flap]\n    temperature_offset: -2.5E-3\n")
    assert load_config(_write(tmp_path, text)).sensors.fbg.temperature_offset == -2.5e-3


def test_yaml_12_numbers_of_the_issue_in_a_section(tmp_path):
    text = _default_text_with("EI_flap: 2.0672 ", "EI_flap: 2.0e4 ").replace("GJ: 3.09 ", "GJ: 1.0e4 ")
    text = text.replace("EA: 1.1025e+7 ", "EA: 1.1e7 ")
    sec = load_config(_write(tmp_path, text)).wing.section[0]
    assert (sec.EA, sec.EI_flap, sec.GJ) == (1.1e7, 2.0e4, 1.0e4)


def test_an_integer_key_takes_an_exponent_integer(tmp_path):
    cfg = load_config(_write(tmp_path, _default_text_with("elements: 16", "elements: 1.6e1")))
    assert cfg.wing.elements == 16 and isinstance(cfg.wing.elements, int)


@pytest.mark.parametrize("inf", [".inf", "-.inf", ".Inf"])
def test_yaml_infinity_is_still_refused_as_non_finite(tmp_path, inf):
    path = _write(tmp_path, _default_text_with("span: 0.9", f"span: {inf}"))
    with pytest.raises(ConfigError, match=r"wing\.span: expected a finite number, got -?inf"):
        load_config(path)


def test_duplicate_key_is_an_error_not_a_silent_overwrite(tmp_path):
    path = _write(tmp_path, _default_text_with("  span: 0.9\n", "  span: 0.9\n  span: 1.9\n"))
    with pytest.raises(ConfigError, match="malformed YAML at line .*duplicate key"):
        load_config(path)


@pytest.mark.parametrize("name", ["1e7", "0o17", "2", ".5", "true", "null", "yes", "meng-2021"])
def test_dump_reads_back_identically_under_yaml_11_and_12(name):
    data = _base()
    data["name"] = name if not name.startswith(".") else "x" + name
    cfg = config_from_dict(data)
    text = dump_yaml(cfg)
    assert config_from_dict(parse_yaml(text, "dump")) == cfg
    assert config_from_dict(yaml.safe_load(text)) == cfg  # bags store it; older readers use YAML 1.1


def test_default_configs_dump_and_reload_under_yaml_12():
    for path in sorted((REPO / "config").glob("*.yaml")):
        cfg = load_config(path)
        assert config_from_dict(parse_yaml(dump_yaml(cfg), "dump")) == cfg, path


# --- limits on size-like keys ----------------------------------------------------------------

# (key path, value, message fragment)
LIMITS = [
    ("wing.elements", 5000, "wing.elements: expected a number <= 1000 (the structure solver holds"),
    ("wing.elements", 100000, "wing.elements: expected a number <= 1000"),
    ("sdt.output_stations", 100000000, "sdt.output_stations: expected a number <= 1000"),
    ("sensors.fbg.rate_hz", 1e9, "sensors.fbg.rate_hz: expected a number <= 20000"),
    ("aero.chordwise_panels", 1000, "aero.chordwise_panels: expected a number <= 64"),
    ("aero.spanwise_panels", 100000, "aero.spanwise_panels: expected a number <= 1000"),
    ("aero.wake_length_chords", 1e6, "aero.wake_length_chords: expected a number <= 1000"),
    ("sensors.fbg.stations", [i / 5000 for i in range(5000)], "sensors.fbg.stations: expected at most 1000 entries"),
    ("sensors.fbg.channels", 10000, "sensors.fbg.channels: expected a number <= 64"),
    ("gust.samples", [[i * 1e-3, 0.0] for i in range(20001)], "gust.samples: expected at most 20000 entries"),
    ("tunnel.speed", 0, "tunnel.speed: expected a positive number, got 0"),
    ("run.duration", 1e300, "run.duration: expected a number <= 1e+06"),
    ("run.dt", 1e-9, "run.dt: expected a number >= 1e-06 (bag stamps are integer nanoseconds)"),
    ("run.blas_threads", 100000, "run.blas_threads: expected a number <= 256"),
]


@pytest.mark.parametrize(("path", "value", "message"), LIMITS, ids=[f"{p}={str(v)[:12]}" for p, v, _ in LIMITS])
def test_size_like_keys_have_limits(path, value, message):
    data = _base()
    node = data
    *parents, last = path.split(".")
    for part in parents:
        node = node[part]
    node[last] = value
    with pytest.raises(ConfigError) as info:
        config_from_dict(data)
    assert message in str(info.value)
    assert "\n" not in str(info.value) and len(str(info.value)) < 400  # one line, never the list itself


def test_schedule_speed_zero_is_refused_with_its_row():
    data = _base()
    data["tunnel"] = {"schedule": [{"t": 0, "speed": 10}, {"t": 5, "speed": 0}]}
    with pytest.raises(ConfigError, match=r"tunnel\.schedule\[1\]\.speed: expected a positive number, got 0"):
        config_from_dict(data)


def test_step_count_is_bounded_before_it_is_rounded():
    data = _base()
    data["run"].update(duration=1e5, dt=1e-5)  # 1e10 steps
    with pytest.raises(ConfigError, match=r"run\.duration: expected at most 10000000 steps"):
        config_from_dict(data)


def test_wake_rows_are_bounded():
    data = _base()
    data["aero"]["wake_length_chords"] = 1000
    data["run"].update(duration=1.0, dt=1e-4)  # 1000 x 0.1 m / (14 m/s x 1e-4 s) = 71429 rows + the far row
    with pytest.raises(ConfigError, match=r"aero\.wake_length_chords: the fixed wake would have 71430 rows"):
        config_from_dict(data)


def test_sample_rows_must_be_pairs_whatever_the_gust_kind():
    data = _base()
    data["gust"]["samples"] = [[0.0, 1.0, 2.0]]
    with pytest.raises(ConfigError, match=r"gust\.samples\[0\]: expected a \[t, w\] pair"):
        config_from_dict(data)


# --- the estimate of a run -------------------------------------------------------------------


def test_estimate_of_the_default_config():
    est = estimate_run(load_config(DEFAULT_CONFIG))
    assert est.steps == 5000 and est.beam_dof == 16 * 4 and est.panels == 4 * 16
    assert est.wake_rows == 72 + 1  # ceil(20 x 0.1 m / (14 m/s x 2 ms)) rows and the far horseshoe row
    assert est.topics["/wing/state"][0] == pytest.approx(500) and est.topics["/sensors/fbg"][0] == 500
    assert est.messages_per_s == pytest.approx(8 * 500 + 2 * 400, abs=1)  # 8 topics at 500 Hz, 2 at 400, the tunnel's few


def test_estimate_grows_with_the_square_of_the_sizes():
    small, large = _base(), _base()
    large["wing"]["elements"] = 32
    a, b = estimate_run(config_from_dict(small)), estimate_run(config_from_dict(large))
    assert b.memory["beam"] == 4 * a.memory["beam"] and b.memory["uvlm"] == 4 * a.memory["uvlm"]


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"wing.elements": 1000, "aero.chordwise_panels": 8},
         "aero.chordwise_panels: the run's main arrays would need about"),
        ({"wing.elements": 1000, "aero": None, "tunnel": None, "gust": None, "wing.root_alpha_deg": 0.0,
          "wing.section.GA_chord": 1e6, "wing.section.GA_flap": 1e6},
         "wing.elements: the run's main arrays would need about 6.48 GB"),
        ({"run.dt": 1e-5, "run.duration": 1.0}, "run.dt: the run would record about 502,304 messages per simulated second"),  # 5 x 1e5 + 3 x 500 + 2 x 400 + 4
        ({"sensors.fbg.rate_hz": 20000, "sensors.fbg.stations": [i / 1000 for i in range(1000)]},
         "sensors.fbg.rate_hz: the run would record about 1.24 GB per simulated second (/sensors/fbg the most)"),
    ],
    ids=["uvlm memory", "beam memory", "message rate", "byte rate"],
)
def test_a_run_past_an_estimate_bound_is_refused(changes, message):
    data = _base()
    for path, value in changes.items():
        node = data
        *parents, last = path.split(".")
        for part in parents:
            node = node[part]
        if value is None:
            del node[last]
        else:
            node[last] = value
    with pytest.raises(ConfigError) as info:
        config_from_dict(data)
    assert message in str(info.value)


def test_config_check_prints_the_estimate(run_cli):
    code, out, err = run_cli("config", "check", DEFAULT_CONFIG)
    assert code == 0, err
    assert "# estimate: 5000 steps; beam 64 DOF, 64 vortex rings, 73 wake rows" in out
    assert "# estimate: main arrays" in out and "bound 4 GB" in out
    assert "# estimate: to the bag 4,800 messages/s and" in out
    # the printed config still reads back (its comment lines are YAML comments)
    assert config_from_dict(parse_yaml(out, "out")) == load_config(DEFAULT_CONFIG)


def test_estimate_memory_bound_holds_for_the_largest_beam_alone():
    # the per-key limit (1000 elements) is itself within the run bound for the usual 4 DOF per element
    data = _base()
    data["wing"]["elements"] = 1000
    for key in ("aero", "tunnel", "gust"):
        del data[key]
    data["wing"]["root_alpha_deg"] = 0.0
    est = estimate_run(config_from_dict(data))
    assert est.memory_bytes < MEMORY_BOUND


# --- the schema lists the limits -------------------------------------------------------------


def test_schema_lists_the_limits_with_reasons():
    lines = schema_lines()
    elements = next(line for line in lines if line.startswith("wing.elements"))
    assert "[limit: at most 1000: the structure solver holds about 22 dense n_dof x n_dof" in elements
    assert any(line.startswith("sensors.fbg.rate_hz") and "at most 20000" in line for line in lines)
    assert any(line.startswith("sdt.output_stations") and "at most 1000" in line for line in lines)
    assert any(line.startswith("gust.samples") and "at most 20000 entries" in line for line in lines)


def test_cli_schema_text_lists_run_bounds(run_cli):
    code, out, _ = run_cli("config", "schema")
    assert code == 0
    assert "at most 10,000,000 steps" in out and "at most 4 GB" in out and "10 MB" in out


def test_cli_schema_json_is_a_json_schema_with_the_limits(run_cli):
    import json

    code, out, _ = run_cli("config", "schema", "--format", "json")
    assert code == 0
    doc = json.loads(out)
    assert doc == json_schema()
    wing = doc["properties"]["wing"]
    assert wing["properties"]["elements"]["minimum"] == 1 and wing["properties"]["elements"]["maximum"] == 1000
    assert "elements" in wing["required"] and wing["additionalProperties"] is False
    fbg = doc["properties"]["sensors"]["anyOf"][0]["properties"]["fbg"]["anyOf"][0]
    assert fbg["properties"]["rate_hz"]["exclusiveMinimum"] == 0 and fbg["properties"]["rate_hz"]["maximum"] == 20000
    assert fbg["properties"]["stations"]["maxItems"] == 1000 and fbg["properties"]["stations"]["items"]["maximum"] == 1
    sdt = doc["properties"]["sdt"]["anyOf"][0]
    assert sdt["properties"]["output_stations"]["maximum"] == 1000
    run = doc["properties"]["run"]["properties"]
    assert run["dt"]["minimum"] == 1e-6 and run["duration"]["maximum"] == 1e6
    assert doc["properties"]["name"]["pattern"].startswith("^[A-Za-z0-9_]")


def test_json_schema_accepts_the_default_config_and_refuses_a_limit():
    jsonschema = pytest.importorskip("jsonschema")
    data = _base()
    jsonschema.validate(data, json_schema())
    data["wing"]["elements"] = 5000
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(data, json_schema())


# --- the name becomes a path -----------------------------------------------------------------


@pytest.mark.parametrize("name", ["../../X", "a/b", ".hidden", "-rf", "a\0b", "x" * 101, "", "a b", "bags\\x"])
def test_unsafe_names_are_refused(name):
    data = _base()
    data["name"] = name
    with pytest.raises(ConfigError) as info:
        config_from_dict(data)
    text = str(info.value)
    assert text.startswith("name: expected letters, digits, '-', '_' or '.'") and "\n" not in text and "\0" not in text
    assert len(text) < 400


@pytest.mark.parametrize("name", ["meng2021-gust-14ms-2hz", "goland_wing.v2", "A", "1e7"])
def test_safe_names_pass(name):
    data = _base()
    data["name"] = name
    assert config_from_dict(data).name == name


def test_cli_name_with_nul_is_one_line_exit_2(tmp_path, run_cli):
    path = _write(tmp_path, _default_text_with("name: meng2021-gust-14ms-2hz", 'name: "a\\0b"'))
    code, out, err = run_cli("config", "check", path)
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert "name: expected letters, digits" in err and "'a\\x00b'" in err


def test_cli_run_with_a_name_outside_bags_is_refused_before_any_bag(tmp_path, run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = _write(tmp_path, _default_text_with("name: meng2021-gust-14ms-2hz", "name: ../../X"))
    code, out, err = run_cli("run", path, "--duration", "0.004", "--quiet")
    assert code == 2 and err.count("\n") == 1 and "name: expected letters" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml"] and not list(tmp_path.parent.glob("X-*"))  # bags/../../X-<time>


def test_cli_run_with_a_huge_duration_is_one_line_exit_2_and_no_bag(tmp_path, run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli("run", DEFAULT_CONFIG, "--duration", "1e300", "--quiet", "--out", tmp_path / "bag")
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert "run.duration: expected a number <= 1e+06" in err
    assert not (tmp_path / "bag").exists()


# --- input amplification and unbounded files -------------------------------------------------


def _alias_bomb() -> str:
    """About 12 kB: one 500-number row anchored, aliased 1000 times in gust.samples."""
    row = "[" + ", ".join(["0.1"] * 500) + "]"
    aliases = ", ".join(["*r"] * 1000)
    return _default_text_with("  servo: {", f"  samples: [&r {row}, {aliases}]\n  servo: {{")


def test_alias_expansion_past_the_bound_is_refused_while_parsing(tmp_path, run_cli):
    path = _write(tmp_path, _alias_bomb())
    assert 10_000 < path.stat().st_size < 15_000
    t0 = time.perf_counter()
    code, out, err = run_cli("config", "check", path)
    elapsed = time.perf_counter() - t0
    assert code == 2 and err.count("\n") == 1 and out == ""
    assert f"more than {MAX_YAML_NODES:,} YAML nodes (aliases counted expanded)" in err
    print(f"alias bomb refused in {elapsed:.3f} s")  # a figure, not asserted (timing)


def test_a_few_aliases_are_fine(tmp_path):
    # a section table whose second row is the first row with another start and EI (a YAML merge)
    table = _default_text_with("  section:\n    EA:", "  section:\n  - &row\n    s: 0.0\n    EA:")
    table = table.replace("  point_masses:", "  - {<<: *row, s: 0.5, EI_flap: 1.0}\n  point_masses:")
    rows = load_config(_write(tmp_path, table)).wing.section
    assert len(rows) == 2 and rows[1].s == 0.5 and rows[1].EI_flap == 1.0 and rows[1].mass == rows[0].mass


@pytest.mark.parametrize("depth", [500, 100_000])
def test_deep_nesting_is_a_config_error(tmp_path, depth):
    path = _write(tmp_path, "name: x\nwing: " + "[" * depth + "\n")
    # ours at 100 levels, or libyaml's own limit (1000) when its scanner meets it first
    with pytest.raises(ConfigError, match=r"nested deeper than 100 levels at line 2|malformed YAML at line 2, column \d+: exceeded maximum nesting depth"):
        load_config(path)


def test_recursive_alias_is_refused():
    with pytest.raises(ConfigError, match="YAML nodes"):
        parse_yaml("name: x\nwing: &w [1, *w]\n", "t")


def test_a_long_plain_list_stops_at_the_node_bound(tmp_path):
    path = _write(tmp_path, _default_text_with("  servo: {", "  samples: [" + "0, " * (MAX_YAML_NODES + 10) + "]\n  servo: {"))
    with pytest.raises(ConfigError, match=f"more than {MAX_YAML_NODES:,} YAML nodes .* by line 67"):
        load_config(path)


def test_the_longest_sampled_gust_loads(tmp_path):
    rows = ", ".join(f"[{i * 1e-3:.3f}, 0.5]" for i in range(GUST_SAMPLES_MAX))
    text = _default_text_with("kind: sinusoidal", "kind: sampled").replace("  servo: {", f"  samples: [{rows}]\n  servo: {{")
    assert len(load_config(_write(tmp_path, text)).gust.samples) == GUST_SAMPLES_MAX


def test_oversized_file_is_refused_without_reading_it(tmp_path):
    path = tmp_path / "big.yaml"
    with open(path, "wb") as f:
        f.truncate(MAX_FILE_BYTES + 1)  # sparse: nothing is written, nothing need be read
    with pytest.raises(ConfigError, match=r"big\.yaml: 10,000,001 bytes, more than the 10 MB a config may hold"):
        load_config(path)


def test_directory_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="is a directory, not a regular file"):
        load_config(tmp_path)


def _limited_memory() -> None:  # the test must not take the machine's memory should the bound fail
    resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30))


def _check_in_subprocess(path: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "flexwing_ros.cli", "config", "check", path], capture_output=True,
                          text=True, timeout=60, preexec_fn=_limited_memory, cwd=REPO)


def test_dev_zero_is_refused_in_one_line():
    result = _check_in_subprocess("/dev/zero")
    assert result.returncode == 2 and result.stderr == (
        "flexwing: error: /dev/zero: is a device, not a regular file; a config must be a YAML file\n")


def test_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    try:
        result = _check_in_subprocess(str(fifo))  # blocked forever on open() before
    except subprocess.TimeoutExpired:
        pytest.fail("config check blocked on a FIFO")
    assert result.returncode == 2 and result.stderr == (
        f"flexwing: error: {fifo}: is a FIFO, not a regular file; a config must be a YAML file\n")


def test_bag_config_text_of_a_run_reloads():
    # the resolved config stored in a bag's metadata reads back under the loader of this module
    cfg = load_config(DEFAULT_CONFIG)
    assert config_from_dict(parse_yaml(dump_yaml(cfg), "bag metadata")) == cfg
    assert config_from_dict(copy.deepcopy(yaml.safe_load(dump_yaml(cfg)))) == cfg
