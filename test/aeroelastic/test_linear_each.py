"""Flutter by eigenvalues about each speed's own equilibrium (analyze flutter-linear --about each)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from flexwing_ros.core.aeroelastic.linear_each import MAC_MIN, Roots, crossings, mac, track

ROOT = Path(__file__).resolve().parents[2]


def _roots(speed, damping, freq, shapes):
    return Roots(speed, np.array(damping, float), np.array(freq, float), ("flap", "torsion"),
                 np.array(shapes, complex))


def test_tracking_follows_the_shapes_when_two_modes_swap_order():
    """The torsion root (shape e2) is second at the first two speeds and first at the third (its
    frequency fell below the bending one's): tracked by shape, its damping crosses zero between
    12 and 14 m/s; read by position, the "second root" would be the bending mode at 14 m/s and
    no crossing would be seen."""
    e1, e2 = [1.0, 0.05, 0.0], [0.0, 1.0, 0.1]
    roots = [_roots(10.0, [-0.02, -0.05], [7.0, 12.0], [e1, e2]),
             _roots(12.0, [-0.02, -0.01], [7.1, 9.0], [e1, e2]),
             _roots(14.0, [+0.03, -0.02], [6.5, 7.2], [e2, e1])]  # swapped
    torsion = track(roots)[1]
    assert torsion.damping.tolist() == [-0.05, -0.01, 0.03] and torsion.frequency_hz.tolist() == [12.0, 9.0, 6.5]
    assert np.all(torsion.mac > 0.99)
    (c,) = crossings(track(roots))
    assert (c.branch, c.onset, c.low, c.high) == (1, True, 12.0, 14.0)
    naive = [r.damping[1] for r in roots]  # by position: never positive
    assert max(naive) < 0


def test_a_match_below_mac_min_is_no_crossing():
    e1, e2, e3 = [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]
    roots = [_roots(10.0, [-0.02, -0.05], [7.0, 12.0], [e1, e2]),
             _roots(12.0, [-0.02, +0.04], [7.1, 9.0], [e1, e3])]  # the second root is a new shape
    torsion = track(roots)[1]
    assert torsion.mac[1] < MAC_MIN and torsion.lost_at() == [12.0]
    assert crossings(track(roots)) == []


def test_mac_is_one_for_scaled_complex_shapes_and_zero_for_orthogonal():
    a = np.array([[1.0 + 1j, 2.0, 0.0]])
    assert mac(a, (0.3 - 2j) * a)[0, 0] == pytest.approx(1.0, abs=1e-12)
    assert mac(a, np.array([[0.0, 0.0, 1.0]]))[0, 0] == 0.0


@pytest.mark.slow
def test_about_each_equals_about_undeformed_where_the_equilibrium_is_undeformed(tmp_path):
    """At zero angle of attack and without gravity the wing's equilibrium is undeformed at every
    speed, so the analysis about each speed's equilibrium must give the flutter point of the
    analysis about the undeformed wing (meng2021: 30.5 m/s). Tolerance 2e-3 of the speed: the
    refinement about each equilibrium stops at 1e-3 (EACH_XTOL), the undeformed one at 1e-4;
    the frequency moves with the speed along the branch (~0.3 Hz per m/s), so 0.5 %."""
    from flexwing_ros.analysis.linear_flutter import run_linear_flutter, run_linear_flutter_each
    from flexwing_ros.config import config_from_dict

    data = yaml.safe_load((ROOT / "config" / "meng2021.yaml").read_text())
    data["wing"]["root_alpha_deg"] = 0.0
    data["wing"]["gravity"] = [0.0, 0.0, 0.0]
    cfg = config_from_dict(data)
    speeds = np.array([28.0, 30.0, 32.0])
    _, fixed = run_linear_flutter(cfg, speeds, about="undeformed")
    each = run_linear_flutter_each(cfg, speeds)
    assert fixed.flutter is not None and each.flutter is not None
    assert each.flutter.speed == pytest.approx(fixed.flutter.speed, rel=2e-3)
    assert each.flutter.frequency_hz == pytest.approx(fixed.flutter.frequency_hz, rel=5e-3)
    assert all(eq is not None and np.abs(eq.tip_displacement).max() < 1e-9 for eq in each.equilibria)


def test_a_duplicated_root_loses_the_branch_and_leaves_a_bracket():
    """Where two p-k continuations land on one eigenvalue (a coalescence), both branches matched to
    it are lost there; the torsion branch's fall through zero across that speed is reported as a
    bracket, not interpolated through the duplicate."""
    e1, e2 = [1.0, 0.05, 0.0], [0.0, 1.0, 0.1]
    mid = [0.5, 0.7, 0.05]
    roots = [_roots(20.0, [-0.20, +0.05], [7.0, 7.5], [e1, e2]),
             _roots(21.0, [-0.26, -0.26], [6.7, 6.7], [mid, mid]),   # one root, twice
             _roots(22.0, [-0.16, -0.04], [6.9, 6.1], [e1, e2])]
    torsion = track(roots)[1]
    assert torsion.mac[1] == 0.0 and torsion.lost_at() == [21.0]
    (c,) = [c for c in crossings(track(roots)) if c.branch == 1]
    assert (c.onset, c.low, c.high, c.tracked) == (False, 20.0, 22.0, False)


def test_the_eigenvalue_analyses_damp_with_the_time_domain_models_matrix():
    """The time domain integrates one constant damping matrix, the config's modal damping on the
    undeformed wing's modes (assembly.build_model). About a deformed equilibrium the p-k model's
    modal damping is that matrix projected on the equilibrium's modes (default), or, with
    damping_about="equilibrium", one built on those modes: M(q) changes with the deflection, so the
    two differ, and only the first is the linearization of the model the time domain runs."""
    from flexwing_ros.analysis.linear_flutter import setup_linear_flutter
    from flexwing_ros.assembly import build_model, damping_matrix
    from flexwing_ros.config import load_config

    cfg = load_config(ROOT / "config" / "meng2021.yaml")
    C = build_model(cfg).damping
    same = setup_linear_flutter(cfg, 5, "deformed", equilibrium_speed=18.0)
    Phi = same.model.shapes
    # exact but for round-off: the same matrix and the same congruence
    assert np.allclose(same.model.damping, Phi @ C @ Phi.T, rtol=1e-12, atol=1e-12 * np.abs(same.model.damping).max())
    own = setup_linear_flutter(cfg, 5, "deformed", equilibrium_speed=18.0, damping_about="equilibrium")
    C_q = damping_matrix(cfg.wing, own.beam, own.equilibrium.q)
    assert np.allclose(own.model.damping, Phi @ C_q @ Phi.T, rtol=1e-12, atol=1e-12 * np.abs(own.model.damping).max())
    # the bent wing's M(q) moves the modes the damping is built on: its modal damping differs
    # by several per cent (the eigenvalue onset of meng2021 by 0.37 m/s, docs/linear_flutter.md)
    d_same, d_own = np.diag(same.model.damping), np.diag(own.model.damping)
    assert np.max(np.abs(d_own - d_same) / d_same) > 0.02
    with pytest.raises(ValueError, match="damping_about"):
        setup_linear_flutter(cfg, 5, "deformed", equilibrium_speed=18.0, damping_about="deflected")


def test_the_wake_delay_reaches_the_lattice():
    """--wake-delay is the lattice's LatticeSettings.wake_delay (test_linear_pitch_incidence.py
    validates both delays against the time-domain UVLM); quasi-steadily the two are one lattice."""
    from flexwing_ros.analysis.linear_flutter import setup_linear_flutter
    from flexwing_ros.config import load_config

    cfg = load_config(ROOT / "config" / "meng2021.yaml")
    step = setup_linear_flutter(cfg, 3)
    cent = setup_linear_flutter(cfg, 3, wake_delay="centroid")
    assert step.aero.settings.wake_delay == "step" and cent.aero.settings.wake_delay == "centroid"
    assert np.allclose(cent.aero.gaf(0.0), step.aero.gaf(0.0), rtol=0.0, atol=1e-12 * np.abs(step.aero.gaf(0.0)).max())
    assert not np.allclose(cent.aero.gaf(0.3j), step.aero.gaf(0.3j), rtol=1e-3)
