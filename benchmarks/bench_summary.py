"""The real-time targets' figures, gathered from one ``make bench`` run (printed, never asserted).

Usage: ``python benchmarks/bench_summary.py DIR``

``make bench`` runs every bench with its output in ``DIR/<bench>.log`` and, for the benches that
write one, a JSON file (``sharpy.json``, ``flutter.json``, ``pacing.json``, ``startup.json``); this
script reads them and prints one table: figure, measured, target. A figure whose bench did not
run, or printed nothing this script recognises, is shown as "n/a" with the reason.
"""

from __future__ import annotations

import json
import os
import platform
import re
import sys
from pathlib import Path

NODES = ("aero", "structure", "adxl345", "fbg_interrogator", "sdt", "gust_generator", "tunnel")
NODE_TARGETS = {"aero": "<= 0.45 ms", "structure": "<= 0.30 ms", "adxl345": "<= 0.05 ms",
                "fbg_interrogator": "<= 0.05 ms", "sdt": "<= 0.1 ms", "gust_generator": "<= 0.05 ms", "tunnel": ""}


def _json(d: Path, name: str) -> dict | None:
    p = d / name
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError):
        return None


def _log(d: Path, name: str) -> str:
    try:
        return (d / name).read_text()
    except OSError:
        return ""


def graph_rows(text: str) -> list[tuple[str, str, str]]:
    rows = []
    # "inproc, 1 thread: ... -> 0.57 ms/step, real-time factor 3.509" (the first is one thread) and
    # "dds (config), best of 3: 0.75 ms/step, real-time factor 2.676" (older: "inproc: ...")
    for transport, pattern, target in (
            ("inproc", r"^inproc(?:, 1 thread)?: .*?([\d.]+) ms/step, real-time factor ([\d.]+)",
             ">= 2 (>= 1 on any 2-core machine)"),
            ("dds", r"^dds \(.*?\), best of \d+: ([\d.]+) ms/step, real-time factor ([\d.]+)|"
                    r"^dds: .*?([\d.]+) ms/step, real-time factor ([\d.]+)", ">= 1.5")):
        m = re.search(pattern, text, re.M)
        got = [g for g in (m.groups() if m else ()) if g is not None]
        rows.append((f"tunnel test RTF, {transport}", f"{got[1]} ({got[0]} ms/step)" if got else "n/a", target))
    # the wall-time table's first column (one thread): "  structure   0.202   0.248"
    block = text.split("ms per step, callbacks", 1)[1].split("\n\n", 1)[0] if "ms per step, callbacks" in text else ""
    for node in NODES:
        m = re.search(rf"^\s+{node}\s+([\d.]+)", block, re.M)
        rows.append((f"node callbacks per step, {node}", f"{m.group(1)} ms" if m else "n/a", NODE_TARGETS[node]))
    return rows


def sharpy_rows(doc: dict | None) -> list[tuple[str, str, str]]:
    if doc is None:
        return [("SHARPy's wing, SHARPy / flexwing", "n/a (bench_sharpy wrote no JSON)", ">= 150x")]
    rows = []
    for r in doc["rows"]:
        what = f"SHARPy's wing {r['label']}, merge {r['merge']:g}: flexwing ms/step"
        val = f"{r['ms']:.2f} wall [{r['cpu_ms']:.2f} CPU]"
        if "baseline_ms" in r:
            val += f"; {doc['baseline_rev']} {r['baseline_ms']:.2f} [{r['baseline_cpu_ms']:.2f}], " \
                   f"{r['speedup_vs_baseline']:.2f}x [{r['cpu_speedup_vs_baseline']:.2f}x] faster"
        rows.append((what, val, ">= 3.2x (4x32) / 2.9x (8x32) faster than today"))
        if "sharpy_s" in r:
            rows.append((f"SHARPy's wing {r['label']}, merge {r['merge']:g}: SHARPy / flexwing",
                         f"{r['sharpy_over_ours']:.0f}x wall [{r['sharpy_over_ours_cpu']:.0f}x CPU] "
                         f"(SHARPy {r['sharpy_s']:.3f} s/step)", ">= 150x"))
    if doc.get("note"):
        rows.append(("SHARPy", doc["note"], ""))
    return rows


def uvlm_rows(text: str) -> list[tuple[str, str, str]]:
    hits = re.findall(r"^\s*(.+?): +([\d.]+) M interactions/s +\( *([\d.]+) % of", text, re.M)
    if not hits:
        return [("Biot-Savart throughput", "n/a (no throughput line in bench_uvlm's output)", ">= 40 % of the limit")]
    return [(f"Biot-Savart throughput, {name}", f"{rate} M interactions/s, {pct} % of the limit", ">= 40 % of the limit")
            for name, rate, pct in hits]


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__.splitlines()[2].strip(), file=sys.stderr)
        return 2
    d = Path(sys.argv[1])
    rows: list[tuple[str, str, str]] = []
    rows += graph_rows(_log(d, "bench_graph.log"))
    try:
        rows += sharpy_rows(_json(d, "sharpy.json"))
    except (KeyError, TypeError) as exc:
        rows.append(("SHARPy's wing", f"n/a (sharpy.json lacks {exc})", ">= 150x"))
    rows += uvlm_rows(_log(d, "bench_uvlm.log"))
    st = _json(d, "startup.json")
    try:
        got = "n/a" if st is None else (
            f"{st['first']['setup_s']:.2f} / {st['later_setup_median_s']:.2f} s set-up "
            f"({st['first']['outside_graph_s']:.2f} / {st['later_outside_graph_median_s']:.2f} s the command less "
            "the graph's run)")
    except (KeyError, TypeError) as exc:
        got = f"n/a (startup.json lacks {exc})"
    rows.append(("start-up before step 0, first / later runs", got, "later <= 0.5 s"))
    fl = _json(d, "flutter.json")
    if fl is None:
        rows.append(("analyze flutter meng2021", "n/a", "<= 20 s on 2 cores"))
    for r in (fl or {}).get("runs", []):
        rows.append((f"analyze flutter meng2021, {r['workers']} process(es)",
                     f"{r['wall_s']:.1f} s ({r['probes']} probes, flutter {r['flutter_speed']:.3f} m/s)"
                     if r["flutter_speed"] is not None else f"{r['wall_s']:.1f} s", "<= 20 s on 2 cores"))
    pc = _json(d, "pacing.json")
    if pc is None:
        rows.append(("paced run, 60 s simulated", "n/a", "no step later than 2 ms"))
    elif pc.get("overruns") is None:
        rows.append(("paced run, 60 s simulated", f"RTF {pc['realtime_factor']:.3f}; no overruns/worst_lag_s keys "
                     "in this revision's summary", "no step later than 2 ms"))
    else:
        rows.append(("paced run, 60 s simulated", f"overruns {pc['overruns']}, worst lag {1e3 * pc['worst_lag_s']:.2f} ms",
                     "no step later than 2 ms"))
    load = os.getloadavg()
    print("\n== summary of the real-time figures")
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"load average now {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (each bench prints its own)")
    w0 = max(len(r[0]) for r in rows)
    w1 = min(90, max(len(r[1]) for r in rows))
    print(f"{'figure':<{w0}}  {'measured':<{w1}}  target")
    for a, b, c in rows:
        print(f"{a:<{w0}}  {b:<{w1}}  {c}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
