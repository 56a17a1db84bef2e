"""Graph variants: structural-only, rigid (aerodynamics-only) and a speed schedule."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from flexwing_ros.bag import bag_info, read_topic
from flexwing_ros.config import ScheduleRow, TunnelConfig, config_from_dict
from flexwing_ros.tunnel_graph import run_tunnel
from flexwing_ros.msgs import time_to_ns


def test_structural_only_wing_swings_under_gravity(tmp_path):
    """No aero section: no gust or aero node, the structure steps on /clock from its gravity sag."""
    cfg = config_from_dict({
        "name": "structural-only",
        "wing": {"span": 0.9, "chord": 0.1, "elements": 8, "gravity": [9.81, 0.0, 0.0],
                 "section": {"EA": 1.1e7, "GJ": 3.09, "EI_flap": 2.07, "EI_chord": 1125.0, "mass": 0.55,
                             "inertia": 4e-4}},
        "sensors": {"fbg": {}, "adxl345": {}},
        "run": {"duration": 0.02, "dt": 0.002},
    })
    run_tunnel(cfg, tmp_path / "s")
    topics = {t.name for t in bag_info(tmp_path / "s").topics}
    assert "/aero/loads" not in topics and "/gust/field" not in topics and "/sensors/fbg" in topics
    states = read_topic(tmp_path / "s", "/wing/state")
    assert [s.step for s in states] == list(range(11))
    # hanging straight down with gravity along the span: the static sag is pure extension, so the
    # wing stays straight and at rest (a test that would catch gravity applied in the wrong direction)
    tip = np.array([np.asarray(s.positions).reshape(-1, 3)[-1] for s in states])
    assert np.all(np.abs(tip[:, 1:]) < 1e-12) and tip[0, 0] > 0.9


def test_rigid_wing_stays_undeformed(small_cfg, tmp_path):
    cfg = replace(small_cfg, wing=replace(small_cfg.wing, rigid=True))
    run_tunnel(cfg, tmp_path / "r")
    states = read_topic(tmp_path / "r", "/wing/state")
    assert len(states) == 21
    for s in states:
        assert np.all(np.asarray(s.strains) == 0.0) and np.all(np.asarray(s.velocities) == 0.0)
    lift = [m.lift for m in read_topic(tmp_path / "r", "/aero/loads")]
    assert lift[0] > 0.0 and np.ptp(lift) > 0.0  # the rigid wing still carries its lift and the gust


def test_speed_schedule_changes_the_condition_and_the_flow(small_cfg, tmp_path):
    tunnel = TunnelConfig(schedule=(ScheduleRow(0.0, 14.0), ScheduleRow(0.02, 12.0)), settle_time=0.01)
    cfg = replace(small_cfg, tunnel=tunnel)
    run_tunnel(cfg, tmp_path / "sched")
    cond = read_topic(tmp_path / "sched", "/tunnel/condition")
    speeds = [(time_to_ns(c.header.stamp), c.airspeed, c.schedule_index) for c in cond]
    assert (20_000_000, 12.0, 1) in speeds and speeds[0][1] == 14.0
    fields = read_topic(tmp_path / "sched", "/gust/field")
    conv = {time_to_ns(f.header.stamp): f.convection_speed for f in fields}
    assert conv[18_000_000] == 14.0 and conv[20_000_000] == 12.0
    loads = {time_to_ns(m.header.stamp): m.lift for m in read_topic(tmp_path / "sched", "/aero/loads")}
    # lift ~ V^2: a drop from 14 to 12 m/s takes about a quarter of it away at once
    assert loads[20_000_000] < 0.85 * loads[18_000_000]


def test_run_command_json_keys(run_cli, tmp_path):
    from pathlib import Path

    import json

    small = Path(__file__).resolve().parent / "small.yaml"
    code, out, err = run_cli("run", small, "--out", tmp_path / "b", "--json", tmp_path / "s.json", "--duration", "0.01", "-q")
    assert code == 0, err
    data = json.loads((tmp_path / "s.json").read_text())
    for key in ("bag", "sim_time", "wall_time", "realtime_factor", "steps"):
        assert key in data
    assert data["steps"] == 5 and data["sim_time"] == pytest.approx(0.01) and "flexwing compare" in out


def test_a_section_without_torsional_inertia_is_a_user_error(run_cli, tmp_path):
    from pathlib import Path

    small = (Path(__file__).resolve().parent / "small.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(small.replace("inertia: 4.0e-4}", "inertia: 0.0}"))
    code, _, err = run_cli("run", bad, "--out", tmp_path / "b")
    assert code == 2 and "wing.section.inertia" in err and not (tmp_path / "b").exists()


def test_realtime_factor_paces_the_clock(small_cfg, tmp_path):
    """run.realtime_factor 0.01: the paced clock starts at step 1 (step 0 starts the wake), so the
    6 ms of simulated time between the /clock of step 1 and the last one take 0.6 s."""
    cfg = replace(small_cfg, run=replace(small_cfg.run, duration=0.01, realtime_factor=0.01))
    summary = run_tunnel(cfg, tmp_path / "paced")
    assert summary.steps == 5
    assert summary.wall_time >= 0.6  # the pacer never releases a clock early; the solver alone needs ~0.05 s


def test_the_paced_clock_starts_at_step_1(small_cfg):
    """Step 0 (the wake's start) is not paced: of the 5 states of a 0.01 s run, the tunnel's pacer
    starts its clock at state 1 and measures states 2, 3 and 4 (the state at the end stops the run)."""
    from flexwing_ros.transport.runner import run_graph
    from flexwing_ros.tunnel_graph import node_factories

    cfg = replace(small_cfg, run=replace(small_cfg.run, duration=0.01, realtime_factor=0.5))
    result = run_graph(node_factories(cfg), "inproc", until=cfg.run.duration)
    assert result.pacing is not None and result.pacing["paced_steps"] == 3


def test_paced_run_reports_overruns_and_worst_lag(small_cfg, tmp_path):
    """A paced run's summary (and --json) carry the pacer's overruns and worst lag; an unpaced one null."""
    paced = run_tunnel(replace(small_cfg, run=replace(small_cfg.run, duration=0.01, realtime_factor=0.5)),
                       tmp_path / "paced")
    assert paced.overruns is not None and 0 <= paced.overruns <= paced.steps
    assert paced.worst_lag_s is not None and paced.worst_lag_s >= 0.0
    assert (paced.as_json()["overruns"], paced.as_json()["worst_lag_s"]) == (paced.overruns, paced.worst_lag_s)
    assert paced.stall_overruns is not None and 0 <= paced.stall_overruns <= paced.overruns
    assert paced.worst_stall_s is not None and paced.worst_stall_s >= 0.0
    assert (paced.as_json()["stall_overruns"], paced.as_json()["worst_stall_s"]) == (paced.stall_overruns,
                                                                                    paced.worst_stall_s)
    # every step computes something on the tunnel's thread
    assert paced.slow_steps is not None and 0 <= paced.slow_steps <= paced.steps
    assert paced.worst_step_cpu_s is not None and paced.worst_step_cpu_s > 0.0
    assert (paced.as_json()["slow_steps"], paced.as_json()["worst_step_cpu_s"]) == (paced.slow_steps,
                                                                                   paced.worst_step_cpu_s)
    fast = run_tunnel(replace(small_cfg, run=replace(small_cfg.run, duration=0.004)), tmp_path / "fast")
    assert fast.overruns is None and fast.worst_lag_s is None and fast.as_json()["overruns"] is None
    assert fast.stall_overruns is None and fast.as_json()["worst_stall_s"] is None
    assert fast.slow_steps is None and fast.as_json()["worst_step_cpu_s"] is None


def test_both_pacings_hold_the_factor_with_the_same_bag(small_cfg, tmp_path):
    """run.pacing spin and sleep both hold the run to its real-time factor (0.5: steps 2..5 are due
    4, 8, 12 and 16 ms of wall time after step 1's release) and record the same payloads as an
    unpaced run: pacing changes when messages go out, never what they are."""
    import time as _time

    from flexwing_ros.bag import read_messages

    rows = {}
    for pacing, factor in (("spin", 0.5), ("sleep", 0.5), ("spin", 0.0)):
        cfg = replace(small_cfg, run=replace(small_cfg.run, duration=0.01, realtime_factor=factor, pacing=pacing))
        t0 = _time.perf_counter()
        summary = run_tunnel(cfg, tmp_path / f"{pacing}{factor}")
        if factor:
            assert _time.perf_counter() - t0 >= 0.016 and summary.overruns is not None
        rows[pacing, factor] = [(m.topic, m.timestamp_ns, m.data) for m in read_messages(summary.bag)]
    assert rows["spin", 0.5] == rows["sleep", 0.5] == rows["spin", 0.0] and rows["spin", 0.0]


def test_structure_start_delay_holds_the_first_state(small_cfg, tmp_path):
    """The start_delay parameter (for ros2 launch) delays step 0 by that much wall time, nothing else."""
    import time as _time

    from flexwing_ros.transport.runner import run_graph
    from flexwing_ros.tunnel_graph import node_factories

    cfg = replace(small_cfg, run=replace(small_cfg.run, duration=0.004))
    rows: list = []
    t0 = _time.perf_counter()
    run_graph(node_factories(cfg), "inproc", recorder=lambda *r: rows.append(r), until=cfg.run.duration,
              parameters={"structure": {"start_delay": 0.5}})
    assert _time.perf_counter() - t0 >= 0.5
    assert sum(1 for r in rows if r[0] == "/wing/state") == 3  # step 0 and two steps: nothing lost


@pytest.mark.slow
def test_paced_dds_run_reports_overruns_and_worst_lag(small_cfg, tmp_path):
    """On dds the pacing node (the tunnel, in its node process) reports its overruns and worst lag
    to the launcher, so the summary carries them as on inproc; an unpaced dds run gives null."""
    paced = run_tunnel(replace(small_cfg, run=replace(small_cfg.run, duration=0.01, realtime_factor=0.5)),
                       tmp_path / "paced", transport="dds")
    assert paced.overruns is not None and 0 <= paced.overruns <= paced.steps
    assert paced.worst_lag_s is not None and paced.worst_lag_s >= 0.0
    assert paced.stall_overruns is not None and 0 <= paced.stall_overruns <= paced.overruns
    assert paced.slow_steps is not None and paced.worst_step_cpu_s is not None and paced.worst_step_cpu_s > 0.0
    fast = run_tunnel(replace(small_cfg, run=replace(small_cfg.run, duration=0.004)), tmp_path / "fast",
                      transport="dds")
    assert fast.overruns is None and fast.worst_lag_s is None
