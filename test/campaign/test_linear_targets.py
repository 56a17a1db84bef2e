"""The both-linear-targets verdict (flexwing_ros.campaign.linear_targets) on a table with known cells."""

from __future__ import annotations

import pyarrow as pa
import pyarrow.parquet as pq

from flexwing_ros.campaign import linear_targets as lt


def _rows(cells):
    return [{lt.GJ_KEY: g, lt.TIP_KEY: t, "flutter_speed": v, "flutter_frequency_hz": f, "status": "ok"}
            for g, t, v, f in cells]


def test_cells_are_classified_against_both_targets_and_the_defensible_region():
    cells = lt._cells(_rows([
        (3.1, 2.07e-4, 30.6, 12.0),   # defensible, speed met, frequency 15 % low
        (3.4, 2.07e-4, 31.5, 13.5),   # defensible and inside both tolerances
        (4.5, 2.07e-4, 31.0, 14.2),   # both met, but GJ outside the defensible range
        (3.1, 1.0e-4, 31.0, 14.0),    # both met, but the bar lighter than a 200 mm bar
        (3.3, 2.07e-4, 42.9, 5.9),    # another branch: far below its column's median frequency
    ]))
    by = {(c["GJ"], c["tip_inertia"]): c for c in cells}
    assert not by[3.1, 2.07e-4]["meets_both"] and by[3.1, 2.07e-4]["defensible"]
    assert by[3.4, 2.07e-4]["meets_both"] and by[3.4, 2.07e-4]["defensible"]
    assert by[4.5, 2.07e-4]["meets_both"] and not by[4.5, 2.07e-4]["defensible"]
    assert by[3.1, 1.0e-4]["meets_both"] and not by[3.1, 1.0e-4]["defensible"]
    assert by[3.3, 2.07e-4]["branch_lost"] and not by[3.3, 2.07e-4]["meets_both"]
    assert "branch?" in lt.table(cells) and "**both**" in lt.table(cells)


def test_the_command_reads_a_campaign_and_refuses_another(tmp_path, capsys):
    rows = _rows([(3.1, 2.07e-4, 30.6, 12.0), (3.4, 2.07e-4, 32.1, 12.5)])
    pq.write_table(pa.table({k: [r[k] for r in rows] for k in rows[0]}), tmp_path / "results.parquet")
    assert lt.main([str(tmp_path), "--plot", str(tmp_path / "f.png")]) == 0
    out = capsys.readouterr().out
    assert "cases meeting both targets: 0; of them in the defensible region: 0" in out
    assert (tmp_path / "f.png").stat().st_size > 1000
    other = tmp_path / "other"
    other.mkdir()
    pq.write_table(pa.table({"x": [1.0], "status": ["ok"]}), other / "results.parquet")
    assert lt.main([str(other)]) == 2
    assert "is not a sweep over" in capsys.readouterr().err
