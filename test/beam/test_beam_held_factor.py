"""The Newton iteration matrix's factor held from step to step (NewmarkIntegrator.hold_rate).

The held factor changes only the path of the modified Newton iteration, never its fixed point: the
residual is exact, so a held run and a run that builds the factor every step both stop within the
Newton tolerance of the same Newmark solution. Their states differ by what the last correction
left: the scaled residual is <= tol x the force scale, and one solve with the iteration matrix
maps it to a state change of about tol x |q| x (the matrix's condition in the scaled units, ~1e3
here). Measured on the tunnel's beam (tol 1e-8): 1.1e-8 of the largest strain over 200 steps; the
bound 1e-6 sits well above that and far below a wrong step (a missing load or mass term moves
the states by 1e-3 or more).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from flexwing_ros.core.aeroelastic.coupling import AeroLoads
from flexwing_ros.core.beam import BeamLoads, NewmarkIntegrator
from flexwing_ros.core.beam import kinematics as kin

from beam_fixtures import general_beam

ROOT = Path(__file__).resolve().parents[2]
HELD_RTOL = 1e-6  # held against rebuilt factors: both within the Newton tolerance (module docstring)


def _meng():  # type: ignore[no-untyped-def]
    from flexwing_ros.assembly.structure import structural_model
    from flexwing_ros.config import load_config

    return structural_model(load_config(ROOT / "config" / "meng2021.yaml"))


def _tunnel_run(part, beam, steps: int, dt: float = 0.002):  # type: ignore[no-untyped-def]
    """Steps of the structure node's regime: follower lift varying at 2 Hz, gravity, damping."""
    nn = beam.n_elements + 1
    rot = beam.kinematics(np.zeros(beam.n_dof)).rotations
    lift = np.zeros((nn, 3))
    lift[:, 2] = 0.5 / nn
    st = part.initial_state(np.zeros(beam.n_dof), None, AeroLoads(0.0, lift, 0 * lift, rot, 0.0, 0.0, np.zeros(3)))
    out = []
    for _ in range(steps):
        f = lift * (1.0 + 0.3 * np.sin(4 * np.pi * st.t))
        r = part.step(st, AeroLoads(st.t, f, 0 * f, rot, 0.0, 0.0, np.zeros(3)), dt)
        assert r.converged
        st = r.state
        out.append(r)
    return out


def test_held_factor_reaches_the_same_states_with_fewer_factorizations(backend: bool) -> None:
    s = _meng()
    beam = s.beam
    fresh, held = s.structure_part(), s.structure_part()
    fresh.integrator.hold_rate = 0.0
    steps = 40 if backend else 12
    a = _tunnel_run(fresh, beam, steps)
    b = _tunnel_run(held, beam, steps)
    assert fresh.integrator.factorizations >= steps  # one per step at least
    assert held.integrator.factorizations <= steps // 4  # built once, then held
    scale = max(float(np.abs(x.state.q).max()) for x in a)
    worst = max(float(np.abs(x.state.q - y.state.q).max()) for x, y in zip(a, b, strict=True))
    assert worst <= HELD_RTOL * scale
    for x, y in zip(a, b, strict=True):
        assert np.abs(x.kinematics.positions - y.kinematics.positions).max() <= HELD_RTOL * 1.0  # m, span 1 m


def test_held_factor_is_not_carried_into_another_trajectory(backend: bool) -> None:
    """A step that does not continue the last one builds its own factor: a trajectory's states do
    not depend on what the integrator stepped before (the flutter workers share integrators)."""
    beam = general_beam(n=5)
    loads = BeamLoads.tip(5, force=[0.0, 0.3, 1.0], follower=True)

    def run(integ, q0):  # type: ignore[no-untyped-def]
        st = integ.initial_state(q0, None, loads)
        out = []
        for _ in range(6):
            st = integ.step(st, 0.002, loads).state
            out.append(st.q)
        return out

    other = np.full(beam.n_dof, 0.02)
    shared = NewmarkIntegrator(beam)
    run(shared, other)
    after = run(shared, np.zeros(beam.n_dof))
    alone = run(NewmarkIntegrator(beam), np.zeros(beam.n_dof))
    for x, y in zip(after, alone, strict=True):
        assert np.array_equal(x, y)


def test_slow_contraction_rebuilds_the_factor(backend: bool) -> None:
    """With a demanding rate every held factor that contracts by less is rebuilt in the step."""
    s = _meng()
    strict, loose = s.structure_part(), s.structure_part()
    strict.integrator.hold_rate = 1e-12  # no modified-Newton iteration contracts this fast
    steps = 10
    a = _tunnel_run(strict, s.beam, steps)
    b = _tunnel_run(loose, s.beam, steps)
    multi = sum(1 for r in a[1:] if r.iterations >= 2)
    assert multi > 0
    assert strict.integrator.factorizations >= 1 + multi
    assert loose.integrator.factorizations < strict.integrator.factorizations
    for x, y in zip(a, b, strict=True):
        assert np.abs(x.state.q - y.state.q).max() <= HELD_RTOL * max(1e-12, float(np.abs(x.state.q).max()))


def test_structure_part_follower_pack_equals_reference() -> None:
    """StructurePart.step packs the follower loads with a kernel on the compiled path; it equals the
    numpy reference (AeroLoads.beam_loads) to the compiled-step tolerance (test_beam_compiled_step)."""
    if not kin._kernels.AVAILABLE:
        return
    s = _meng()
    old = kin.USE_COMPILED
    out = {}
    try:
        for flag in (True, False):
            kin.USE_COMPILED = flag
            out[flag] = _tunnel_run(s.structure_part(), s.beam, 12)
    finally:
        kin.USE_COMPILED = old
    for x, y in zip(out[True], out[False], strict=True):
        assert x.iterations == y.iterations
        for f in ("q", "qd", "qdd"):
            ref = getattr(y.state, f)
            assert np.abs(getattr(x.state, f) - ref).max() <= 1e-9 * max(1.0, float(np.abs(ref).max()))
        assert x.strains is not None and x.energies is not None
        assert np.array_equal(x.strains[0], s.beam.full_strains(x.state.q))
        assert abs(x.energies[1] - s.beam.strain_energy(x.state.q)) <= 1e-12 * abs(x.energies[1])
