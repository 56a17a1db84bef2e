"""The uncertainty summary of a sampled campaign (flexwing_ros.campaign.uq) on tables with known answers."""

from __future__ import annotations

import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from flexwing_ros.campaign import uq


def _write(tmp_path, rows, outputs, swept):
    table = pa.table({k: [r[k] for r in rows] for k in rows[0]})
    pq.write_table(table, tmp_path / "results.parquet")
    (tmp_path / "campaign.json").write_text(json.dumps({"outputs": outputs, "swept": swept}))


def _rows(n=64, seed=3):
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(0, 1, n), rng.uniform(0, 1, n)
    speed = 18.0 + 2.0 * a  # driven by a alone, monotone: rank correlation exactly +1, none with b
    rows = [{"case_id": f"c{i}", "index": i, "a": float(a[i]), "b": float(b[i]), "speed": float(speed[i]),
             "status": "ok", "error": None, "seed": 0, "wall_time_s": 1.0, "worker": "w"} for i in range(n)]
    return rows, speed


def test_band_median_and_sensitivities_of_a_known_table(tmp_path):
    rows, speed = _rows()
    rows[5]["speed"] = None  # a search with no crossing: counted as missing, not used
    rows[6]["status"] = "failed"
    _write(tmp_path, rows, ["speed"], ["a", "b"])
    (out,) = uq.summarize(tmp_path)["outputs"]
    kept = np.delete(speed, [5, 6])
    assert (out["cases"], out["missing"]) == (62, 2)
    assert out["median"] == pytest.approx(float(np.median(kept)), rel=1e-12)  # the same order statistics
    assert out["band_5_95"] == pytest.approx(list(np.quantile(kept, [0.05, 0.95])), rel=1e-12)
    first, second = out["sensitivities"]
    assert first["input"] == "a" and first["rank_correlation"] == pytest.approx(1.0, abs=1e-12)
    # b is independent of speed: |rho| is below 2 / sqrt(62) = 0.25 unless a 1-in-20 draw (seed fixed)
    assert second["input"] == "b" and abs(second["rank_correlation"]) < 0.25 and not second["significant"]


def test_a_decreasing_relation_has_a_negative_rank_correlation():
    x = np.arange(10.0)
    assert uq.rank_correlation(x, -x**3) == pytest.approx(-1.0, abs=1e-12)  # monotone, not linear
    assert uq.rank_correlation(x, np.ones(10)) == 0.0  # a constant output: no sensitivity


def test_the_command_prints_writes_json_and_the_figure(tmp_path, capsys):
    rows, _ = _rows()
    _write(tmp_path, rows, ["speed"], ["a", "b"])
    assert uq.main([str(tmp_path), "--json", str(tmp_path / "uq.json"), "--plot", str(tmp_path / "uq.png")]) == 0
    text = capsys.readouterr().out
    assert "speed: median" in text and "rank correlation with a: +1.00" in text
    assert json.loads((tmp_path / "uq.json").read_text())["outputs"][0]["output"] == "speed"
    assert (tmp_path / "uq.png").stat().st_size > 1000


def test_a_missing_table_or_output_is_one_line(tmp_path, capsys):
    assert uq.main([str(tmp_path)]) == 2
    assert "does not exist" in capsys.readouterr().err
    rows, _ = _rows(8)
    _write(tmp_path, rows, ["speed"], ["a", "b"])
    assert uq.main([str(tmp_path), "--outputs", "flutter_speed"]) == 2
    assert "'flutter_speed' is not a column" in capsys.readouterr().err
