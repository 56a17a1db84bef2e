"""The uncertainty of a sampled campaign's outputs: median, 5-95 % band, and what drives them.

    python -m flexwing_ros.campaign.uq DIR [--outputs flutter_speed flutter_frequency_hz]
                                           [--json F] [--plot F.png]

reads ``DIR/results.parquet`` of a finished ``flexwing campaign`` with a ``sample:`` section
(config/campaigns/flutter-uq.yaml) and reports, for each numeric output:

- the cases that gave a value (``ok`` and not null: a flutter search that found no crossing in its
  range gives null, and is counted, not dropped silently);
- the median and the 5 % and 95 % quantiles (linear interpolation between order statistics, as
  ``numpy.quantile``'s default): with 64 cases the 5 % quantile sits between the 4th and 5th
  smallest values, so the band's ends carry a sampling error of a few cases' spacing;
- Spearman's rank correlation of the output with each swept input, largest magnitude first: which
  inputs the output is most sensitive to over their ranges, monotone relations included. With n
  cases a correlation of magnitude below about 2 / sqrt(n) (0.25 at n = 64) cannot be told from
  none: those are flagged ``significant: false``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flexwing_ros.campaign.plots import save_figure

#: the quantiles of the band
BAND = (0.05, 0.95)


@dataclass(frozen=True)
class OutputSpread:
    """One output over the campaign's cases."""

    output: str
    cases: int  # cases with a value
    missing: int  # ok cases without one (e.g. no crossing in the speed range), plus failed ones
    median: float | None
    band: tuple[float, float] | None
    sensitivities: list[dict[str, Any]]  # {input, rank_correlation, significant}, largest first

    def as_json(self) -> dict[str, Any]:
        return {"output": self.output, "cases": self.cases, "missing": self.missing, "median": self.median,
                "band_5_95": list(self.band) if self.band else None, "sensitivities": self.sensitivities}


def rank_correlation(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rho: Pearson's correlation of the ranks (ties share their mean rank)."""
    from scipy.stats import rankdata

    rx, ry = rankdata(x), rankdata(y)
    rx, ry = rx - rx.mean(), ry - ry.mean()
    denom = math.sqrt(float(rx @ rx) * float(ry @ ry))
    return float(rx @ ry) / denom if denom > 0.0 else 0.0


def spread(rows: list[dict[str, Any]], inputs: list[str], output: str) -> OutputSpread:
    """The spread of ``output`` over ``rows`` (the results table's rows) and its rank
    correlation with each of ``inputs``."""
    have = [r for r in rows if r.get("status") == "ok" and isinstance(r.get(output), (int, float))
            and not isinstance(r.get(output), bool) and math.isfinite(r[output])]
    missing = len(rows) - len(have)
    if not have:
        return OutputSpread(output, 0, missing, None, None, [])
    y = np.array([r[output] for r in have], dtype=float)
    lo, med, hi = np.quantile(y, [BAND[0], 0.5, BAND[1]])
    threshold = 2.0 / math.sqrt(len(have))  # ~2 standard errors of rho under independence
    sens = []
    for key in inputs:
        x = np.array([r[key] for r in have], dtype=float)
        rho = rank_correlation(x, y) if len(have) > 2 else 0.0
        sens.append({"input": key, "rank_correlation": round(rho, 4), "significant": abs(rho) >= threshold})
    sens.sort(key=lambda s: -abs(s["rank_correlation"]))
    return OutputSpread(output, len(have), missing, float(med), (float(lo), float(hi)), sens)


def numeric_inputs(rows: list[dict[str, Any]], swept: list[str]) -> list[str]:
    return [k for k in swept if any(isinstance(r.get(k), (int, float)) and not isinstance(r.get(k), bool)
                                    for r in rows)]


def summarize(out: Path, outputs: list[str] | None = None) -> dict[str, Any]:
    """The spread of each output of the campaign in ``out`` (its results.parquet and campaign.json)."""
    import pyarrow.parquet as pq

    from flexwing_ros.errors import UsageError

    table = out / "results.parquet"
    if not table.exists():
        raise UsageError(f"{table} does not exist: run the campaign first (flexwing campaign FILE --out {out})")
    rows = pq.read_table(table).to_pylist()
    meta = json.loads((out / "campaign.json").read_text()) if (out / "campaign.json").exists() else {}
    fixed = {"case_id", "index", "status", "error", "seed", "wall_time_s", "worker"}
    columns = [k for k in (rows[0] if rows else {}) if k not in fixed]
    wanted = outputs or list(meta.get("outputs") or [])
    if not wanted:
        raise UsageError("name the outputs to summarize (--outputs)")
    unknown = [k for k in wanted if k not in columns]
    if unknown:
        raise UsageError(f"{unknown[0]!r} is not a column of {table} (columns: {', '.join(columns)})")
    swept = meta.get("swept") or [k for k in columns if k not in wanted and k not in (meta.get("outputs") or [])]
    inputs = numeric_inputs(rows, [k for k in swept if k in columns])
    return {"campaign": str(out), "cases": len(rows), "inputs": inputs,
            "outputs": [spread(rows, inputs, k).as_json() for k in wanted]}


def plot(summary: dict[str, Any], rows: list[dict[str, Any]], path: Path) -> Path:
    """Each output's histogram with its band, and its scatter against its two strongest inputs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outs = [o for o in summary["outputs"] if o["cases"]]
    fig, axes = plt.subplots(len(outs), 3, figsize=(12, 3.4 * max(1, len(outs))), squeeze=False)
    for row_axes, o in zip(axes, outs):
        key = o["output"]
        y = [r[key] for r in rows if r.get("status") == "ok" and isinstance(r.get(key), (int, float))]
        ax = row_axes[0]
        ax.hist(y, bins=min(16, max(4, len(y) // 4)), color="0.7", edgecolor="0.3")
        for v, style in ((o["median"], "-"), (o["band_5_95"][0], "--"), (o["band_5_95"][1], "--")):
            ax.axvline(v, color="C3", ls=style)
        ax.set_xlabel(key)
        ax.set_ylabel("cases")
        ax.set_title(f"median {o['median']:.4g}, 5-95 % {o['band_5_95'][0]:.4g} - {o['band_5_95'][1]:.4g}", fontsize=9)
        for ax, s in zip(row_axes[1:], o["sensitivities"][:2]):
            pts = [(r[s["input"]], r[key]) for r in rows if r.get("status") == "ok"
                   and isinstance(r.get(key), (int, float))]
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o", ms=4, color="C0")
            ax.set_xlabel(s["input"])
            ax.set_ylabel(key)
            ax.set_title(f"rank correlation {s['rank_correlation']:+.2f}", fontsize=9)
    return save_figure(fig, path)


def format_summary(summary: dict[str, Any]) -> str:
    lines = [f"{summary['campaign']}: {summary['cases']} cases"]
    for o in summary["outputs"]:
        if not o["cases"]:
            lines.append(f"  {o['output']}: no case gave a value ({o['missing']} without one)")
            continue
        lines.append(f"  {o['output']}: median {o['median']:.4g}, 5-95 % band {o['band_5_95'][0]:.4g} to "
                     f"{o['band_5_95'][1]:.4g} ({o['cases']} cases; {o['missing']} without a value)")
        for s in o["sensitivities"]:
            flag = "" if s["significant"] else "  (not significant)"
            lines.append(f"    rank correlation with {s['input']}: {s['rank_correlation']:+.2f}{flag}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    from flexwing_ros.errors import UsageError

    ap = argparse.ArgumentParser(prog="python -m flexwing_ros.campaign.uq", description=__doc__.splitlines()[0])
    ap.add_argument("campaign_dir", type=Path, metavar="DIR")
    ap.add_argument("--outputs", nargs="+", default=None, help="outputs to summarize (default: the campaign's)")
    ap.add_argument("--json", type=Path, default=None, help="write the summary as JSON")
    ap.add_argument("--plot", type=Path, default=None, help="write the figure (PNG)")
    args = ap.parse_args(argv)
    try:
        summary = summarize(args.campaign_dir, args.outputs)
    except UsageError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(format_summary(summary))
    if args.json is not None:
        args.json.write_text(json.dumps(summary, indent=1) + "\n")
    if args.plot is not None:
        import pyarrow.parquet as pq

        plot(summary, pq.read_table(args.campaign_dir / "results.parquet").to_pylist(), args.plot)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
