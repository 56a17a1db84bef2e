"""The campaign engine: files, cases, determinism across schedulers, resume, faults.

The cluster tests run a 2-worker LocalCluster on loopback. Cases run ``flexwing analyze modal`` on
the small test wing (about a second each), or the fault-injecting runner of fault_runner.py.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from flexwing_ros.campaign.engine import CampaignRun, read_results, run_on_cluster, run_serial
from flexwing_ros.campaign.spec import expand, load_campaign, seed_of
from flexwing_ros.cli import main
from flexwing_ros.commands.campaign_cmd import run_case

SMALL = Path(__file__).resolve().parent.parent / "nodes" / "small.yaml"
#: columns that depend on the machine and the schedule, not on the case
WALL_COLUMNS = ["wall_time_s", "worker"]


def write(tmp: Path, text: str, name: str = "camp.yaml") -> Path:
    shutil.copy(SMALL, tmp / "small.yaml")
    path = tmp / name
    path.write_text(text)
    return path


MODAL = """\
name: modal-grid
base: small.yaml
analysis: modal
args: {modes: 3}
grid:
  wing.section.GJ: [2.8, 3.4]
  wing.section.EI_flap: [1.9, 2.2]
outputs: [frequencies_hz.0, frequencies_hz.2]
"""


def table(out: Path) -> list[dict]:
    rows = pq.read_table(out / "results.parquet").drop(WALL_COLUMNS).to_pylist()
    return rows


def test_cases_are_the_grid_in_file_order_with_stable_ids_and_seeds(tmp_path):
    camp = load_campaign(write(tmp_path, MODAL))
    cases = expand(camp)
    assert [c.values for c in cases] == [
        {"wing.section.GJ": 2.8, "wing.section.EI_flap": 1.9}, {"wing.section.GJ": 2.8, "wing.section.EI_flap": 2.2},
        {"wing.section.GJ": 3.4, "wing.section.EI_flap": 1.9}, {"wing.section.GJ": 3.4, "wing.section.EI_flap": 2.2}]
    assert [c.config["wing"]["section"][0]["GJ"] for c in cases] == [2.8, 2.8, 3.4, 3.4]
    again = expand(load_campaign(write(tmp_path, MODAL, "again.yaml")))
    assert [c.case_id for c in again] == [c.case_id for c in cases]  # the id is the case, not the file
    assert len({c.case_id for c in cases}) == 4
    assert all(c.config["run"]["seed"] == seed_of(c.case_id) for c in cases)  # from the id, not the worker


def test_a_case_id_hashes_only_what_differs_from_the_defaults(tmp_path):
    """A base file that spells out defaults (run.pacing: spin, run.initial_state: equilibrium),
    as a config written for a version that had just added those keys would, gives the same ids
    and seeds; a value off its default gives others."""
    import yaml

    ids = [c.case_id for c in expand(load_campaign(write(tmp_path, MODAL)))]
    small = yaml.safe_load(SMALL.read_text())
    for name, run in (("spelled.yaml", {"pacing": "spin", "initial_state": "equilibrium"}), ("off.yaml", {"pacing": "sleep"})):
        data = json.loads(json.dumps(small))
        data.setdefault("run", {}).update(run)
        (tmp_path / name).write_text(yaml.safe_dump(data))
        camp = tmp_path / f"camp-{name}"
        camp.write_text(MODAL.replace("base: small.yaml", f"base: {name}"))
        other = [c.case_id for c in expand(load_campaign(camp))]
        if name == "spelled.yaml":
            assert other == ids
        else:
            assert not set(other) & set(ids)


def test_non_default_keeps_a_present_section_whose_values_are_all_defaults():
    from flexwing_ros.config import load_config, non_default

    cfg = load_config(SMALL)
    nd = non_default(cfg)
    assert "run" not in nd or "pacing" not in nd["run"]
    assert "wing" in nd and "name" in nd  # required: always kept
    assert ("sensors" in nd) == (cfg.sensors is not None)  # absent by default: its presence is the value


def test_a_key_added_with_a_default_leaves_the_hashed_config_unchanged():
    """What a later version adding a key does to a case: its value is the default, so the hashed
    part of the config, hence the id and the derived seed, stay the same (they changed with every
    new key while the id hashed the whole resolved config)."""
    import dataclasses
    from dataclasses import replace

    from flexwing_ros.config import RunConfig, load_config, non_default, to_dict

    cfg = load_config(SMALL)
    NewerRun = dataclasses.make_dataclass("NewerRun", [("new_key", float, dataclasses.field(default=0.5))],
                                          bases=(RunConfig,), frozen=True)
    newer = replace(cfg, run=NewerRun(**{f.name: getattr(cfg.run, f.name) for f in dataclasses.fields(RunConfig)}))
    assert to_dict(newer) != to_dict(cfg)  # the whole resolved config did change
    assert non_default(newer) == non_default(cfg)
    assert non_default(replace(newer, run=replace(newer.run, new_key=0.7)))["run"]["new_key"] == 0.7


def test_sampling_is_seeded_and_latin_hypercube_fills_every_stratum(tmp_path):
    text = MODAL.split("grid:")[0] + """\
sample:
  method: latin_hypercube
  n: 8
  seed: 4
  ranges:
    wing.section.GJ: [2.8, 3.6]
    wing.chord: {normal: [0.10, 0.003]}
"""
    cases = expand(load_campaign(write(tmp_path, text)))
    gj = sorted(c.values["wing.section.GJ"] for c in cases)
    # one draw in each eighth of the range: what makes it a Latin hypercube, not Monte Carlo
    assert [int((g - 2.8) / 0.1) for g in gj] == list(range(8))
    assert [c.values for c in expand(load_campaign(write(tmp_path, text, "b.yaml")))] == [c.values for c in cases]
    chords = [c.values["wing.chord"] for c in cases]
    assert all(0.085 < x < 0.115 for x in chords)  # 5 sigma of 0.003 about 0.10: a normal draw
    mc = expand(load_campaign(write(tmp_path, text.replace("latin_hypercube", "monte_carlo"), "mc.yaml")))
    assert [c.values for c in mc] != [c.values for c in cases]


@pytest.mark.parametrize("text, expected", [
    (MODAL.replace("analysis: modal", "analysis: wobble"), "analysis: expected one of run, compare"),
    (MODAL.replace("wing.section.GJ", "wing.section.GJJ"), "grid.wing.section.GJJ: not a config key"),
    (MODAL.replace("[2.8, 3.4]", "[]"), "grid.wing.section.GJ: expected a non-empty list"),
    (MODAL.replace("base: small.yaml", "base: nowhere.yaml"), "base: config file not found"),
    (MODAL + "sample: {n: 0, ranges: {wing.chord: [0.1, 0.2]}}\n", "sample.n: expected a whole number of draws >= 1"),
    (MODAL + "sample: {n: 2, ranges: {wing.chord: [0.2, 0.1]}}\n", "expected low < high"),
    (MODAL + "colour: red\n", "colour: unknown key"),
    (MODAL.replace("args: {modes: 3}", "args: {json: x.json}"), "args.json: set by the campaign"),
    (MODAL.replace("args: {modes: 3}", "args: {wobble: 3}"), "args: unrecognized arguments: --wobble 3 (for `flexwing analyze modal`)"),
])
def test_a_bad_campaign_file_is_one_line_and_exit_2(tmp_path, capsys, text, expected):
    path = write(tmp_path, text)
    assert main(["campaign", str(path), "--out", str(tmp_path / "out"), "--workers", "0", "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert expected in err
    assert not (tmp_path / "out").exists()  # nothing ran


def test_an_invalid_case_is_reported_with_its_values_and_the_others_run(tmp_path, capsys):
    text = MODAL.replace("[2.8, 3.4]", "[-1.0, 3.4]")
    path = write(tmp_path, text)
    out = tmp_path / "out"
    assert main(["campaign", str(path), "--out", str(out), "--workers", "0", "-q"]) == 0
    rows = table(out)
    assert [r["status"] for r in rows] == ["invalid", "invalid", "ok", "ok"]
    assert rows[0]["error"].startswith("invalid case (wing.section.GJ=-1.0, wing.section.EI_flap=1.9)")
    assert "wing.section[0].GJ: expected a positive number" in rows[0]["error"]
    assert rows[2]["frequencies_hz.0"] > 0


def test_a_failing_case_is_recorded_with_its_message_and_the_campaign_goes_on(tmp_path):
    text = MODAL.replace("args: {modes: 3}", "").replace("wing.section.EI_flap: [1.9, 2.2]", "args.modes: [0, 3]")
    out = tmp_path / "out"
    assert main(["campaign", str(write(tmp_path, text)), "--out", str(out), "--workers", "0", "-q"]) == 1
    rows = table(out)
    assert [r["status"] for r in rows] == ["failed", "ok", "failed", "ok"]
    assert rows[0]["error"] == "--modes must be >= 1"
    summary = json.loads((out / "campaign.json").read_text())
    assert (summary["ok"], summary["failed"], summary["pending"]) == (2, 2, 0)


def test_two_workers_give_the_serial_table_and_resume_skips_what_is_on_disk(tmp_path):
    camp = load_campaign(write(tmp_path, MODAL))
    serial, parallel = tmp_path / "serial", tmp_path / "parallel"
    run_serial(CampaignRun(camp, serial), run_case)
    summary = run_on_cluster(CampaignRun(camp, parallel), run_case, workers=2)
    assert summary["ok"] == 4 and summary["workers"] == 2
    assert table(parallel) == table(serial)
    assert len({r["worker"] for r in pq.read_table(parallel / "results.parquet").to_pylist()}) == 2
    # a campaign run again into the same directory needs --resume, and then runs nothing
    with pytest.raises(Exception, match="give --resume"):
        CampaignRun(camp, serial)
    again = CampaignRun(camp, serial, resume=True)
    assert again.skipped == 4 and again.todo() == []


def test_a_killed_campaign_resumes_with_the_cases_it_had_not_finished(tmp_path):
    path = write(tmp_path, MODAL)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, "-m", "flexwing_ros.cli", "campaign", str(path), "--out", str(out),
                             "--workers", "0", "-q"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 240
    while not read_results(out) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.kill()  # SIGKILL: no clean-up at all
    proc.wait()
    first = read_results(out)
    assert 1 <= len(first) < 4, "the campaign was killed after its first case and before its last"
    run = CampaignRun(load_campaign(path), out, resume=True)
    assert run.skipped == len(first)
    run_serial(run, run_case)
    assert {k: v for k, v in read_results(out).items() if k in first} == first  # not run again
    fresh = tmp_path / "fresh"
    run_serial(CampaignRun(load_campaign(path), fresh), run_case)
    assert table(out) == table(fresh)


def test_a_worker_killed_under_a_case_is_retried_once_then_the_case_fails(tmp_path):
    sys.path.insert(0, str(Path(__file__).resolve().parent))  # the workers import the runner by name
    try:
        from fault_runner import dying_runner

        text = MODAL.replace("grid:\n  wing.section.GJ: [2.8, 3.4]\n  wing.section.EI_flap: [1.9, 2.2]",
                             "grid:\n  args.die: [never, once, always]").replace("outputs: [frequencies_hz.0, frequencies_hz.2]",
                                                                                 "outputs: [attempts]")
        camp = load_campaign(write(tmp_path, text))
        summary = run_on_cluster(CampaignRun(camp, tmp_path / "out"), dying_runner, workers=2)
    finally:
        sys.path.pop(0)
    rows = table(tmp_path / "out")
    assert [r["status"] for r in rows] == ["ok", "ok", "failed"]
    assert [r["attempts"] for r in rows[:2]] == [1, 2]  # "once" ran again on a fresh worker
    assert "died 2 times" in rows[2]["error"]
    assert summary["failed"] == 1


def test_status_counts_the_results_on_disk(tmp_path, capsys):
    text = MODAL.replace("args: {modes: 3}", "").replace("wing.section.EI_flap: [1.9, 2.2]", "args.modes: [0, 3]")
    out = tmp_path / "out"
    main(["campaign", str(write(tmp_path, text)), "--out", str(out), "--workers", "0", "-q"])
    capsys.readouterr()
    (out / "cases" / read_results(out).popitem()[0] / "result.json").unlink()
    assert main(["campaign", "status", str(out)]) == 0
    line = capsys.readouterr().out
    assert "4 cases" in line and "1 pending" in line
    assert main(["campaign", "status", str(tmp_path)]) == 2
    assert "not a campaign's results directory" in capsys.readouterr().err


def test_sigterm_stops_the_campaign_cleanly_with_what_is_pending_on_disk(tmp_path):
    path = write(tmp_path, MODAL)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, "-m", "flexwing_ros.cli", "campaign", str(path), "--out", str(out),
                             "--workers", "1"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while not read_results(out) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, err
    summary = json.loads((out / "campaign.json").read_text())
    assert summary["state"] == "interrupted"
    assert summary["ok"] == len(read_results(out)) >= 1
    assert summary["pending"] == 4 - summary["ok"] == len(summary["pending_ids"]) >= 1
    assert "campaign stopped (SIGTERM)" in err and "--resume" in err and "Traceback" not in err
    assert [r["status"] for r in table(out)].count("pending") == summary["pending"]


def test_an_existing_scheduler_runs_the_campaign(tmp_path):
    from distributed import LocalCluster

    camp = load_campaign(write(tmp_path, MODAL))
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        summary = run_on_cluster(CampaignRun(camp, tmp_path / "out"), run_case, scheduler=cluster.scheduler_address)
    assert summary["ok"] == 4 and summary["scheduler"] == cluster.scheduler_address
    serial = tmp_path / "serial"
    run_serial(CampaignRun(camp, serial), run_case)
    assert table(tmp_path / "out") == table(serial)


def test_an_unreachable_scheduler_is_one_line(tmp_path, capsys):
    path = write(tmp_path, MODAL)
    assert main(["campaign", str(path), "--out", str(tmp_path / "o"), "--scheduler", "tcp://127.0.0.1:9", "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("flexwing: error: cannot reach the Dask scheduler at tcp://127.0.0.1:9") and "\n" not in err


RUNS = """\
name: runs
base: small.yaml
analysis: run
grid:
  run.seed: [1, 2]
outputs: [steps, messages]
"""


def test_a_run_case_that_keeps_no_bag_records_none_and_reports_what_the_bagged_run_does(tmp_path, monkeypatch):
    camp = load_campaign(write(tmp_path, RUNS))
    bagged = load_campaign(write(tmp_path, RUNS + "keep_bags: true\n", "kept.yaml"))
    run_serial(CampaignRun(bagged, tmp_path / "kept"), run_case)
    assert len(list((tmp_path / "kept" / "cases").glob("*/bag/metadata.yaml"))) == 2

    import flexwing_ros.tunnel_graph as tunnel_graph

    def no_bag(*args, **kwargs):
        raise AssertionError("a campaign that keeps no bag opened one")

    monkeypatch.setattr(tunnel_graph, "BagRecorder", no_bag)
    run_serial(CampaignRun(camp, tmp_path / "out"), run_case)
    rows = table(tmp_path / "out")
    assert [r["status"] for r in rows] == ["ok", "ok"], [r["error"] for r in rows]
    assert not list((tmp_path / "out" / "cases").glob("*/bag"))
    # the same steps and messages as the runs that recorded their bag
    assert [(r["steps"], r["messages"]) for r in rows] == [(r["steps"], r["messages"]) for r in table(tmp_path / "kept")]
    assert rows[0]["steps"] == 20


def test_run_no_bag_records_nothing_and_refuses_out(tmp_path, capsys, monkeypatch):
    shutil.copy(SMALL, tmp_path / "small.yaml")
    monkeypatch.chdir(tmp_path)  # where the default bag directory would be
    assert main(["run", "small.yaml", "--no-bag", "--json", "run.json", "-q"]) == 0
    doc = json.loads((tmp_path / "run.json").read_text())
    assert doc["bag"] is None and doc["steps"] == 20 and doc["messages"] > 0
    assert "bag:" not in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.json", "small.yaml"]
    assert main(["run", str(tmp_path / "small.yaml"), "--no-bag", "--out", str(tmp_path / "b")]) == 2
    assert "--no-bag" in capsys.readouterr().err and not (tmp_path / "b").exists()


def test_the_embedded_cluster_runs_without_dasks_interactive_bookkeeping():
    from flexwing_ros.cluster import dask_client

    def worker_side(dask_worker):
        return ("profile" in dask_worker.periodic_callbacks, dask_worker.periodic_callbacks["tick"].callback_time)

    def scheduler_side(dask_scheduler):
        return "stealing" in dask_scheduler.extensions, dask_scheduler.periodic_callbacks["tick"].callback_time

    with dask_client(1) as (client, _):
        assert list(client.run(worker_side).values()) == [(False, 1000)]
        assert client.run_on_scheduler(scheduler_side) == (False, 1000)
