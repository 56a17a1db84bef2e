"""The tunnel node graph end to end on the small config: lock step, rates, bag, compare, replay."""

from __future__ import annotations

import json

import numpy as np
import pytest

from flexwing_ros.bag import bag_info, read_messages, read_topic
from flexwing_ros.msgs import time_to_ns

DT_NS = 2_000_000


def test_every_topic_is_recorded_in_lock_step(small_run, small_cfg):
    bag, summary = small_run
    steps = round(small_cfg.run.duration / small_cfg.run.dt)
    assert summary.steps == steps and summary.sim_time == pytest.approx(small_cfg.run.duration)
    counts = {t.name: t.count for t in bag_info(bag).topics}
    # /clock t_0 .. t_(n-1) drive n steps; /wing/state holds the initial state and n more
    assert counts["/clock"] == steps and counts["/aero/loads"] == steps and counts["/gust/field"] == steps
    assert counts["/wing/state"] == steps + 1
    assert counts["/sensors/fbg"] == steps + 1  # 500 Hz scans of 500 Hz states
    assert counts["/sdt/shape"] == counts["/sensors/fbg"] and counts["/sdt/tip"] == counts["/sensors/fbg"]
    # 400 Hz ADXL345 samples over 0.04 s of 2 ms states: one every 2.5 ms, first at t = 0
    assert counts["/sensors/adxl345/raw"] == counts["/sensors/adxl345/imu"] == 17
    states = read_topic(bag, "/wing/state")
    assert [s.step for s in states] == list(range(steps + 1))
    assert [time_to_ns(s.header.stamp) for s in states] == [k * DT_NS for k in range(steps + 1)]
    loads = read_topic(bag, "/aero/loads")
    assert [time_to_ns(m.header.stamp) for m in loads] == [k * DT_NS for k in range(steps)]
    # the offered QoS is the publishers': latched condition, reliable lock-step topics
    qos = {t.name: t.qos for t in bag_info(bag).topics}
    assert qos["/tunnel/condition"] == "reliable, transient_local, depth 1"
    assert qos["/wing/state"] == "reliable, volatile, keep all"  # lock-step publishers keep every sample


def test_the_run_starts_from_the_static_aeroelastic_equilibrium_consistency_with_static_aero(small_run, small_cfg):
    from flexwing_ros.analysis.aeroelastic import static_sweep

    bag, _ = small_run
    s0 = read_topic(bag, "/wing/state")[0]
    assert np.all(np.asarray(s0.strain_rates) == 0.0)  # at rest
    tip = np.asarray(s0.positions).reshape(-1, 3)[-1]
    assert 0.01 < tip[2] < 0.3  # lifted toward +Z by the 3 deg, 14 m/s flow (a fraction of the span)
    # `flexwing analyze static-aero` at the run's speed (its code path, static_sweep): the same
    # equilibrium. The run solves the same model with the same solver, so only round-off may
    # differ (1e-9 m); a start from another state (gravity only, another speed) is centimetres off.
    doc, _ = static_sweep(small_cfg, [small_cfg.tunnel.speed])
    undeformed_tip = np.array([small_cfg.wing.span, 0.0, 0.0])  # the straight wing along +X
    assert np.allclose(tip - undeformed_tip, doc["points"][0]["tip_displacement"], rtol=0.0, atol=1e-9)
    cond = read_topic(bag, "/tunnel/condition")
    assert [c.phase for c in cond] == ["settling", "test", "done"] and cond[0].airspeed == 14.0
    assert [time_to_ns(c.header.stamp) for c in cond] == [0, 10_000_000, 40_000_000]  # settle 10 ms, end 40 ms


def test_the_gust_reaches_the_wing_and_moves_it(small_run):
    bag, _ = small_run
    loads = read_topic(bag, "/aero/loads")
    w = np.array([m.gust_velocity for m in loads])
    lift = np.array([m.lift for m in loads])
    # a 1-cos gust of 0.5 m/s at the leading edge from the end of the 10 ms settling, for 20 ms
    assert np.all(w[:5] == 0.0) and np.max(w) == pytest.approx(0.5, rel=0.02)
    assert np.ptp(lift) > 0.01 * abs(lift[0])  # the gust changes the lift by more than 1 %
    field = read_topic(bag, "/gust/field")
    assert np.ptp(np.asarray(field[-1].profile_w)) > 0.0  # the frozen field varies along the chord


def test_accelerometer_reads_the_specific_force_of_the_truth(small_run, small_cfg):
    """Every ADXL345 sample against the exact specific force of the recorded state at that time."""
    from flexwing_ros import assembly
    from flexwing_ros.assembly import structural_model
    from flexwing_ros.core.rig.adxl345 import specific_force
    from flexwing_ros.convert import beam_state_of

    bag, _ = small_run
    beam = structural_model(small_cfg).beam
    sensor = assembly.adxl345(small_cfg)
    states = {time_to_ns(m.header.stamp): m for m in read_topic(bag, "/wing/state")}
    imu = read_topic(bag, "/sensors/adxl345/imu")
    stamps = [time_to_ns(m.header.stamp) for m in imu]
    assert stamps == [k * 2_500_000 for k in range(len(imu))]  # on the 400 Hz grid, not the solver's
    s = np.array([small_cfg.sensors.adxl345.station * small_cfg.wing.span])
    g = np.asarray(small_cfg.wing.gravity)
    checked = 0
    for m, stamp in zip(imu, stamps):
        if stamp not in states:
            continue  # between two states the reading is interpolated; checked where they coincide
        st = beam_state_of(beam, states[stamp])
        k = beam.kinematics_at(st.q, st.qd, st.qdd, s)
        _, f = specific_force(k.positions[0], k.rotations[0], k.accelerations[0], k.angular_velocities[0],
                              k.angular_accelerations[0], sensor.offset_G, g, sensor.C_GS)
        got = np.array([m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z])
        # noise (datasheet mg at 100 Hz, times sqrt(400/100)) at 5 sigma, plus one LSB of quantization;
        # the anti-alias filter's lag (0.8 ms) on this slowly varying force is far below that
        sigma = sensor.noise
        assert np.all(np.abs(got - f) < 5 * sigma + sensor.scale), (stamp, got, f)
        checked += 1
    assert checked >= 5  # 400 Hz samples meet the 2 ms states every 10 ms: t = 0, 10, ..., 40 ms
    # the hanging wing: the sensor's X axis points along the span and reads about -g at rest
    assert np.all(np.array([m.linear_acceleration.x for m in imu]) < -0.85 * 9.81)
    raw = read_topic(bag, "/sensors/adxl345/raw")
    assert raw[0].range_g == 4 and raw[0].full_resolution and raw[0].scale == pytest.approx(0.0039 * 9.80665, rel=0.02)
    scans = read_topic(bag, "/sensors/fbg")
    lam = np.array([s.wavelengths for s in scans])
    lam0 = np.asarray(scans[0].nominal_wavelengths)
    assert np.all(np.abs(lam - lam0) < 2.0)  # nm: strains of a few hundred microstrain shift by < 1 nm
    assert scans[0].grating_ids[0].startswith("flap")


def test_compare_reports_sdt_against_truth(small_run, run_cli, tmp_path):
    bag, _ = small_run
    code, out, err = run_cli("compare", bag, "--json", tmp_path / "c.json", "--plots", tmp_path / "plots")
    assert code == 0, err
    data = json.loads((tmp_path / "c.json").read_text())
    for key in ("tip_rms_error", "tip_max_error", "tip_peak_truth", "station_rms_errors", "phase_lag"):
        assert key in data
    assert data["tip_peak_truth"] > 0.01
    # five gratings on a static-dominated shape: the rig issue's goal is 2 % of the peak on the
    # paper's 16-element wing (0.5 % measured); this 8-element wing's coarser strain field gives
    # 1.9 %, so 3 % leaves room for noise but fails on a wrong sign, station or method
    assert data["tip_rms_error"] < 0.03 * data["tip_peak_truth"]
    assert (tmp_path / "plots" / "tip_uz.png").stat().st_size > 1000


def test_replay_reruns_sdt_with_another_method(small_run, run_cli, tmp_path):
    bag, _ = small_run
    out = tmp_path / "rerun"
    code, text, err = run_cli("replay", bag, "--rate", "0", "--rerun", "sdt", "--sdt-method", "ko", "--out", out)
    assert code == 0, err
    shapes = read_topic(out, "/sdt/shape")
    original = read_topic(bag, "/sdt/shape")
    assert len(shapes) == len(original) and shapes[0].method == "ko" and original[0].method == "curvature"
    # everything else is the recording itself, byte for byte
    a = {(m.topic, m.timestamp_ns): m.data for m in read_messages(bag) if not m.topic.startswith("/sdt")}
    b = {(m.topic, m.timestamp_ns): m.data for m in read_messages(out) if not m.topic.startswith("/sdt")}
    assert a == b


def test_same_seed_same_bag_payloads(small_cfg, small_run, tmp_path):
    from flexwing_ros.tunnel_graph import run_tunnel

    bag, _ = small_run
    run_tunnel(small_cfg, tmp_path / "again", transport="inproc")
    a = [(m.topic, m.timestamp_ns, m.data) for m in read_messages(bag)]
    b = [(m.topic, m.timestamp_ns, m.data) for m in read_messages(tmp_path / "again")]
    assert a == b


def test_other_seed_other_noise(small_cfg, small_run, tmp_path):
    from dataclasses import replace

    from flexwing_ros.tunnel_graph import run_tunnel

    bag, _ = small_run
    cfg = replace(small_cfg, run=replace(small_cfg.run, seed=4, duration=0.01))
    run_tunnel(cfg, tmp_path / "seed4", transport="inproc")
    a = read_topic(bag, "/sensors/fbg")[2].wavelengths
    b = read_topic(tmp_path / "seed4", "/sensors/fbg")[2].wavelengths
    assert not np.array_equal(a, b)
    # the truth does not depend on the seed
    np.testing.assert_array_equal(read_topic(bag, "/wing/state")[3].strains, read_topic(tmp_path / "seed4", "/wing/state")[3].strains)


@pytest.mark.slow
def test_dds_gives_the_same_payloads_as_inproc(small_cfg, small_run, tmp_path):
    """Every node in its own process on Cyclone DDS (loopback only): byte-identical messages."""
    from flexwing_ros.tunnel_graph import run_tunnel

    bag, _ = small_run
    from flexwing_ros.transport.dds import DdsSettings

    summary = run_tunnel(small_cfg, tmp_path / "dds", transport="dds")
    assert summary.transport == "dds" and summary.steps == 20
    # the summary names the domain the graph ran on (this test's, from $FLEXWING_DDS_DOMAIN)
    assert summary.dds_domain_id == DdsSettings().resolved_domain() and summary.stopped_by == "duration"

    def payloads(path):
        out = {}
        for m in read_messages(path):
            out.setdefault(m.topic, []).append((m.timestamp_ns, m.data))
        return {k: sorted(v) for k, v in out.items()}

    assert payloads(bag) == payloads(tmp_path / "dds")
