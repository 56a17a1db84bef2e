"""`flexwing compare`: a figure per instrument, the units of its JSON, and why a phase lag is missing."""

from __future__ import annotations

import json

import numpy as np

from flexwing_ros.commands.units import numeric_keys


def test_compare_draws_every_instrument_and_says_why_no_phase_lag(small_run, run_cli, tmp_path):
    bag, _ = small_run
    code, out, err = run_cli("compare", bag, "--json", tmp_path / "c.json", "--plots", tmp_path / "plots")
    assert code == 0, err
    for name in ("tip_uz", "shape_at_peak", "sdt_error_span", "adxl345", "fbg_wavelengths", "gust"):
        assert (tmp_path / "plots" / f"{name}.png").stat().st_size > 1000, name
        assert f"figure: {tmp_path / 'plots' / name}.png" in out
    data = json.loads((tmp_path / "c.json").read_text())
    assert data["units"]["tip_rms_error"] == "m" and data["units"]["phase_lag"] == "s"
    assert set(data) - {"units", "method", "phase_lag_note", "bag"} <= set(data["units"])
    # the small run's 1-cos gust (0.5 m/s) barely moves a tip that sags 0.1 m: no lag to measure, and
    # the command says so with the figures that decide it
    assert data["phase_lag"] is None
    assert "phase lag: not measured: the tip's oscillation" in out and "gust at the wing from 0.012 s" in out
    assert data["phase_lag_note"] in out


def test_a_run_ending_before_the_gust_says_so(small_cfg, tmp_path, run_cli):
    from flexwing_ros.tunnel_graph import run_tunnel, with_duration

    from dataclasses import replace

    cfg = replace(small_cfg, tunnel=replace(small_cfg.tunnel, settle_time=0.03))  # the 1-cos gust starts at 0.03 s
    bag = tmp_path / "early"
    run_tunnel(with_duration(cfg, 0.02), bag, transport="inproc")
    code, out, err = run_cli("compare", bag)
    assert code == 0, err
    assert ("phase lag: not measured: the run ended at 0.020 s, before the gust reached the wing "
            "(the gust starts at tunnel.settle_time = 0.03 s): run longer") in out


def test_instruments_beside_their_truth(small_run):
    from flexwing_ros.analysis.bag_compare import load_instruments
    from flexwing_ros.bag import read_topic

    bag, _ = small_run
    inst = load_instruments(bag)
    t, measured, ts, exact = inst.adxl
    assert measured.shape == (t.size, 3) and exact.shape == (ts.size, 3)
    # the sensor's axes against the exact specific force in the same frame: gravity (9.81 along
    # the hanging wing) on the same axis with the same sign, within the sensor's filter and noise
    resampled = np.column_stack([np.interp(t, ts, exact[:, i]) for i in range(3)])
    assert np.abs(measured - resampled).max() < 0.5
    assert abs(np.linalg.norm(exact[0]) - 9.81) < 0.2 * 9.81
    t_fbg, ids, shift, valid = inst.fbg
    scans = read_topic(bag, "/sensors/fbg")
    assert ids == list(scans[0].grating_ids) and shift.shape == (len(scans), len(ids)) and valid.all()
    np.testing.assert_array_equal(shift[3], np.asarray(scans[3].wavelengths) - np.asarray(scans[3].nominal_wavelengths))
    field = read_topic(bag, "/gust/field")
    assert inst.field[1].max() == max(f.w_ref for f in field) > 0.4  # the 0.5 m/s 1-cos peak, as sampled
    assert inst.servo[0].size == len(read_topic(bag, "/gust/servo"))


def test_replay_without_out_says_what_it_did(small_run, run_cli):
    bag, _ = small_run
    code, out, err = run_cli("replay", bag, "--rate", "0")
    assert code == 0, err
    from flexwing_ros.bag import bag_info

    assert f"done: {bag_info(bag).message_count} messages on" in out  # every recorded message, replayed
    assert "nothing was recorded" in out and "--out BAG2" in out and "--transport dds" in out


def test_run_and_compare_json_have_units(small_run, run_cli, tmp_path):
    bag, summary = small_run
    doc = summary.as_json()
    # (the keys under "topics" are topic names, each a count of messages: the map says so)
    assert not numeric_keys({k: v for k, v in doc.items() if k != "topics"}, set()) - set(doc["units"])
    assert doc["units"]["sim_time"] == "s" and doc["dds_domain_id"] is None  # inproc: no DDS
    code, _, err = run_cli("compare", bag, "--json", tmp_path / "c.json")
    assert code == 0, err
    cmp_ = json.loads((tmp_path / "c.json").read_text())
    # (chordwise's keys are those of the top level, for Uy: the map says so under "chordwise")
    assert not numeric_keys({k: v for k, v in cmp_.items() if k != "chordwise"}, set()) - set(cmp_["units"])
