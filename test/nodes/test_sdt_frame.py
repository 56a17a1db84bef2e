"""The SDT shape is in the wing frame B even though the root section is pitched (root angle of attack)."""

from __future__ import annotations

from flexwing_ros import assembly
from flexwing_ros.assembly import structural_model
from flexwing_ros.core.beam import BeamLoads, StaticSolver


def test_sdt_of_a_pitched_root_matches_the_truth_in_b(small_cfg):
    """Bend the small wing (3 deg root pitch) by a tip load; read its strains with noise-free gratings."""
    from dataclasses import replace

    cfg = replace(small_cfg, sensors=replace(small_cfg.sensors, fbg=replace(small_cfg.sensors.fbg, noise_pm=0.0,
                                                                            resolution_pm=0.0)))
    beam = structural_model(cfg).beam
    q = StaticSolver(beam).solve(BeamLoads.tip(beam.n_elements, force=[0.0, 0.0, 1.0])).q
    fbg = assembly.fbg_interrogator(cfg)
    strains = fbg.measure(0, 0.0, fbg.surface_strains(beam.full_strains(q), beam.sections.node_arc_lengths)).strains
    shape = assembly.shape_sensing(cfg).reconstruct(strains)
    s = shape.stations * cfg.wing.span
    truth = beam.kinematics_at(q, None, None, s).positions - beam.kinematics_at(0 * q, None, None, s).positions
    tip = truth[-1]
    assert tip[2] > 0.1  # a large deflection toward +Z
    # nose-up root pitch tilts the section's G3 downstream: sin(3 deg) of the flap deflection shows in +Y
    assert tip[1] > 0.04 * tip[2]
    # five noise-free gratings on an 8-element beam: the flap error is the SDT's own (about 2 %,
    # see test_tunnel_graph); the chordwise component must agree to the same fraction, which it
    # cannot if the shape were left in the root section's frame (an error of sin(3 deg) Uz)
    err = shape.displacements[-1] - tip
    assert abs(err[2]) < 0.03 * tip[2]
    assert abs(err[1]) < 0.03 * abs(tip[1]) + 0.002 * tip[2]
