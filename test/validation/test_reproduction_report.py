"""The reproduction report is rendered from its stage documents alone (no stage is run here: the
long ones take 10-20 min; docs/figures/data holds the committed documents)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from flexwing_ros.analysis import aeroelastic_plots
from flexwing_ros.analysis.aeroelastic import boundary_from_records
from flexwing_ros.campaign import reproduction
from flexwing_ros.config import load_config

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "docs" / "figures" / "data"


def _committed_stages() -> dict[str, dict]:  # type: ignore[type-arg]
    def load(name: str) -> dict:  # type: ignore[type-arg]
        return json.loads((DATA / f"{name}.json").read_text())

    d = {k: load(k) for k in ("tip_load", "modes", "linear_flutter", "flutter_linear", "static_nonlinear",
                              "static_linear", "lco", "gust")}
    d["flutter"] = boundary_from_records(load("flutter"))
    # re-derived from the probes, as run_campaign does (the tracked crossing)
    d["linear_flutter"] = {**d["linear_flutter"], **reproduction.linear_crossing(d["linear_flutter"]["probes"])}
    d["convergence"] = {"rows": load("flutter_convergence")["rows"] + load("flutter_convergence_strong")["rows"]}
    for k in ("flutter_linear_each", "flutter_state_space", "flutter_state_space_each", "flutter_uq", "linear_targets"):
        d[k] = load(k)
    return d


def test_the_committed_report_is_the_rendering_of_the_committed_stage_documents() -> None:
    cfg = load_config(ROOT / "config" / "meng2021.yaml")
    discussion = (ROOT / "docs" / "reproduction_discussion.md").read_text()
    text = reproduction.render_report(cfg, _committed_stages(), discussion)
    assert text == (ROOT / "docs" / "reproduction.md").read_text()


def test_the_report_follows_its_data() -> None:
    cfg = load_config(ROOT / "config" / "meng2021.yaml")
    d = _committed_stages()
    d["gust"]["cases"][0]["tip_uz_amplitude"] = 0.98765
    d["modes"]["hung"]["frequencies_hz"][0] = 4.321
    d.pop("flutter_linear")
    text = reproduction.render_report(cfg, d)
    assert "| 0.98765 |" in text and "| 4.321 |" in text
    assert "pending" not in text and "not yet landed" not in text  # no eigenvalue result: said plainly
    assert "not in this\n  report" in text


def test_a_quick_run_records_the_gust_duration_it_ran(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Every stage but the gust reused from the committed documents; the gust campaign stubbed to
    # record what it was asked for.
    data = tmp_path / "figures" / "data"
    data.mkdir(parents=True)
    for p in DATA.glob("*.json"):
        if p.name != "gust.json":
            shutil.copy(p, data / p.name)
    asked: list[float] = []
    committed = json.loads((DATA / "gust.json").read_text())

    def fake_gust_campaign(cfg, speed, freqs, *, duration, dt, **kw):  # type: ignore[no-untyped-def]
        asked.append(duration)
        return {"cases": [c for c in committed["cases"] if c["frequency_hz"] in freqs]}, []

    monkeypatch.setattr(reproduction, "gust_campaign", fake_gust_campaign)
    for name in ("plot_gust", "plot_vg"):
        monkeypatch.setattr(aeroelastic_plots, name, lambda *a, **k: [])
    assert reproduction.main(["--reuse", "--quick", "--out", str(tmp_path)]) == 0
    doc = json.loads((data / "gust.json").read_text())
    assert asked == [3.0, 3.0, 3.0]  # the quick transient
    assert doc["settings"]["duration"] == 3.0
    assert (tmp_path / "reproduction.md").exists()


def test_the_headline_is_the_richardson_limit_of_the_strongly_coupled_rows() -> None:
    """The report leads with the boundary extrapolated from the strong-coupling rows at 4, 2, 1 ms
    (first order: 18.3, 18.0, 17.85 -> p = 1, limit 17.7, GCI 1.25 x 0.15 = 0.1875; frequencies
    8.6, 9.0, 9.2 -> 9.4 +- 0.25), not with a stored number. The values keep every printed digit
    clear of a rounding tie."""
    cfg = load_config(ROOT / "config" / "meng2021.yaml")
    d = _committed_stages()
    rows = [{"case": f"strong coupling, dt = {ms} ms", "flutter_speed": v, "flutter_frequency_hz": f,
             "probes": 5, "wall_time": 1.0} for ms, v, f in ((4, 18.3, 8.6), (2, 18.0, 9.0), (1, 17.85, 9.2))]
    d["convergence"] = {"rows": rows}
    conv = reproduction.converged_boundary(rows)
    assert conv["speed"] == pytest.approx(17.7, abs=1e-9) and conv["speed_uncertainty"] == pytest.approx(0.1875, abs=1e-9)
    text = reproduction.render_report(cfg, d)
    assert "converged in the time step): 17.7 m/s +- 0.19 m/s, at 9.4 Hz +- 0.25 Hz." in text
