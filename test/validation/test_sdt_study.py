"""The SDT study's machinery: the time-series path and the generated report."""

from __future__ import annotations

import numpy as np
import pytest

from flexwing_ros.campaign import sdt_study
from flexwing_ros.commands import analyze_sdt_study
from flexwing_ros.config import DEFAULT_CONFIG, load_config
from flexwing_ros.analysis.elastica import scaled_to_tip_deflection
from flexwing_ros.core.rig.fbg import FbgSettings, build_layout
from flexwing_ros.core.rig.sdt import SdtSettings, ShapeSensing

SPAR = sdt_study.Spar.from_config(load_config(DEFAULT_CONFIG))  # the paper's spar


def test_series_study_plumbing_reports_zero_error_when_the_truth_is_the_reconstruction_itself() -> None:
    # The truth history is itself Ko's reconstruction of the strains (scaled in time), so the
    # series path must report zero error and zero lag, and return the shapes it built.
    shape, _ = scaled_to_tip_deflection(SPAR.span, SPAR.ei, 0.1, "tip")
    lay = build_layout(FbgSettings(strain_field="element"))
    t = np.arange(0.0, 1.0, 0.01)
    scale = 1.0 + 0.2 * np.sin(2 * np.pi * 2.0 * t)  # small deflection: shapes scale ~linearly
    out = np.array([0.5, 1.0])
    base_eps = shape.at(lay.stations * SPAR.span)["kappa2"] * lay.z_face
    ko = ShapeSensing(SdtSettings(method="ko", output_stations=tuple(out)), SPAR.span, lay.stations, lay.y_face, lay.z_face)
    strains = scale[:, None] * base_eps[None, :]
    truth = np.array([ko.reconstruct(e).displacements for e in strains])
    met, rec = sdt_study.series_study(t, truth, strains, lay.stations, lay.y_face, lay.z_face, "ko", out, span=SPAR.span)
    assert met.tip_rms_error < 1e-15 and abs(met.phase_lag) < 1e-9
    assert rec.shape == (t.size, 2, 3)


def test_static_errors_are_small_for_the_recommended_method() -> None:
    shape, _ = scaled_to_tip_deflection(SPAR.span, SPAR.ei, 0.2, "elliptic")
    e = sdt_study.static_errors(shape, SPAR.span, sdt_study.PAPER_STATIONS, "curvature", 1.0, 8)
    # Noise-free bias of the cubic spline at five stations (0.02 %), and 1 pm of noise
    # (1.1e-3 1/m of curvature, ~0.1 % of the root curvature) -> tenths of a per cent.
    assert abs(e["tip_bias"]) < 0.1 and e["tip_rms"] < 0.5


@pytest.mark.slow
def test_quick_study_renders_with_the_gust_section(tmp_path) -> None:  # noqa: ANN001
    code = analyze_sdt_study.main(["--quick", "--out", str(tmp_path / "sdt.md"), "--json", str(tmp_path / "sdt.json"), "--plots", str(tmp_path / "fig")])
    assert code == 0
    text = (tmp_path / "sdt.md").read_text()
    assert "## G. The gust case (coupled solver)" in text and "TO BE ADDED" not in text
    assert "| 2 | 1 | curvature |" in text  # the coupled gust case ran, at 2 Hz with 1 pm noise
    assert "## Recommendation" in text and (tmp_path / "sdt.json").exists()
    assert (tmp_path / "fig" / "sdt_span.png").stat().st_size > 0 and (tmp_path / "fig" / "sdt_time.png").exists()
