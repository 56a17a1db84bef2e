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
    d["convergence"] = {"rows": load("flutter_convergence")["rows"] + load("flutter_convergence_strong")["rows"]}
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
