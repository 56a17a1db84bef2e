"""The SDT study's report is rendered from its results alone: a small synthetic results object,
no study run (the study itself takes a minute; docs/sdt.md is its committed output)."""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np

from flexwing_ros.campaign import sdt_study
from flexwing_ros.campaign.sdt_study import LOADS, PAPER_STATIONS, SdtStudyResults, Spar, SurrogateCase
from flexwing_ros.core.rig.sdt import METHODS

FRACTIONS = (0.05, 0.2, 0.3)
NOISES = (0.0, 1.0, 7.0)
ELEMENTS = (14, 40)


def _synthetic(seed: int = 3) -> SdtStudyResults:
    """Every value drawn at random, in ranges that keep clear of the numbers a report might have
    written in by hand (|bias| 1-3 %, RMS 1-1.9 %, Ux 41-99 %; grids of 5, 20, 30 %, 14 and 40 elements)."""
    rng = np.random.default_rng(seed)

    def bias() -> float:
        return float(rng.choice([-1.0, 1.0]) * rng.uniform(1.0, 3.0))

    def errs() -> dict[str, float]:
        return {"tip_bias": bias(), "tip_rms": rng.uniform(1.0, 1.9), "max_station": rng.uniform(0, 3),
                "tip_ux": rng.uniform(41, 99)}

    layouts = {"paper [0.1..0.9]": PAPER_STATIONS, "other": (0.2, 0.4, 0.5, 0.6, 0.8)}
    return SdtStudyResults(
        spar=Spar(span=0.77, ei=3.21, thickness=2.3e-3), seeds=6,
        gratings=[{"kind": k, "n": n, "method": m, **errs()} for k in LOADS for n in (3, 6) for m in METHODS],
        deflection=[{"kind": k, "fraction": f, "method": m, **errs()} for k in LOADS for f in FRACTIONS for m in METHODS],
        noise=[{"noise_pm": nz, "method": m, **errs()} for nz in NOISES for m in METHODS],
        layouts=[{"layout": name, "stations": list(st), "kind": k, "method": m, **errs()}
                 for name, st in layouts.items() for k in LOADS for m in METHODS],
        discretization=[{"elements": n, "strain_field": sf, "method": m, "tip_bias": bias(),
                         "tip_bias_vs_beam": bias(), "beam_vs_elastica": rng.uniform(-1, 1)}
                        for n in ELEMENTS for sf in ("element", "linear") for m in METHODS],
        surrogate=[{"method": m, "tip_rms_pct_of_peak": rng.uniform(0, 2), "tip_rms_pct_of_amplitude": rng.uniform(0, 5),
                    "tip_max_error_mm": rng.uniform(0, 1), "peak_truth_mm": rng.uniform(50, 200),
                    "amplitude_mm": rng.uniform(5, 50), "phase_lag_ms": rng.uniform(-1, 1), "station_rms_mm": [0.1]}
                   for m in METHODS],
        surrogate_case=SurrogateCase(mean_fraction=0.11, amplitude=0.4, frequency_hz=3.5, rate_hz=250.0, periods=1.0, noise_pm=2.5),
        elapsed_s=12.0,
    )


def _formatted(res: SdtStudyResults) -> set[str]:
    """Every value of the tables the recommendation rests on (B-E), as the report may print it."""
    values: list[float] = []
    for rows in (res.deflection, res.noise, res.layouts, res.discretization):
        for r in rows:
            values += [v for k, v in r.items() if isinstance(v, (int, float)) and not isinstance(v, bool) and k != "fraction"]
    out = {str(int(round(100 * r["fraction"]))) for r in res.deflection}  # deflections are printed in per cent
    for v in values:
        out |= {format(v, spec) for spec in (".0f", ".1f", ".2f", ".3f", "+.2f", "+.3f", "g")}
    return out


#: Fixed wording of the recommendation: the goal it judges against, the kinematic estimate, the
#: layout it names and the 20 % case of table C (run_study's design, not a result).
FIXED = ("theta_tip^2/10", "[0.1, 0.3, 0.5, 0.7, 0.9]", "the 2 % goal", "at 20 % deflection", "five")


def test_every_number_of_the_recommendation_comes_from_the_results() -> None:
    res = _synthetic()
    text = sdt_study.recommendation(res)
    for phrase in FIXED:
        text = text.replace(phrase, "")
    numbers = re.findall(r"(?<![\w.])[-+]?\d+(?:\.\d+)?", text)  # a sign only where no word precedes it ("12-15": 12, 15)
    assert numbers  # the prose carries numbers at all
    unknown = [x for x in numbers if x not in _formatted(res)]
    assert unknown == []


def test_the_recommendation_follows_a_changed_result() -> None:
    res = _synthetic()
    before = sdt_study.recommendation(res)
    rows = [dict(r) for r in res.deflection]
    for r in rows:
        if r["kind"] == "tip" and r["method"] == "ko" and r["fraction"] == max(FRACTIONS):
            r["tip_ux"] = 31.0
        if r["kind"] == "elliptic" and r["method"] == "curvature_linear" and r["fraction"] == max(FRACTIONS):
            r["tip_bias"] = 4.4  # outside the drawn 1-3 %
    after = sdt_study.recommendation(replace(res, deflection=rows))
    assert after != before
    assert "-31 % of Uz at 20-30 %" in after  # the two largest deflections of the synthetic grid
    assert "loses 4.4 % on the distributed load" in after


def test_the_report_renders_from_the_results_alone() -> None:
    res = _synthetic()
    md = sdt_study.render_markdown(res)
    assert "L = 0.77 m, EI = 3.21 N m^2, h = 2.3 mm" in md  # the spar of the results, not the paper's
    assert "+-40 % about the 11 %-deflection level at 3.5 Hz" in md and "FBG at 250 Hz with 2.5 pm noise" in md
    assert "_Not run (`--no-gust`)._" in md and "## Recommendation" in md and "_Study time: 12 s._" in md
    assert "| 40 | element |" in md  # table E has the synthetic element counts
    faster = replace(res, surrogate_case=replace(res.surrogate_case, rate_hz=800.0))
    assert "FBG at 800 Hz" in sdt_study.render_markdown(faster)


def test_the_spar_comes_from_the_config() -> None:
    from flexwing_ros.config import DEFAULT_CONFIG, load_config

    cfg = load_config(DEFAULT_CONFIG)
    sp = cfg.wing.spar
    spar = Spar.from_config(cfg)
    assert spar.span == cfg.wing.span and spar.thickness == sp.thickness
    # E b h^3 / 12 of the paper's steel strip, 35 x 1.5 mm: 2.067 N m^2 (the config's EI_flap: same formula)
    assert spar.ei == sp.youngs_modulus * sp.width * sp.thickness**3 / 12
    assert abs(spar.ei - cfg.wing.section[0].EI_flap) < 1e-3 * spar.ei  # the section's EI_flap is rounded to 5 digits
