"""``analyze flutter --converged``: the search at 2 dt, dt, dt/2 and its extrapolation to dt -> 0."""

from __future__ import annotations

import json
import math

import pytest

from flexwing_ros.analysis import aeroelastic
from flexwing_ros.commands.units import KEY_UNITS, numeric_keys
from flexwing_ros.core.aeroelastic.flutter import FlutterSettings
from flexwing_ros.errors import ConvergenceError

CONFIG = "config/meng2021.yaml"
#: every key ``analyze flutter --json`` wrote before --converged (scripts rely on them)
SEARCH_KEYS = {"config", "flutter_speed", "flutter_frequency_hz", "method", "status", "bracket", "probes",
               "lco_amplitude", "lco_saturated", "lco", "scan_step", "settings", "wall_time"}
NEW_KEYS = {"converged_flutter_speed", "converged_flutter_frequency_hz", "numerical_uncertainty",
            "numerical_uncertainty_frequency_hz", "convergence"}


class _Config:
    name = "fake"


def _fake_search(outcomes: dict[float, object]):
    """A stand-in for flutter_search: per dt, a (speed, frequency) pair, None (no crossing) or an exception."""
    seen: list[FlutterSettings] = []

    def search(cfg, low, high, settings, **kw):
        seen.append(settings)
        out = outcomes[round(settings.dt, 9)]
        if isinstance(out, Exception):
            raise out
        speed, freq = (None, None) if out is None else out
        doc = {"config": cfg.name, "flutter_speed": speed, "flutter_frequency_hz": freq, "method": "time-domain",
               "status": "found" if out else "stable-in-range", "bracket": None, "probes": [{}, {}],
               "lco_amplitude": None, "lco_saturated": False, "lco": None, "scan_step": kw.get("scan_step"),
               "settings": {"dt": settings.dt, "subiterations": settings.subiterations}, "wall_time": 1.0}
        return doc, f"result at {settings.dt}"

    return search, seen


def test_the_three_searches_run_at_2dt_dt_dt2_and_are_extrapolated(monkeypatch):
    search, seen = _fake_search({0.004: (18.19, 8.81), 0.002: (18.00, 9.02), 0.001: (17.90, 9.13)})
    monkeypatch.setattr(aeroelastic, "flutter_search", search)
    st = FlutterSettings(dt=0.002, subiterations=3)
    doc, res = aeroelastic.flutter_convergence(_Config(), 15.0, 22.0, st, model=object(), tolerance=0.05)
    assert [s.dt for s in seen] == [0.004, 0.002, 0.001] and all(s.subiterations == 3 for s in seen)
    assert res == "result at 0.002"  # the search at the given dt is the document's base
    assert set(doc) >= SEARCH_KEYS | NEW_KEYS and doc["flutter_speed"] == 18.00
    c = doc["convergence"]
    assert [(r["dt"], r["speed"], r["frequency_hz"], r["status"]) for r in c["runs"]] == [
        (0.004, 18.19, 8.81, "found"), (0.002, 18.00, 9.02, "found"), (0.001, 17.90, 9.13, "found")]
    p = math.log2((18.19 - 18.00) / (18.00 - 17.90))
    assert c["speed_status"] == "converged" and c["speed_order"] == pytest.approx(p, abs=1e-12)
    assert doc["converged_flutter_speed"] == pytest.approx(17.90 - 0.10 / (2 ** p - 1), abs=1e-12)
    assert doc["numerical_uncertainty"] == pytest.approx(1.25 * 0.10 / (2 ** p - 1), abs=1e-12)
    q = math.log2((9.02 - 8.81) / (9.13 - 9.02))
    assert doc["converged_flutter_frequency_hz"] == pytest.approx(9.13 + 0.11 / (2 ** q - 1), abs=1e-12)
    assert c["warnings"] == []  # the differences (0.19, 0.10 m/s) exceed the 0.05 m/s tolerance


def test_a_step_without_a_crossing_or_with_a_failure_gives_null_with_reasons(monkeypatch):
    search, _ = _fake_search({0.004: ConvergenceError("Newton diverged at step 12"), 0.002: (18.0, 9.0), 0.001: None})
    monkeypatch.setattr(aeroelastic, "flutter_search", search)
    doc, _ = aeroelastic.flutter_convergence(_Config(), 15.0, 22.0, FlutterSettings(dt=0.002), model=object())
    assert doc["converged_flutter_speed"] is None and doc["numerical_uncertainty"] is None
    assert doc["converged_flutter_frequency_hz"] is None
    c = doc["convergence"]
    assert c["speed_status"] == "missing" and "step 1, 3" in c["speed_reason"]
    runs = c["runs"]
    assert runs[0]["status"] == "failed" and "Newton diverged" in runs[0]["reason"]
    assert runs[2]["status"] == "stable-in-range" and "no crossing in [15, 22]" in runs[2]["reason"]
    assert len(c["warnings"]) == 2
    # the search at the given step failing too: the document still has every key, empty
    search, _ = _fake_search({0.004: None, 0.002: ValueError("no signal oscillated"), 0.001: None})
    monkeypatch.setattr(aeroelastic, "flutter_search", search)
    doc, res = aeroelastic.flutter_convergence(_Config(), 15.0, 22.0, FlutterSettings(dt=0.002), model=object())
    assert res is None and set(doc) >= SEARCH_KEYS | NEW_KEYS and doc["status"] == "failed"


def test_an_oscillatory_sequence_is_flagged_and_a_coarse_tolerance_warned(monkeypatch):
    search, _ = _fake_search({0.004: (18.20, 8.8), 0.002: (18.00, 9.0), 0.001: (18.05, 9.1)})
    monkeypatch.setattr(aeroelastic, "flutter_search", search)
    doc, _ = aeroelastic.flutter_convergence(_Config(), 15.0, 22.0, FlutterSettings(dt=0.002), model=object(),
                                             tolerance=0.1)
    c = doc["convergence"]
    assert c["speed_status"] == "oscillatory" and doc["converged_flutter_speed"] is None
    assert c["frequency_status"] == "converged"  # 0.2, 0.1 Hz: first order
    assert any("less than the search tolerance" in w for w in c["warnings"])  # 0.05 m/s < 0.1 m/s


@pytest.mark.slow
def test_cli_converged_end_to_end(run_cli, tmp_path):
    # short probes (1 s, 0.2 s skipped: ~7 cycles of the ~8.6 Hz mode fitted), a 1.5 m/s range that
    # holds the crossing at every step, and one refinement probe: 3 probes per step. The steps are
    # 8, 4, 2 ms (--dt 4 ms): the coarse end of the sequence keeps it quick (~16 s on 2 idle cores)
    out = tmp_path / "c.json"
    code, stdout, err = run_cli("analyze", "flutter", CONFIG, "--speeds", "17.5", "19.0", "--duration", "1.0",
                                "--skip", "0.2", "--dt", "0.004", "--scan-step", "0", "--max-probes", "1",
                                "--tolerance", "0.5", "--converged", "--json", out)
    assert code == 0, err
    doc = json.loads(out.read_text())
    assert set(doc) >= SEARCH_KEYS | NEW_KEYS | {"search_wall_time", "workers", "units"}
    assert doc["settings"]["subiterations"] == 3 and doc["settings"]["dt"] == 0.004  # strong by default
    c = doc["convergence"]
    runs = c["runs"]
    assert [r["dt"] for r in runs] == [0.008, 0.004, 0.002] == c["dt_sequence"]
    assert all(set(r) >= {"dt", "speed", "frequency_hz", "status"} for r in runs)
    assert doc["flutter_speed"] == runs[1]["speed"]  # the existing keys: the search at the given dt
    v1, v2, v3 = (r["speed"] for r in runs)
    assert all(r["status"] == "found" for r in runs), runs  # the range holds the crossing at every step
    monotone = (v2 - v1) * (v3 - v2) > 0 and abs(v3 - v2) < abs(v2 - v1)
    if monotone:
        assert c["speed_status"] in ("converged", "order-mismatch")
        p = math.log2((v1 - v2) / (v2 - v3))
        assert c["speed_order"] == pytest.approx(p, rel=1e-12)
        # the extrapolated value lies beyond the finest step, along the trend, by the correction
        # of the order used, and the uncertainty band holds the finest step's value
        v = doc["converged_flutter_speed"]
        assert v == pytest.approx(v3 + (v3 - v2) / (2 ** c["speed_order_used"] - 1), rel=1e-12)
        assert (v - v3) * (v3 - v2) > 0 and abs(v - v3) <= doc["numerical_uncertainty"]
        assert doc["numerical_uncertainty"] == pytest.approx(c["speed_safety_factor"] * abs(v - v3), rel=1e-12)
    else:
        assert c["speed_status"] in ("oscillatory", "not-converging", "no-order")
        assert doc["converged_flutter_speed"] is None and doc["numerical_uncertainty"] is None
    assert "dt -> 0" in stdout or "not extrapolated" in stdout
    # the keys --converged adds each have their unit (the probes' own keys are the plain search's)
    added = numeric_keys({k: doc[k] for k in NEW_KEYS}, set())
    assert added >= {"converged_flutter_speed", "numerical_uncertainty", "dt", "speed", "speed_order"}
    missing = added - set(doc["units"])
    assert not missing, f"no unit for {sorted(missing)}"
    assert all(doc["units"][k] == KEY_UNITS[k] for k in doc["units"])


def test_cli_converged_without_a_crossing_reports_null(run_cli, tmp_path):
    # 14-15 m/s lies below the boundary (~18 m/s; growth about -2.4 and -2.2 1/s, docs/reproduction.md):
    # each search probes its two ends, both stable (8, 4, 2 ms steps, 1 s probes as above)
    out = tmp_path / "c.json"
    code, stdout, err = run_cli("analyze", "flutter", CONFIG, "--speeds", "14", "15", "--duration", "1.0",
                                "--skip", "0.2", "--dt", "0.004", "--scan-step", "0", "--max-probes", "1",
                                "--subiterations", "0", "--converged", "--json", out)
    assert code == 0, err
    doc = json.loads(out.read_text())
    assert doc["settings"]["subiterations"] == 0  # as given
    assert doc["converged_flutter_speed"] is None and doc["numerical_uncertainty"] is None
    c = doc["convergence"]
    assert c["speed_status"] == "missing" and all(r["status"] == "stable-in-range" for r in c["runs"])
    assert "not extrapolated (missing)" in stdout and "Traceback" not in err


def test_cli_refuses_negative_subiterations(run_cli):
    code, _, err = run_cli("analyze", "flutter", CONFIG, "--speeds", "14", "20", "--subiterations", "-1",
                           "--converged")
    assert code == 2 and "--subiterations must be >= 0" in err
