"""The compiled unsteady step (core/aero/_step.py) against the numpy engine, and its held inverse.

Tolerances. Both paths do the same arithmetic on O(1e2..1e3) terms of O(1) values, in nearly the
same order; the compiled solve is refined to a relative residual of 1e-13 (the reference LU solve
is good to cond(A) eps ~ 1e-14). Differences measured: ~1e-15 of the field's scale on gamma and
the forces, ~1e-13 on dGamma/dt (a difference quotient: round-off of gamma over dt). The tests
hold each field to 1e-12 of its scale: gamma max|gamma|, dGamma/dt max|gamma| / dt, forces
max|panel force|, couples and moments max|panel force| times the chord (the total moment: the sum of the panel forces times the span),
velocities |V|.
Without numba the compiled kernels run as plain Python (slow, the same code): these tests use
small lattices so they run under FLEXWING_NO_NUMBA=1 too.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexwing_ros.core.aero import SinusoidalGust, UnsteadyVLM, UVLMConfig, rectangular_grid
from flexwing_ros.core.aero import _step

V = np.array([0.0, 14.0, 0.0])
CHORD = 0.1
SPAN = 0.9
REL = 1e-12


def _wing(m: int = 3, n: int = 5):
    return rectangular_grid(0.9, CHORD, m, n, elastic_axis=0.5, alpha=math.radians(3.0))


def _deformed(g0, k: int):
    """A bending, heaving, twisting wing at step k, and its grid velocity."""
    g = g0.copy()
    x = g0[..., 0] / 0.9
    g[..., 2] += 3e-3 * math.sin(0.5 * k) * x**2 + 1e-3 * math.sin(0.3 * k) * (g0[..., 1] - 0.0) / CHORD * x
    gv = np.zeros_like(g)
    gv[..., 2] = 0.08 * math.cos(0.5 * k) * x**2
    gv[..., 1] = 0.01 * math.sin(0.7 * k)
    return g, gv


def _run(step_kernel: str, steps: int = 6, speeds=None, m: int = 3, n: int = 5, wake: float = 3.0, **cfg):
    g0 = _wing(m, n)
    sol = UnsteadyVLM(UVLMConfig(step_kernel=step_kernel, wake_length_chords=wake, **cfg))
    st = sol.initialize(g0, V)
    gust = SinusoidalGust(0.4, 5.0, 14.0, reference_y=-0.05)
    out = []
    for k in range(steps):
        g, gv = _deformed(g0, k)
        v = None if speeds is None else speeds[k]
        st, r = sol.step(st, g, gv, freestream=v, gust=gust)
        out.append((st, r))
    return out, sol


def _assert_same(a, b) -> None:
    for (sa, ra), (sb, rb) in zip(a, b):
        gs = np.abs(ra.gamma).max()
        fs = np.abs(ra.panel_forces).max()
        np.testing.assert_allclose(rb.gamma, ra.gamma, rtol=0, atol=REL * gs)
        np.testing.assert_allclose(sb.gamma_wake, sa.gamma_wake, rtol=0, atol=REL * gs)
        np.testing.assert_allclose(rb.dgamma_dt, ra.dgamma_dt, rtol=0, atol=REL * gs / sa.dt)
        np.testing.assert_allclose(rb.collocation_velocity, ra.collocation_velocity, rtol=0, atol=REL * 14.0)
        for f in ("panel_forces", "force"):
            np.testing.assert_allclose(getattr(rb, f), getattr(ra, f), rtol=0, atol=REL * fs)
        np.testing.assert_allclose(rb.panel_moments, ra.panel_moments, rtol=0, atol=REL * fs * CHORD)
        # the total moment about the root sums every panel force times its arm (up to the span)
        np.testing.assert_allclose(rb.moment, ra.moment, rtol=0, atol=REL * fs * ra.gamma.size * SPAN)
        np.testing.assert_allclose(rb.panel_points, ra.panel_points, rtol=0, atol=1e-15)
        np.testing.assert_allclose(rb.delta_p, ra.delta_p, rtol=0, atol=REL * np.abs(ra.delta_p).max())
        np.testing.assert_allclose(rb.spanwise_cl, ra.spanwise_cl, rtol=0, atol=REL * np.abs(ra.spanwise_cl).max())
        scale = fs * ra.gamma.size
        assert rb.lift == pytest.approx(ra.lift, rel=0, abs=REL * scale)
        assert rb.drag == pytest.approx(ra.drag, rel=0, abs=REL * scale)
        q_s = ra.dynamic_pressure * ra.reference_area
        assert rb.CL == pytest.approx(ra.CL, rel=0, abs=REL * scale / q_s)
        assert rb.CM == pytest.approx(ra.CM, rel=0, abs=REL * scale / q_s)
        for f in ("t", "dynamic_pressure", "reference_area", "reference_chord"):
            assert getattr(rb, f) == pytest.approx(getattr(ra, f), rel=1e-15)
        assert (sb.t, sb.step, sb.smooth, sb.dt) == (sa.t, sa.step, sa.smooth, sa.dt)
        np.testing.assert_array_equal(sb.wake_grid, sa.wake_grid)


@pytest.mark.parametrize("far_wake", ["horseshoe", "none"])
@pytest.mark.parametrize("merge", [0.0, 0.25])
@pytest.mark.parametrize("mirror", [False, True])
@pytest.mark.parametrize("order", [1, 2])
def test_compiled_step_equals_the_reference(far_wake: str, merge: float, mirror: bool, order: int) -> None:
    cfg = dict(far_wake=far_wake, wake_merge_ratio=merge, mirror_root=mirror, dgamma_order=order)
    ref, sr = _run("reference", **cfg)
    comp, sc = _run("compiled", **cfg)
    assert not sr.compiled and sc.compiled
    _assert_same(ref, comp)


def test_compiled_step_equals_the_reference_through_a_speed_change() -> None:
    # The tunnel speeds up at step 3: the wake is resampled (another wake shape, the same lattice).
    speeds = [V, V, V, V * 1.1, V * 1.1, V * 1.1, V * 1.15]
    ref, _ = _run("reference", steps=7, speeds=speeds, wake=6.0)
    comp, sol = _run("compiled", steps=7, speeds=speeds, wake=6.0)
    assert ref[-1][0].gamma_wake.shape != ref[0][0].gamma_wake.shape  # resampled indeed
    _assert_same(ref, comp)


def test_results_do_not_alias_the_buffers() -> None:
    out, _ = _run("compiled", steps=3)
    (s1, r1), (s2, r2) = out[1], out[2]
    for a in (r1.gamma, r1.panel_forces, r1.collocation_velocity, r1.panel_points, s1.gamma_wake):
        for b in (r2.gamma, r2.panel_forces, r2.collocation_velocity, r2.panel_points, s2.gamma_wake):
            assert not np.shares_memory(a, b)
    assert s2.gamma_prev is s1.gamma  # the state chain, not a copy of a buffer


def test_the_held_inverse_solves_a_deforming_wing_exactly() -> None:
    # 40 steps of a bending wing: the inverse is held over many steps (the counter), every solve
    # still equals a fresh LU solve of the reference engine to 1e-12 of max|gamma|.
    steps = 40
    ref, sr = _run("reference", steps=steps, m=2, n=4)
    comp, sc = _run("compiled", steps=steps, m=2, n=4)
    _assert_same(ref, comp)
    assert sr.factorizations == steps  # the reference factorizes every new geometry
    assert 1 <= sc.factorizations <= steps // 4  # held
    assert sc.refinement_sweeps >= steps // 2  # and refined (a held inverse is not exact)
    assert sc.compiled_solves == steps


def _system(rng, n: int):
    a = np.eye(n) * 3.0 + rng.normal(scale=0.3, size=(n, n))
    return a, rng.normal(size=n)


@pytest.mark.parametrize("size", [16, 64])
def test_refinement_reaches_the_fresh_solution_and_refactors_when_it_must(size: int) -> None:
    rng = np.random.default_rng(size)
    a0, _ = _system(rng, size)
    counters = np.zeros(5, dtype=np.int64)
    minv_t = np.empty((size, size))
    x, r, dx = np.empty(size), np.empty(size), np.empty(size)
    # First solve: no inverse held, one is made.
    b = rng.normal(size=size)
    assert _step._held_solve(np.ascontiguousarray(a0.T), minv_t, b, counters, x, r, dx)
    assert counters[_step.FACTORIZATIONS] == 1
    np.testing.assert_allclose(x, np.linalg.solve(a0, b), rtol=0, atol=1e-12 * np.abs(x).max())
    # A slightly different matrix: refined with the held inverse, no new one.
    a1 = a0 + rng.normal(scale=1e-6, size=a0.shape)
    assert _step._held_solve(np.ascontiguousarray(a1.T), minv_t, b, counters, x, r, dx)
    assert counters[_step.FACTORIZATIONS] == 1 and counters[_step.LAST_SWEEPS] >= 1
    assert np.linalg.norm(b - a1 @ x) <= _step.REFINE_TOL * np.linalg.norm(b)
    np.testing.assert_allclose(x, np.linalg.solve(a1, b), rtol=0, atol=1e-12 * np.abs(x).max())
    # A very different one: the refinement would not contract fast enough, so it is inverted anew.
    a2 = a0 + rng.normal(scale=0.2, size=a0.shape)
    assert _step._held_solve(np.ascontiguousarray(a2.T), minv_t, b, counters, x, r, dx)
    assert counters[_step.FACTORIZATIONS] == 2
    np.testing.assert_allclose(x, np.linalg.solve(a2, b), rtol=0, atol=1e-12 * np.abs(x).max())


def test_step_kernel_is_checked_and_numpy_keeps_the_reference() -> None:
    with pytest.raises(ValueError, match="step_kernel"):
        UVLMConfig(step_kernel="gpu")
    assert not UnsteadyVLM(UVLMConfig(kernel="numpy")).compiled
    assert not UnsteadyVLM(UVLMConfig(step_kernel="reference")).compiled
    assert UnsteadyVLM(UVLMConfig(step_kernel="compiled")).compiled


def test_compiled_step_rejects_bad_input_like_the_reference() -> None:
    g = _wing()
    sol = UnsteadyVLM(UVLMConfig(step_kernel="compiled", wake_length_chords=2.0))
    st = sol.initialize(g, V)
    with pytest.raises(ValueError, match="panels"):
        sol.step(st, _wing(3, 4))
    with pytest.raises(ValueError, match="grid_velocity"):
        sol.step(st, g, np.zeros((2, 2, 3)))
    with pytest.raises(ValueError, match="gust"):
        sol.step(st, g, gust=lambda p, t: np.zeros((1, 3)))
    flat = g.copy()
    flat[1] = flat[0]
    with pytest.raises(ValueError, match="degenerate"):
        sol.step(st, flat)
