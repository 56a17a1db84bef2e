"""Following one mode across flutter probes before interpolating its crossing (tracking.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from flexwing_ros.core.aeroelastic.boundary import Probe, find_boundary, tracked_boundary
from flexwing_ros.core.aeroelastic.tracking import MAX_FREQUENCY_JUMP, Reading, match_mode, track_crossing

ROOT = Path(__file__).resolve().parents[2]

# Two modes. A (10 Hz, seen in tip_uy) has a constant structural damping, -1.5 1/s, and is the
# least damped at the low speeds; B (11.5 Hz at V*, seen in tip_uz and tip_twist) has a growth
# rate rising linearly through zero at V* and a frequency falling linearly with speed.
V_STAR = 31.0
RATE_A = -1.5


def _rate_b(v: float) -> float:
    return 2.0 * (v - V_STAR)


def _freq_b(v: float) -> float:
    return 11.5 - 0.1 * (v - V_STAR)


def _two_mode_probe(v: float) -> Probe:
    rates = {"tip_uy": RATE_A, "tip_uz": _rate_b(v), "tip_twist": _rate_b(v)}
    freqs = {"tip_uy": 10.0, "tip_uz": _freq_b(v), "tip_twist": _freq_b(v)}
    best = max(rates, key=lambda k: rates[k])
    return Probe(v, rates[best], freqs[best], {"signal": best, "rates": rates, "frequencies": freqs})


def test_two_crossing_modes_the_tracked_crossing_is_the_unstable_modes_own():
    probes = [_two_mode_probe(v) for v in (28.0, 30.0, 32.0)]
    lo, hi = probes[1], probes[2]
    assert lo.extra["signal"] == "tip_uy" and hi.extra["signal"] == "tip_uz"  # two modes at the ends
    # the naive line through the probes' own (least-damped) rates joins mode A to mode B
    naive = lo.speed - lo.growth_rate * (hi.speed - lo.speed) / (hi.growth_rate - lo.growth_rate)
    assert naive == pytest.approx(30.0 + 2.0 * 1.5 / 3.5)  # 30.857 m/s: 0.14 m/s low
    t = track_crossing([(p.speed, p.growth_rate, p.frequency_hz, p.extra) for p in probes], (30.0, 32.0))
    assert t.status == "tracked"
    # B's rate and frequency are linear in speed: the interpolation on B alone is exact (to rounding)
    assert t.speed == pytest.approx(V_STAR, abs=1e-12)
    assert t.frequency_hz == pytest.approx(11.5, abs=1e-12)
    assert abs(naive - V_STAR) > 0.1  # the data set does tell the two apart
    assert t.signals == ("tip_uz", "tip_uz")  # the unstable end's own signal, at both ends
    assert t.stable.frequency_hz == pytest.approx(_freq_b(30.0)) and t.stable.growth_rate == pytest.approx(-2.0)
    # the branch: mode B at every probe (at 28 m/s it is 8 1/s more damped than A, still followed)
    assert [p.speed for p in t.branch] == [28.0, 30.0, 32.0]
    assert all(p.frequency_hz == pytest.approx(_freq_b(p.speed)) for p in t.branch)


def test_the_boundary_search_interpolates_on_the_tracked_mode():
    """find_boundary's bracket comes from the sign of the least-damped rate; its crossing is B's.
    Three probes (28, 34 and one regula falsi step) leave mode A the least damped at the stable end."""
    res = find_boundary(_two_mode_probe, 28.0, 34.0, tolerance=0.5, max_probes=3)
    assert res.status == "found" and res.tracking is not None and res.tracking.status == "tracked"
    lo, hi = (min(res.probes, key=lambda p: abs(p.speed - v)) for v in res.bracket)
    assert lo.extra["signal"] == "tip_uy" and hi.extra["signal"] == "tip_uz"
    naive = lo.speed - lo.growth_rate * (hi.speed - lo.speed) / (hi.growth_rate - lo.growth_rate)
    assert abs(naive - V_STAR) > 0.5  # what the search returned before it tracked the mode
    assert res.speed == pytest.approx(V_STAR, abs=1e-9)  # linear data: exact (to rounding)
    assert res.frequency_hz == pytest.approx(11.5, abs=1e-9)


def _jumping_probes(f_unstable: float) -> list[tuple[float, float, float, dict]]:
    # stable end: mode A (10 Hz) in tip_uy and the chordwise mode (25 Hz) in tip_twist; the mode
    # unstable at 32 m/s oscillates at f_unstable and did not show at 30 m/s
    lo = {"signal": "tip_uy", "rates": {"tip_uy": -1.5, "tip_twist": -4.0}, "frequencies": {"tip_uy": 10.0, "tip_twist": 25.0}}
    hi = {"signal": "tip_uz", "rates": {"tip_uz": 1.0, "tip_uy": -1.5}, "frequencies": {"tip_uz": f_unstable, "tip_uy": 25.0}}
    return [(30.0, -1.5, 10.0, lo), (32.0, 1.0, f_unstable, hi)]


def test_a_frequency_jump_beyond_the_window_loses_the_mode_and_reports_the_bracket():
    f_hi = 12.5  # 10 Hz is 20 % below it: beyond the 15 % window
    assert abs(10.0 - f_hi) > MAX_FREQUENCY_JUMP * f_hi
    probes = _jumping_probes(f_hi)
    t = track_crossing(probes, (30.0, 32.0))
    assert t.status == "lost" and t.speed is None and t.frequency_hz is None
    assert t.bracket == (30.0, 32.0)
    assert t.stable is None and t.unstable.frequency_hz == f_hi
    assert "30 m/s" in t.reason and "no signal within 15%" in t.reason
    b = tracked_boundary((30.0, 32.0), [Probe(v, g, f, e) for v, g, f, e in probes])
    assert (b.status, b.speed, b.frequency_hz, b.bracket) == ("mode-lost", None, None, (30.0, 32.0))
    rec = b.tracking.record()
    assert rec["status"] == "lost" and rec["bracket"] == [30.0, 32.0] and rec["stable"] is None
    json.dumps(rec)  # JSON-ready
    # the same probes with the unstable mode at 11 Hz (10 Hz within 9 %) are followed to mode A:
    # with no mode shapes, frequency is all there is, and the window is what separates the cases
    assert track_crossing(_jumping_probes(11.0), (30.0, 32.0)).status == "tracked"


def test_two_modes_nearly_equally_near_are_ambiguous():
    near = [Reading("tip_uy", -1.0, 10.8), Reading("tip_twist", -2.0, 11.9)]  # 0.6 and 0.5 Hz from 11.4
    group, why = match_mode(11.4, near)
    assert group is None and why.startswith("ambiguous")
    clear = [Reading("tip_uy", -1.0, 10.0), Reading("tip_twist", -2.0, 11.6)]  # 1.4 and 0.2 Hz away
    group, _ = match_mode(11.4, clear)
    assert [r.signal for r in group] == ["tip_twist"]
    # one mode in two signals (frequencies within 2 %) is one match, not two modes
    same = [Reading("tip_uz", -1.0, 11.5), Reading("tip_twist", -1.2, 11.52)]
    group, _ = match_mode(11.4, same)
    assert sorted(r.signal for r in group) == ["tip_twist", "tip_uz"]


def test_no_frequency_at_the_unstable_end_is_lost():
    hi = {"signal": "divergence_bound", "rates": {"divergence_bound": 3.0}, "frequencies": {"divergence_bound": float("nan")}}
    lo = {"signal": "tip_uz", "rates": {"tip_uz": -0.5}, "frequencies": {"tip_uz": 9.0}}
    t = track_crossing([(30.0, -0.5, 9.0, lo), (32.0, 3.0, float("nan"), hi)], (30.0, 32.0))
    assert t.status == "lost" and "no frequency" in t.reason


def test_the_committed_undeformed_wing_probes():
    """About the undeformed wing at 30 and 32 m/s the least damped signals are the chordwise mode
    (tip_uy, 25.2 Hz, its structural damping) and the flutter mode (tip_uz, 9.95 Hz): the crossing
    is interpolated on the flutter mode, seen in the twist at both (10.46 and 9.95 Hz)."""
    doc = json.loads((ROOT / "docs" / "figures" / "data" / "linear_flutter.json").read_text())
    probes = [(p["speed"], p["growth_rate"], p["frequency_hz"],
               {"signal": p["signal"], "rates": p["rates"], "frequencies": p["frequencies_hz"]}) for p in doc["probes"]]
    t = track_crossing(probes, (30.0, 32.0))
    assert t.status == "tracked" and t.signals == ("tip_twist", "tip_twist")
    r30, r32 = doc["probes"][1]["rates"]["tip_twist"], doc["probes"][2]["rates"]["tip_twist"]
    assert t.speed == pytest.approx(30.0 + 2.0 * -r30 / (r32 - r30), rel=1e-12)
    assert t.stable.frequency_hz == pytest.approx(doc["probes"][1]["frequencies_hz"]["tip_twist"])
    # at 28 m/s no signal is within 15 % of 10.46 Hz (25.2 and 22.7 Hz): the branch starts at 30
    assert [p.speed for p in t.branch] == [30.0, 32.0]


def _stub_probes(monkeypatch, make):  # noqa: ANN001, ANN202
    """`flexwing analyze flutter` with every transient replaced by ``make(v) -> Probe``."""
    import types

    import numpy as np

    import flexwing_ros.core.aeroelastic.flutter as fl

    def fake(model, v, settings, q0=None):  # noqa: ANN001, ANN202
        p = make(v)
        h = types.SimpleNamespace(t=np.linspace(0, 3, 10), tip_displacement=np.zeros((10, 3)), wall_time=0.0)
        return fl.FlutterProbe(p, p.extra["signal"], dict(p.extra["rates"]), dict(p.extra["frequencies"]),
                               types.SimpleNamespace(q=None, tip_displacement=np.zeros(3)), h, np.zeros(3))

    monkeypatch.setattr(fl, "run_probe", fake)


def _cli_flutter(run_cli, out: Path) -> dict:  # noqa: ANN001
    # scan 28, 30, 32 m/s; the 2 m/s bracket is within --tolerance, so no refinement probe
    code, stdout, err = run_cli("analyze", "flutter", "config/meng2021.yaml", "--speeds", "28", "32", "--scan-step", "2",
                                "--tolerance", "3", "--json", out)
    assert code == 0, err
    return json.loads(out.read_text()), stdout


def test_cli_flutter_json_reports_the_tracked_crossing(run_cli, tmp_path, monkeypatch):
    _stub_probes(monkeypatch, _two_mode_probe)
    doc, stdout = _cli_flutter(run_cli, tmp_path / "f.json")
    assert set(doc) >= {"flutter_speed", "flutter_frequency_hz", "method", "status", "bracket", "probes",
                        "lco_amplitude", "mode_tracking"}
    assert doc["status"] == "found" and doc["bracket"] == [30.0, 32.0]
    assert doc["flutter_speed"] == pytest.approx(V_STAR, abs=1e-9)  # not the naive 30.857 m/s
    mt = doc["mode_tracking"]
    assert mt["status"] == "tracked" and mt["signals"] == ["tip_uz", "tip_uz"]
    assert [p["speed"] for p in mt["branch"]] == [28.0, 30.0, 32.0]
    assert {"max_frequency_jump", "same_mode_fraction", "unique_ratio"} <= set(doc["units"])
    assert "mode tracked" in stdout


def test_cli_flutter_json_reports_the_bracket_when_the_mode_is_lost(run_cli, tmp_path, monkeypatch):
    lo, hi = _jumping_probes(12.5)

    def make(v: float) -> Probe:
        _, g, f, e = lo if v < 31.0 else hi
        return Probe(v, g, f, e)

    _stub_probes(monkeypatch, make)
    doc, stdout = _cli_flutter(run_cli, tmp_path / "f.json")
    assert doc["status"] == "mode-lost" and doc["bracket"] == [30.0, 32.0]
    assert doc["flutter_speed"] is None and doc["flutter_frequency_hz"] is None
    assert doc["mode_tracking"]["status"] == "lost" and "no signal within 15%" in doc["mode_tracking"]["reason"]
    assert "could not be followed" in stdout and "30.000 and 32.000 m/s" in stdout


def test_the_reproductions_linear_cross_check_uses_the_tracked_crossing():
    from flexwing_ros.campaign import reproduction

    doc = json.loads((ROOT / "docs" / "figures" / "data" / "linear_flutter.json").read_text())
    c = reproduction.linear_crossing(doc["probes"])
    assert c["status"] == "found" and c["bracket"] == [30.0, 32.0]
    assert c["mode_tracking"]["signals"] == ["tip_twist", "tip_twist"]
    t = track_crossing([(p["speed"], p["growth_rate"], p["frequency_hz"],
                         {"signal": p["signal"], "rates": p["rates"], "frequencies": p["frequencies_hz"]})
                        for p in doc["probes"]], (30.0, 32.0))
    assert c["flutter_speed"] == t.speed and c["flutter_frequency_hz"] == t.frequency_hz
    # the mixed-mode line through the probes' own rates (-1.559 at 30, chordwise; +1.072 at 32)
    lo, hi = doc["probes"][1], doc["probes"][2]
    naive = 30.0 - lo["growth_rate"] * 2.0 / (hi["growth_rate"] - lo["growth_rate"])
    assert c["flutter_speed"] - naive > 0.4
    # a lost mode: the report gives the bracket, no speed
    lost = {"probes": doc["probes"], "flutter_speed": None, "flutter_frequency_hz": None, "status": "mode-lost",
            "bracket": [30.0, 32.0], "mode_tracking": {"reason": "lost at 30 m/s: no signal within 15% of 9.949 Hz"}}
    text = "\n".join(reproduction._linear_flutter_section(lost, None))
    assert "between **30.0 and 32.0 m/s**" in text and "no\n  crossing is interpolated" in text
    assert "crossing at" not in text
