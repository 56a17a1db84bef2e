"""Campaign figures: each output against each swept input; a scatter matrix for sampled campaigns."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from flexwing_ros.outputs import plots_dir


#: resolution of every campaign figure
DPI = 110


def save_figure(fig: Any, path: Path) -> Path:
    """Lay out, write (its directory made if need be) and close a campaign figure; its path."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _numeric(values: list[Any]) -> bool:
    return any(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def plot_campaign(out: Path, camp: Any, table_path: Path) -> list[Path]:
    """Write the figures of a campaign's results table into ``out``; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pyarrow.parquet as pq

    directory = plots_dir(out)
    assert directory is not None
    table = pq.read_table(table_path).to_pylist()
    rows = [r for r in table if r["status"] == "ok"]
    inputs = [k for k in camp.swept if _numeric([r[k] for r in rows])]
    outputs = [k for k in camp.outputs if _numeric([r[k] for r in rows])]
    paths = []
    for y in outputs:
        if not inputs:
            break
        fig, axes = plt.subplots(1, len(inputs), figsize=(4.2 * len(inputs), 3.6), squeeze=False)
        for ax, x in zip(axes[0], inputs):
            others = [k for k in camp.grid if k != x and k in inputs]
            if others and x in camp.grid:  # a grid: one line per value of the next swept input
                key = others[0]
                for level in sorted({r[key] for r in rows}):
                    pts = sorted((r[x], r[y]) for r in rows if r[key] == level and r[y] is not None)
                    ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=f"{key} = {level:g}")
                ax.legend(fontsize=7)
            else:
                pts = [(r[x], r[y]) for r in rows if r[y] is not None and r[x] is not None]
                ax.plot([p[0] for p in pts], [p[1] for p in pts], "o", ms=3)
            ax.set_xlabel(x)
            ax.set_ylabel(y)
            ax.grid(alpha=0.3)
        fig.suptitle(f"{camp.name}: {y} ({len(rows)} cases ok)")
        paths.append(save_figure(fig, directory / f"{y.replace('.', '_')}.png"))
    if camp.sample and len(inputs) + len(outputs) >= 2:
        keys = inputs + outputs
        n = len(keys)
        fig, axes = plt.subplots(n, n, figsize=(2.2 * n, 2.2 * n), squeeze=False)
        for i, yk in enumerate(keys):
            for j, xk in enumerate(keys):
                ax = axes[i][j]
                vals = [(r[xk], r[yk]) for r in rows if r[xk] is not None and r[yk] is not None]
                if i == j:
                    ax.hist([v[0] for v in vals], bins=12)
                else:
                    ax.plot([v[0] for v in vals], [v[1] for v in vals], ".", ms=3)
                if i == n - 1:
                    ax.set_xlabel(xk, fontsize=7)
                if j == 0:
                    ax.set_ylabel(yk, fontsize=7)
                ax.tick_params(labelsize=6)
        fig.suptitle(f"{camp.name}: scatter matrix")
        paths.append(save_figure(fig, directory / "scatter_matrix.png"))
    return paths
