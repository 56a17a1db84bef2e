"""The beam's evaluation and Newmark step compiled whole (core/beam/_step.py) equal the numpy reference.

Tolerances: the compiled kernels do the same arithmetic as the reference in another order (and the
mass matrix by composite sums instead of J^T m J), so one evaluation agrees to a few ulps of its
largest entry (1e-13 relative: sums of O(100) terms of O(1) values). Whole runs of steps agree
to 1e-9 relative: every Newton update solves with the scaled iteration matrix (condition up to
~1e5 here), which amplifies the round-off of the residual, 20-30 steps carry it over, and the
reference factors with LAPACK, whose last bits depend on the BLAS kernel: the largest difference
measured was 8e-12 with OPENBLAS_CORETYPE=Haswell and 1.9e-11 with Prescott (the meng2021 runs),
so 1e-9 keeps a margin of 50 over the worst, while a wrong or missing term (a load, a mass entry) moves
the states by 1e-4 or more. The iteration counts must be identical.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flexwing_ros.core.aeroelastic.coupling import AeroLoads
from flexwing_ros.core.beam import BeamLoads, BeamSections, NewmarkIntegrator, PointMass, StrainBeam
from flexwing_ros.core.beam import kinematics as kin

from beam_fixtures import general_beam, random_state

ROOT = Path(__file__).resolve().parents[2]
STEPS_RTOL = 1e-9  # whole runs of Newmark steps, compiled against the reference (module docstring)
compiled_only = pytest.mark.skipif(not kin._kernels.AVAILABLE, reason="numba not available")


def _both(f):  # type: ignore[no-untyped-def]
    """f() with the compiled kernels, then with the numpy reference."""
    old = kin.USE_COMPILED
    out = {}
    try:
        for flag in (True, False):
            kin.USE_COMPILED = flag
            out[flag] = f()
    finally:
        kin.USE_COMPILED = old
    return out[True], out[False]


def _all_loads(beam: StrainBeam, seed: int) -> BeamLoads:
    rng = np.random.default_rng(seed)
    nn, n = beam.n_elements + 1, beam.n_elements
    return BeamLoads(
        nodal_forces=rng.normal(size=(nn, 3)), nodal_moments=rng.normal(size=(nn, 3)),
        follower_forces=rng.normal(size=(nn, 3)), follower_moments=rng.normal(size=(nn, 3)),
        distributed_forces=rng.normal(size=(n, 3)), distributed_moments=rng.normal(size=(n, 3)),
        gravity=np.array([0.3, -1.0, -9.81]),
    )


def meng_structure():  # type: ignore[no-untyped-def]
    from flexwing_ros.assembly.structure import structural_model
    from flexwing_ros.config import load_config

    return structural_model(load_config(ROOT / "config" / "meng2021.yaml"))


def sharpy_beam(n: int = 32) -> StrainBeam:
    """SHARPy's flexible cantilever: six strains per element (GA finite in both shear directions)."""
    return StrainBeam(BeamSections.uniform(
        0.9, n, EA=1.1025e7, GA2=3.544e6, GA3=3.544e6, GJ=3.103, EI2=2.067, EI3=1125.5, mass=0.5569,
        inertia=(1e-4, 5e-5, 5e-5), point_masses=(PointMass(0.9, 0.062),),
    ))


def _close(a: np.ndarray, b: np.ndarray, rtol: float) -> None:
    assert a.shape == b.shape
    assert np.abs(a - b).max() <= rtol * max(1.0, float(np.abs(b).max()))


@compiled_only
@pytest.mark.parametrize("shear", [True, False], ids=["six-strain", "rigid-shear"])
def test_evaluation_equals_reference(shear: bool) -> None:
    beam = general_beam(n=6, shear=shear)
    loads = _all_loads(beam, 3)
    for seed in (1, 2):
        q, qd, qdd = random_state(beam, seed, scale=2.0)
        for args in (
            (q, qd, qdd, loads, True),  # moving, every load kind, mass matrix
            (q, qd, None, loads, False),  # rates only
            (q, None, None, loads, True),  # static, with gravity: the mass stations are needed
            (q, None, None, BeamLoads(follower_forces=loads.follower_forces), False),  # nodal loads only
            (q, qd, qdd, None, True),  # no loads
        ):
            a, b = _both(lambda x=args: beam.evaluate(*x))
            _close(a.inertial, b.inertial, 1e-13)
            _close(a.applied, b.applied, 1e-13)
            if args[4]:
                _close(a.mass, b.mass, 1e-13)
                assert np.array_equal(a.mass, a.mass.T)
            else:
                assert a.mass is None and b.mass is None
            for f in ("positions", "rotations", "velocities", "angular_velocities", "accelerations",
                      "angular_accelerations"):
                _close(getattr(a.nodes, f), getattr(b.nodes, f), 1e-13)


@compiled_only
def test_evaluation_rejects_bad_loads() -> None:
    beam = general_beam(n=4)
    q = np.zeros(beam.n_dof)
    for flag in (True, False):
        kin.USE_COMPILED = flag
        try:
            with pytest.raises(ValueError, match="follower_forces"):
                beam.evaluate(q, None, None, BeamLoads(follower_forces=np.zeros((3, 3))))
            with pytest.raises(ValueError, match="q"):
                beam.evaluate(np.zeros(3), None, None, None)
        finally:
            kin.USE_COMPILED = kin._kernels.AVAILABLE


def _run(integ: NewmarkIntegrator, state, loads, steps: int, dt: float):  # type: ignore[no-untyped-def]
    its, states = [], []
    for _ in range(steps):
        r = integ.step(state, dt, loads)
        state = r.state
        its.append(r.iterations)
        states.append(r)
    return its, states


def _compare_runs(make, steps: int, dt: float) -> None:  # type: ignore[no-untyped-def]
    (ia, ra), (ib, rb) = _both(lambda: _run(*make(), steps, dt))
    assert ia == ib  # the same Newton iterations step by step
    for x, y in zip(ra, rb, strict=True):
        assert x.converged and y.converged
        for f in ("q", "qd", "qdd"):
            _close(getattr(x.state, f), getattr(y.state, f), STEPS_RTOL)
        assert x.state.t == y.state.t
        for f in ("positions", "rotations", "velocities", "accelerations"):
            _close(getattr(x.kinematics, f), getattr(y.kinematics, f), STEPS_RTOL)


@compiled_only
@pytest.mark.parametrize("alpha", [0.0, -0.1], ids=["newmark", "hht"])
def test_meng_steps_equal_reference(alpha: float) -> None:
    """The tunnel's beam: follower aerodynamic-like loads, gravity, modal damping, a tip mass."""
    s = meng_structure()
    beam = s.beam
    part = s.structure_part(alpha)
    rng = np.random.default_rng(7)
    nn = beam.n_elements + 1
    rot = beam.kinematics(np.zeros(beam.n_dof)).rotations
    aero = AeroLoads(0.0, rng.normal(size=(nn, 3)) * 0.05, rng.normal(size=(nn, 3)) * 2e-3, rot, 0.0, 0.0, np.zeros(3))
    loads = aero.beam_loads(part.gravity)

    def make():  # type: ignore[no-untyped-def]
        integ = part.integrator
        return integ, integ.initial_state(np.zeros(beam.n_dof), None, loads), loads

    _compare_runs(make, 30, 0.002)


@compiled_only
def test_six_strain_steps_equal_reference() -> None:
    """SHARPy's wing (192 DOFs, shear flexible) swinging under gravity and a tip follower force."""
    beam = sharpy_beam(16)
    loads = BeamLoads.tip(16, force=[0.0, 0.5, 2.0], follower=True) + BeamLoads(gravity=np.array([0.0, 0.0, -9.81]))

    def make():  # type: ignore[no-untyped-def]
        integ = NewmarkIntegrator(beam)
        return integ, integ.initial_state(np.zeros(beam.n_dof)), loads

    _compare_runs(make, 20, 0.001)


@compiled_only
def test_subdivided_step_equals_reference() -> None:
    """Steps too hard for 4 iterations are subdivided the same way on both paths."""
    s = meng_structure()
    beam = s.beam
    nn = beam.n_elements + 1
    rng = np.random.default_rng(11)
    loads = BeamLoads(follower_forces=rng.normal(size=(nn, 3)) * 0.1, gravity=s.gravity_vector)

    def make():  # type: ignore[no-untyped-def]
        integ = NewmarkIntegrator(beam, s.damping, max_iterations=4, tol=1e-8)
        return integ, integ.initial_state(np.zeros(beam.n_dof)), loads

    (ia, ra), (ib, rb) = _both(lambda: _run(*make(), 6, 0.004))
    assert ia == ib and max(ia) > 4  # some step was subdivided
    for x, y in zip(ra, rb, strict=True):
        _close(x.state.q, y.state.q, STEPS_RTOL)
        _close(x.kinematics.positions, y.kinematics.positions, STEPS_RTOL)


def test_step_result_carries_converged_kinematics(backend: bool) -> None:
    """StepResult.kinematics are the nodal kinematics AT the returned state (what the node publishes)."""
    beam = general_beam(n=5)
    integ = NewmarkIntegrator(beam)
    loads = _all_loads(beam, 9)
    st = integ.initial_state(np.zeros(beam.n_dof), None, loads)
    for _ in range(3):
        r = integ.step(st, 0.005, loads)
        st = r.state
    k = beam.kinematics(st.q, st.qd, st.qdd)
    assert r.kinematics is not None
    for f in ("positions", "rotations", "velocities", "angular_velocities", "accelerations", "angular_accelerations"):
        # same state, same kernels: equal to round-off of the recursion (1e-13 relative)
        _close(getattr(r.kinematics, f), getattr(k, f), 1e-13)


def test_failed_step_has_no_kinematics(backend: bool) -> None:
    beam = general_beam(n=4)
    integ = NewmarkIntegrator(beam, max_iterations=1, max_subdivisions=0, raise_on_failure=False)
    loads = _all_loads(beam, 2).scaled(50.0)
    r = integ.step(integ.initial_state(np.zeros(beam.n_dof)), 0.05, loads)
    assert not r.converged and r.kinematics is None


@compiled_only
def test_kinetic_energy_equals_reference_and_memo_is_exact() -> None:
    beam = general_beam(n=6)
    for seed in (1, 2, 3):
        q, qd, qdd = random_state(beam, seed, scale=2.0)
        a, b = _both(lambda: beam.kinetic_energy(q, qd))
        assert abs(a - b) <= 1e-13 * abs(b)  # a sum of 20 station terms in another order
    # After a step the energy of the new state comes from the step's last evaluation: the same
    # bits as computing it afresh (velocities do not depend on the accelerations).
    integ = NewmarkIntegrator(beam)
    loads = _all_loads(beam, 4)
    r = integ.step(integ.initial_state(np.zeros(beam.n_dof), None, loads), 0.002, loads)
    memo = beam.kinetic_energy(r.state.q, r.state.qd)
    beam.evaluate(q, qd, qdd, None)  # another state
    assert beam.kinetic_energy(r.state.q, r.state.qd) == memo
