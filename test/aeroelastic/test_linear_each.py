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
