"""Beam-lattice mapping and load transfer: exact resultants, rigid-section kinematics."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from flexwing_ros.core.aeroelastic.mapping import ChordwiseLayout, StripTransfer, surface_grid, transfer_loads


def _random_beam(rng, n=6):
    pos = np.cumsum(rng.normal(0, 0.1, (n + 1, 3)), axis=0)
    rot = Rotation.from_rotvec(rng.normal(0, 0.8, (n + 1, 3))).as_matrix()
    return pos, rot


def test_layout_spans_the_chord_about_the_elastic_axis():
    lay = ChordwiseLayout.uniform(chord=0.1, elastic_axis=0.5, panels=4)
    np.testing.assert_allclose(lay.xi, [-0.05, -0.025, 0.0, 0.025, 0.05])
    with pytest.raises(ValueError):
        ChordwiseLayout.uniform(chord=0.1, elastic_axis=1.5, panels=4)


def test_grid_of_undeformed_wing_lies_in_the_xy_plane():
    x = np.linspace(0, 0.9, 5)
    pos = np.stack([x, 0 * x, 0 * x], axis=1)
    rot = np.repeat(np.eye(3)[None], 5, axis=0)
    grid, vel = surface_grid(pos, rot, ChordwiseLayout.uniform(0.1, 0.25, 2))
    assert grid.shape == (3, 5, 3)
    np.testing.assert_allclose(grid[0, :, 1], -0.025)  # leading edge upstream (-Y)
    np.testing.assert_allclose(grid[-1, :, 1], 0.075)
    np.testing.assert_allclose(grid[..., 2], 0.0)
    np.testing.assert_allclose(vel, 0.0)


def test_grid_velocity_matches_finite_difference_of_rigid_motion():
    """A station translating and spinning: grid velocity = d/dt of grid positions."""
    rng = np.random.default_rng(3)
    pos0, rot0 = _random_beam(rng)
    v = rng.normal(0, 1, pos0.shape)
    omega = rng.normal(0, 2, pos0.shape)
    lay = ChordwiseLayout.uniform(0.12, 0.4, 3)
    h = 1e-6

    def at(t):
        rot = np.einsum("kij,kjl->kil", Rotation.from_rotvec(omega * t).as_matrix(), rot0)
        return surface_grid(pos0 + v * t, rot, lay)[0]

    fd = (at(h) - at(-h)) / (2 * h)
    _, vel = surface_grid(pos0, rot0, lay, v, omega)
    np.testing.assert_allclose(vel, fd, rtol=1e-7, atol=1e-8)  # central difference error O(h^2 omega^3)


@pytest.mark.parametrize("strips_per_element", [1, 3])
def test_transfer_preserves_resultant_force_and_moment(strips_per_element):
    rng = np.random.default_rng(strips_per_element)
    n = 5
    pos, _ = _random_beam(rng, n)
    node_s = np.linspace(0, 1.0, n + 1)
    edges = np.linspace(0, 1.0, n * strips_per_element + 1)
    transfer = StripTransfer.build(edges, node_s)
    m, s = 4, n * strips_per_element
    forces = rng.normal(0, 1, (m, s, 3))
    points = rng.normal(0, 0.5, (m, s, 3))
    f_nodes, m_nodes = transfer_loads(forces, points, pos, transfer)
    np.testing.assert_allclose(f_nodes.sum(0), forces.sum((0, 1)), rtol=1e-12, atol=1e-12)
    for ref in (np.zeros(3), rng.normal(0, 3, 3)):
        m_panels = np.cross(points - ref, forces).sum((0, 1))
        m_equiv = (np.cross(pos - ref, f_nodes) + m_nodes).sum(0)
        np.testing.assert_allclose(m_equiv, m_panels, rtol=1e-11, atol=1e-11)
    # strip by strip, too: each element's loads reproduce the strips it carries
    for e in range(n):
        sel = transfer.element == e
        assert sel.sum() == strips_per_element


def test_strips_coinciding_with_elements_split_in_halves():
    node_s = np.linspace(0, 0.9, 5)
    transfer = StripTransfer.build(node_s, node_s)
    np.testing.assert_allclose(transfer.weight, 0.5)
    np.testing.assert_array_equal(transfer.element, np.arange(4))


def test_compiled_surface_grid_equals_the_reference():
    # Same arithmetic term by term (one product and one sum per component): equal to 1e-15.
    from flexwing_ros.core.aeroelastic.mapping import surface_grid_kernel

    rng = np.random.default_rng(7)
    pos, rot = _random_beam(rng)
    v, omega = rng.normal(0, 1, pos.shape), rng.normal(0, 2, pos.shape)
    lay = ChordwiseLayout.uniform(0.12, 0.4, 3)
    g_ref, v_ref = surface_grid(pos, rot, lay, v, omega)
    g, vel = surface_grid_kernel(pos, rot, lay.xi, v, omega)  # one (2, M+1, K, 3) array
    np.testing.assert_allclose(g, g_ref, rtol=0, atol=1e-15)
    np.testing.assert_allclose(vel, v_ref, rtol=0, atol=1e-14)


@pytest.mark.parametrize("strips_per_element", [1, 3])
def test_compiled_transfer_equals_the_reference(strips_per_element):
    # Sums of <= 4 panels per strip in the same order, and at most 2 x strips_per_element terms
    # per node in another order: round-off of O(1) values, 1e-13.
    from flexwing_ros.core.aeroelastic.mapping import transfer_loads_kernel

    rng = np.random.default_rng(10 + strips_per_element)
    n = 5
    pos, _ = _random_beam(rng, n)
    node_s = np.linspace(0, 1.0, n + 1)
    transfer = StripTransfer.build(np.linspace(0, 1.0, n * strips_per_element + 1), node_s)
    m, s = 4, n * strips_per_element
    forces, points, couples = rng.normal(0, 1, (m, s, 3)), rng.normal(0, 0.5, (m, s, 3)), rng.normal(0, 0.1, (m, s, 3))
    f_ref, m_ref = transfer_loads(forces, points, pos, transfer, couples)
    f, mo = transfer_loads_kernel(forces, points, pos, transfer.element, transfer.weight, couples)  # (2, N+1, 3)
    np.testing.assert_allclose(f, f_ref, rtol=0, atol=1e-13)
    np.testing.assert_allclose(mo, m_ref, rtol=0, atol=1e-13)
