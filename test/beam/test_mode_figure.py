"""`analyze modal --plots`: every requested mode, on axes fixed and shared by all, twist labelled."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_mode_figure_draws_every_mode_on_common_axes(run_cli, tmp_path, monkeypatch):
    import matplotlib.figure

    figures = []
    save = matplotlib.figure.Figure.savefig

    def keep(self, *args, **kwargs):
        figures.append(self)
        return save(self, *args, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", keep)
    code, _, err = run_cli("analyze", "modal", ROOT / "config" / "meng2021.yaml", "--modes", "7", "--plots", tmp_path)
    assert code == 0, err
    (fig,) = figures
    shapes = [ax for ax in fig.axes if ax.get_visible() and ax.get_title(loc="left").startswith("mode ")]
    assert sorted(int(ax.get_title(loc="left").split(":")[0].split()[1]) for ax in shapes) == list(range(1, 8))
    twins = [ax for ax in fig.axes if ax.get_visible() and ax.get_ylabel() == "twist (rad)"]
    assert len(twins) == 7
    # one scale for every mode: a bending mode's round-off twist is not blown up into a shape
    assert len({ax.get_ylim() for ax in shapes}) == 1 and len({ax.get_ylim() for ax in twins}) == 1
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == ["Uy chordwise (m)", "Uz flapwise (m)", "twist (rad)"]
