"""The SDT study's gust case on Dask gives the rows of the serial loop, in its order."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from flexwing_ros.campaign.sdt_gust import gust_case_study
from flexwing_ros.config import load_config

SMALL = Path(__file__).resolve().parent.parent / "nodes" / "small.yaml"


def test_gust_case_frequencies_on_two_workers_equal_the_serial_loop():
    base = load_config(SMALL)
    base = replace(base, gust=replace(base.gust, kind="sinusoidal", frequency_hz=20.0, length=None))
    kw = {"frequencies": (20.0, 25.0), "gust_duration": 0.06, "noise_pm": (0.0, 1.0)}
    serial = gust_case_study(base, **kw)
    parallel = gust_case_study(base, workers=2, **kw)
    assert [(r["frequency_hz"], r["noise_pm"], r["method"]) for r in serial["rows"]] == \
        [(r["frequency_hz"], r["noise_pm"], r["method"]) for r in parallel["rows"]]
    assert serial["rows"] == parallel["rows"]  # bit for bit: the same runs, wherever they ran
    assert len(serial["rows"]) == 2 * 2 * 3
