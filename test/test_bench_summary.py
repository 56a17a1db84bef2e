"""benchmarks/bench_summary.py reads the figures out of the benchmarks' own output: each parser
against lines as the benchmarks print them now (a format change that the summary would turn
into "n/a" fails here)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import bench_summary  # noqa: E402

GRAPH = """\
inproc, 1 thread: 1000 steps in 0.57 s -> 0.57 ms/step, real-time factor 3.509 (set-up 0.04 s; best of 1)

inproc, 2 threads: 1000 steps in 0.62 s -> 0.62 ms/step, real-time factor 3.245 (set-up 0.04 s; best of 1)

  ms per step, callbacks   1 thread   2 threads
  structure                   0.202      0.248
  aero                        0.133      0.167
  gust_generator              0.040      0.033
  sdt                         0.030      0.048  (worker on 2 threads)
  adxl345                     0.028      0.036  (worker on 2 threads)
  fbg_interrogator            0.022      0.029  (worker on 2 threads)
  tunnel                      0.011      0.010

  CPU ms per step, callbacks (thread clock, least of the repeats)
  structure                   0.201      0.224

dds (config: [['tunnel']]): 1000 steps in 0.80 s -> 0.80 ms/step, real-time factor 2.500 (set-up 2 s)  (load 1.40)
dds (config), best of 2: 0.79 ms/step, real-time factor 2.523; dds / inproc wall time per step: 1.29
"""

UVLM = """\
limit: 1398 M interactions/s at 65 flops each
           numpy reference:     16.5 M interactions/s  (  1.2 % of the limit)
  step, unrelated segments:    712.3 M interactions/s  ( 51.0 % of the limit)
"""


def test_graph_rows_read_the_one_thread_run_the_dds_best_and_the_wall_time_table():
    rows = {name: value for name, value, _ in bench_summary.graph_rows(GRAPH)}
    assert rows["tunnel test RTF, inproc"] == "3.509 (0.57 ms/step)"
    assert rows["tunnel test RTF, dds"] == "2.523 (0.79 ms/step)"
    assert rows["node callbacks per step, structure"] == "0.202 ms"  # the wall-time table, one thread
    assert rows["node callbacks per step, sdt"] == "0.030 ms"
    assert "n/a" not in rows.values()


def test_uvlm_rows_read_names_with_spaces():
    rows = bench_summary.uvlm_rows(UVLM)
    assert [name for name, _, _ in rows] == ["Biot-Savart throughput, numpy reference",
                                            "Biot-Savart throughput, step, unrelated segments"]
    assert rows[1][1] == "712.3 M interactions/s, 51.0 % of the limit"
