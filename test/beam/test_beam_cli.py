"""The config -> beam builder and the ``flexwing analyze modal|static|transient`` commands."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from flexwing_ros.assembly import build_structure, root_rotation
from flexwing_ros.config import config_from_dict, load_config

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "config" / "meng2021.yaml"


def _config(tmp_path: Path, **wing: object) -> Path:
    data = yaml.safe_load(CONFIG.read_text())
    data["wing"].update(wing)
    path = tmp_path / "case.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_builder_maps_the_wing_section() -> None:
    cfg = load_config(CONFIG)
    st = build_structure(cfg.wing)
    beam = st.beam
    sec = beam.sections
    w = cfg.wing
    assert beam.n_elements == w.elements and sec.length == pytest.approx(w.span)
    # GA null: shear is rigid; 4 strains per element (extension, twist, two bendings).
    assert beam.n_dof == 4 * w.elements and not sec.active[:, 1:3].any()
    k = np.diag(sec.stiffness[0])
    s = w.section[0]
    assert k[0] == s.EA and k[3] == s.GJ and k[4] == s.EI_flap and k[5] == s.EI_chord
    assert beam.total_mass == pytest.approx(w.span * s.mass + sum(p.mass for p in w.point_masses))
    # Root angle of attack: positive raises the leading edge (at -Y) toward +Z.
    C0 = root_rotation(3.0)
    assert C0[2, 1] < 0  # G2 (downstream) tilts down, so the leading edge goes up
    np.testing.assert_allclose(sec.root_rotation, root_rotation(w.root_alpha_deg))
    assert st.gravity is not None and st.damping is not None


def test_builder_cg_offset_and_tables(tmp_path: Path) -> None:
    data = yaml.safe_load(CONFIG.read_text())
    base = data["wing"]["section"]
    data["wing"]["section"] = [dict(base, s=0.0, cg=0.6), dict(base, s=0.5, mass=1.0)]
    st = build_structure(config_from_dict(data).wing)
    sec = st.beam.sections
    n = sec.n_elements
    # cg 0.6 of a 0.1 m chord with the axis at 0.5: 10 mm downstream (+G2) on the first half.
    np.testing.assert_allclose(sec.cg_offset[: n // 2, 0], 0.01)
    np.testing.assert_allclose(sec.mass[n // 2:], 1.0)


def test_analyze_modal_json(run_cli, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "modal.json"
    code, stdout, _ = run_cli("analyze", "modal", CONFIG, "--modes", "5", "--json", out, "--plots", tmp_path / "p")
    assert code == 0, stdout
    data = json.loads(out.read_text())
    f = data["frequencies_hz"]
    assert len(f) == 5 and f == sorted(f)
    assert [m["frequency_hz"] for m in data["modes"]] == f
    assert data["modes"][0]["kind"] == "flap" and {m["kind"] for m in data["modes"]} <= {"flap", "chord", "torsion", "axial"}
    assert (tmp_path / "p" / "mode_shapes.png").is_file()


def test_analyze_static_dead_and_follower(run_cli, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    path = _config(tmp_path, gravity=[0.0, 0.0, 0.0], root_alpha_deg=0.0, point_masses=[])
    out = tmp_path / "s.json"
    code, _, err = run_cli("analyze", "static", path, "--tip-force", "0", "0", "3", "--steps", "4", "--json", out)
    assert code == 0, err
    d = json.loads(out.read_text())
    # The paper's Fig. 13 load on the bare ruler (PL^2/EI = 1.18): the tip rises ~0.31 m.
    assert 0.30 < d["tip_displacement"][2] < 0.33 and d["tip_displacement"][0] < -0.05
    assert abs(d["tip_displacement"][1]) < 1e-12 and d["load_steps"] == [0.25, 0.5, 0.75, 1.0]
    assert d["tip_rotation_vector"][1] < 0 and d["iterations"] > 0
    code, _, err = run_cli("analyze", "static", path, "--tip-moment", "0", "-2.0672", "0", "--follower", "--json", out)
    assert code == 0, err
    d = json.loads(out.read_text())
    # A pure moment EI kappa: an arc of curvature 1 /m over 0.9 m, exact for any element count.
    kL = 0.9
    np.testing.assert_allclose(d["tip_displacement"], [np.sin(kL) - 0.9, 0.0, 1 - np.cos(kL)], atol=1e-8)
    np.testing.assert_allclose(d["tip_rotation_vector"], [0.0, -kL, 0.0], atol=1e-8)


def test_analyze_transient_json(run_cli, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "t.json"
    code, _, err = run_cli("analyze", "transient", CONFIG, "--tip-force-amplitude", "0", "0", "1", "--frequency", "1",
                           "--duration", "0.1", "--dt", "0.002", "--json", out, "--plots", tmp_path)
    assert code == 0, err
    d = json.loads(out.read_text())
    assert len(d["t"]) == 51 and len(d["tip_displacement"]) == 51 and d["t"][-1] == pytest.approx(0.1)
    assert d["tip_displacement"][0] == [0.0, 0.0, 0.0] and d["tip_displacement"][-1][2] > 0
    assert (tmp_path / "tip_displacement.png").is_file()


def test_user_errors_exit_2(run_cli, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    code, _, err = run_cli("analyze", "static", CONFIG, "--tip-force", "0", "0", "1", "--steps", "0")
    assert code == 2 and "--steps" in err
    code, _, err = run_cli("analyze", "modal", tmp_path / "missing.yaml")
    assert code == 2 and "not found" in err
    code, _, err = run_cli("analyze", "static", CONFIG)
    assert code == 2


def test_mode_shape_axes_keep_round_off_flat() -> None:
    """Two bending modes whose twist is round-off (1e-14 rad): the shared twist axis is set by the
    bending's own scale (AXIS_FLOOR of its slope over the span), not stretched to the noise; a set
    with real torsion keeps its own twist range."""
    from flexwing_ros.commands.analyze_beam import AXIS_FLOOR, mode_axes

    s = np.linspace(0.0, 2.0, 9)
    disp = [np.column_stack([0 * s, 0 * s, (s / 2) ** 2 * a]) for a in (1.5, -0.8)]
    noise = [np.column_stack([1e-14 * np.sin(7 * s), 0 * s, 0 * s]) for _ in range(2)]
    d, r = mode_axes(disp, noise, span=2.0)
    assert d == pytest.approx(1.5 * 1.1)
    assert r == pytest.approx(AXIS_FLOOR * 1.5 / 2.0 * 1.1)  # 8e-4 rad: the 1e-14 twist draws flat
    torsion = [np.column_stack([0.3 * s / 2, 0 * s, 0 * s])]
    d, r = mode_axes(disp[:1], torsion, span=2.0)
    assert r == pytest.approx(0.3 * 1.1) and d == pytest.approx(1.5 * 1.1)
