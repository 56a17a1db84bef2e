"""Whether a reconstruction meets both of the paper's linear flutter results at once.

    python -m flexwing_ros.campaign.linear_targets DIR [--plot F.png] [--json F]

reads the results of ``config/campaigns/linear-targets.yaml`` (eigenvalue flutter about the
undeformed wing over the torsional stiffness GJ and the tip bar's inertia about the span axis),
prints the flutter speed / frequency table, marks the cases inside both targets (31 m/s +-5 %,
14.2 Hz +-10 %) and those inside the physically defensible region, and draws speed and frequency
against GJ, one line per tip-bar inertia, with the target bands shaded.

A case whose flutter frequency is far below its neighbours' (another branch reported: the
torsion branch's crossing was not found) is marked ``branch?`` and left out of the lines rather
than drawn as a point of the torsion branch.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from flexwing_ros.campaign.plots import save_figure

GJ_KEY = "wing.section.GJ"
TIP_KEY = "wing.point_masses.0.inertia.0"
#: the paper's linear flutter result and the tolerances the reconstruction is held to
SPEED_TARGET, SPEED_TOL = 31.0, 0.05
FREQ_TARGET, FREQ_TOL = 14.2, 0.10
#: the defensible region: GJ of the thin strip (3.09 N m^2) up to +15 % from the rib clamps (the
#: film spans 3 mm gaps and adds none); the tip bar's inertia at least that of a uniform 200 mm,
#: 62 g bar centred on the spar, m l^2 / 12 = 2.07e-4 kg m^2 (an offset or clamp only adds)
GJ_RANGE = (2.9, 3.6)
TIP_MIN = 2.07e-4
#: a frequency below this fraction of the median of its GJ row is another branch
BRANCH_JUMP = 0.6


def _cells(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    cells = []
    for r in rows:
        if r.get("status") != "ok":
            continue
        v, f = r.get("flutter_speed"), r.get("flutter_frequency_hz")
        cells.append({"GJ": r[GJ_KEY], "tip_inertia": r[TIP_KEY], "speed": v, "frequency_hz": f})
    for c in cells:
        row = sorted(x["frequency_hz"] for x in cells if x["tip_inertia"] == c["tip_inertia"] and x["frequency_hz"])
        median = row[len(row) // 2] if row else None
        c["branch_lost"] = c["frequency_hz"] is None or (median is not None and c["frequency_hz"] < BRANCH_JUMP * median)
        c["meets_both"] = (not c["branch_lost"] and abs(c["speed"] / SPEED_TARGET - 1.0) <= SPEED_TOL
                           and abs(c["frequency_hz"] / FREQ_TARGET - 1.0) <= FREQ_TOL)
        c["defensible"] = GJ_RANGE[0] <= c["GJ"] <= GJ_RANGE[1] and c["tip_inertia"] >= TIP_MIN
    return sorted(cells, key=lambda c: (c["GJ"], c["tip_inertia"]))


def verdict(cells: list[dict[str, Any]]) -> dict[str, int]:
    """How many cases meet both targets, and how many of those lie in the defensible region."""
    return {"meets_both": sum(c["meets_both"] for c in cells),
            "defensible_and_both": sum(c["meets_both"] and c["defensible"] for c in cells)}


def table(cells: list[dict[str, Any]]) -> str:
    tips = sorted({c["tip_inertia"] for c in cells})
    gjs = sorted({c["GJ"] for c in cells})
    head = "| GJ (N m^2) | " + " | ".join(f"tip bar {t:.3g} kg m^2" for t in tips) + " |"
    lines = [head, "|---|" + "---|" * len(tips)]
    for g in gjs:
        out = []
        for t in tips:
            c = next((x for x in cells if x["GJ"] == g and x["tip_inertia"] == t), None)
            if c is None or c["branch_lost"]:
                out.append("branch?")
                continue
            mark = " **both**" if c["meets_both"] else ""
            out.append(f"{c['speed']:.1f} m/s, {c['frequency_hz']:.1f} Hz{mark}")
        lines.append(f"| {g:g} | " + " | ".join(out) + " |")
    return "\n".join(lines)


def plot(cells: list[dict[str, Any]], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_v, ax_f) = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, target, tol in ((ax_v, SPEED_TARGET, SPEED_TOL), (ax_f, FREQ_TARGET, FREQ_TOL)):
        ax.axhspan(target * (1 - tol), target * (1 + tol), color="C2", alpha=0.15, label="paper +- tolerance")
        ax.axvspan(*GJ_RANGE, color="0.85", alpha=0.5, label="defensible GJ")
    for i, t in enumerate(sorted({c["tip_inertia"] for c in cells})):
        pts = [c for c in cells if c["tip_inertia"] == t and not c["branch_lost"]]
        style = "-" if t >= TIP_MIN else ":"
        label = f"tip bar {t:.3g} kg m^2" + ("" if t >= TIP_MIN else " (below a 200 mm bar's)")
        ax_v.plot([c["GJ"] for c in pts], [c["speed"] for c in pts], "o" + style, color=f"C{i}", label=label)
        ax_f.plot([c["GJ"] for c in pts], [c["frequency_hz"] for c in pts], "o" + style, color=f"C{i}")
    ax_v.set_ylabel("linear flutter speed (m/s)")
    ax_f.set_ylabel("linear flutter frequency (Hz)")
    for ax in (ax_v, ax_f):
        ax.set_xlabel("GJ (N m^2)")
        ax.grid(alpha=0.3)
    ax_v.legend(fontsize=7)
    fair = verdict(cells)["defensible_and_both"]
    said = f"{fair} defensible case(s) meet both targets" if fair else "no defensible case meets both targets"
    fig.suptitle(f"Eigenvalue flutter about the undeformed wing: {said}", fontsize=10)
    return save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    import pyarrow.parquet as pq

    ap = argparse.ArgumentParser(prog="python -m flexwing_ros.campaign.linear_targets",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("campaign_dir", type=Path, metavar="DIR")
    ap.add_argument("--plot", type=Path, default=None)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    path = args.campaign_dir / "results.parquet"
    if not path.exists():
        print(f"error: {path} does not exist: run flexwing campaign config/campaigns/linear-targets.yaml "
              f"--out {args.campaign_dir} first", file=sys.stderr)
        return 2
    rows = pq.read_table(path).to_pylist()
    if not rows or GJ_KEY not in rows[0] or TIP_KEY not in rows[0]:
        print(f"error: {path} is not a sweep over {GJ_KEY} and {TIP_KEY}", file=sys.stderr)
        return 2
    cells = _cells(rows)
    print(table(cells))
    counts = verdict(cells)
    print(f"cases meeting both targets: {counts['meets_both']}; of them in the defensible region: "
          f"{counts['defensible_and_both']}")
    if args.json is not None:
        args.json.write_text(json.dumps({"cells": cells, **counts}, indent=1) + "\n")
    if args.plot is not None:
        plot(cells, args.plot)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
