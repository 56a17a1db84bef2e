"""AeroPart with the compiled step (kernels for the mapping, the UVLM step and the load transfer)
against the numpy reference, over a deforming wing in a gust.

Tolerance: the UVLM results differ at ~1e-15 of their scale (test/aero/test_aero_compiled_step.py);
the nodal loads sum a strip's panels in the same order: 1e-12 of max|nodal force| (moments: times
the chord).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from flexwing_ros.core.aero import SinusoidalGust, UVLMConfig
from flexwing_ros.core.aeroelastic.coupling import AeroPart, WingKinematics
from flexwing_ros.core.aeroelastic.mapping import ChordwiseLayout


def _kin(node_s, t):
    x = node_s / node_s[-1]
    w = 2 * math.pi * 6.0
    pos = np.zeros((len(node_s), 3))
    pos[:, 0] = node_s
    pos[:, 2] = 0.01 * math.sin(w * t) * x**2
    vel = np.zeros_like(pos)
    vel[:, 2] = 0.01 * w * math.cos(w * t) * x**2
    th = math.radians(3.0) + 0.03 * math.sin(w * t) * x
    rot = np.zeros((len(node_s), 3, 3))
    rot[:, 0, 0] = 1.0
    rot[:, 1, 1], rot[:, 2, 1], rot[:, 1, 2], rot[:, 2, 2] = np.cos(th), np.sin(th), -np.sin(th), np.cos(th)
    om = np.zeros_like(pos)
    om[:, 0] = 0.03 * w * math.cos(w * t) * x
    return WingKinematics(t, pos, rot, vel, om)


def test_compiled_aero_part_equals_the_reference():
    node_s = np.linspace(0.0, 0.9, 7)
    lay = ChordwiseLayout.uniform(0.1, 0.5, 3)
    cfg = UVLMConfig(wake_length_chords=4.0, reference_chord=0.1, reference_area=0.09)
    gust = SinusoidalGust(0.5, 4.0, 14.0, reference_y=-0.05)
    runs = {}
    for sk in ("reference", "compiled"):
        part = AeroPart(lay, node_s, replace(cfg, step_kernel=sk), np.array([0.0, 14.0, 0.0]))
        assert part.compiled == (sk == "compiled")
        dt = 0.002
        st, first = part.initialize(_kin(node_s, 0.0), dt)
        out = [first]
        for k in range(1, 8):
            st, loads = part.solve(st, _kin(node_s, k * dt), gust)
            out.append(loads)
        runs[sk] = out
    for a, b in zip(runs["reference"], runs["compiled"]):
        fs = np.abs(a.forces).max()
        np.testing.assert_allclose(b.forces, a.forces, rtol=0, atol=1e-12 * fs)
        np.testing.assert_allclose(b.moments, a.moments, rtol=0, atol=1e-12 * fs * 0.1)
        np.testing.assert_allclose(b.force, a.force, rtol=0, atol=1e-12 * fs * len(node_s))
        assert b.lift == a.lift or abs(b.lift - a.lift) <= 1e-12 * fs * len(node_s)
        assert b.t == a.t
        np.testing.assert_array_equal(b.rotations, a.rotations)
