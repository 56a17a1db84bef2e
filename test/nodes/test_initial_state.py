"""run.initial_state: equilibrium (the default) or undeformed (an impulsive start).

`undeformed` starts the wing undeformed and at rest with an empty wake; the flow and gravity act
from t = 0. On a rigid wing the run's lift is then the UVLM's own impulsive-start response (the
one test/validation/test_uvlm_wagner.py checks against Wagner's function); a flexible wing swings
from zero deflection to its static aeroelastic equilibrium, less the offset its fixed wake keeps
from the undeformed shape it was laid behind.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from flexwing_ros.bag import read_topic
from flexwing_ros.config import RunConfig, VizConfig, config_from_dict, load_config, to_dict
from flexwing_ros.errors import ConfigError
from flexwing_ros.tunnel_graph import run_tunnel

SPEED = 14.0  # m/s, tunnel.speed of small.yaml


def _with(cfg, **run):
    return replace(cfg, run=replace(cfg.run, **run))


def _tip_z(state) -> float:
    return float(np.asarray(state.positions).reshape(-1, 3)[-1, 2])


# ---------------------------------------------------------------------------------------------
# The config key


def test_equilibrium_is_the_default(small_cfg):
    assert RunConfig().initial_state == "equilibrium"
    assert small_cfg.run.initial_state == "equilibrium"  # small.yaml does not set it
    data = to_dict(small_cfg)
    data["run"]["initial_state"] = "undeformed"
    assert config_from_dict(data).run.initial_state == "undeformed"


def test_a_bad_initial_state_is_a_one_line_config_error(small_cfg, run_cli, tmp_path):
    data = to_dict(small_cfg)
    data["run"]["initial_state"] = "deformed"
    with pytest.raises(ConfigError) as info:
        config_from_dict(data)
    message = str(info.value)
    assert message.startswith("run.initial_state: expected one of 'equilibrium', 'undeformed'"), message
    assert "\n" not in message
    import yaml

    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    code, out, err = run_cli("config", "check", path)
    assert code == 2
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "run.initial_state" in lines[0], err


def test_the_schema_text_explains_both_values():
    from flexwing_ros.config import schema_lines

    line = next(line for line in schema_lines() if line.startswith("run.initial_state "))
    assert line.startswith("run.initial_state (default equilibrium):")
    assert "equilibrium = " in line and "undeformed = " in line and "[one of: equilibrium, undeformed]" in line


# ---------------------------------------------------------------------------------------------
# Rigid wing: the run's lift is the UVLM's own impulsive start


def _uvlm_impulsive_lift(cfg, steps: int) -> np.ndarray:
    """Lift at t = k dt, k = 1..steps, of the UVLM started from rest on the undeformed wing: the
    impulsive start of the Wagner validation (initialize(steady=False), then step on a fixed grid)."""
    from flexwing_ros.assembly import build_model, uvlm_config
    from flexwing_ros.core.aero import UnsteadyVLM
    from flexwing_ros.core.aeroelastic.coupling import WingKinematics

    model = build_model(cfg)
    part = model.aero_part(SPEED)  # for its mapping (Eq. 56) of the undeformed beam to the lattice
    grid = part.grid(WingKinematics.of_beam(model.beam, np.zeros(model.beam.n_dof)))[0]
    sol = UnsteadyVLM(uvlm_config(cfg))
    st = sol.initialize(grid, part.freestream, dt=cfg.run.dt, steady=False)
    lift = []
    for _ in range(steps):
        st, r = sol.step(st, grid)
        lift.append(r.lift)
    return np.array(lift)


def test_rigid_wing_lift_is_the_uvlm_impulsive_start(small_cfg, tmp_path):
    base = replace(small_cfg, gust=None, wing=replace(small_cfg.wing, rigid=True))  # no gust: the start alone
    run_tunnel(_with(base, initial_state="undeformed"), tmp_path / "u")
    run_tunnel(base, tmp_path / "e")
    loads = read_topic(tmp_path / "u", "/aero/loads")
    # the loads of steps 0..19 (the state of step 20 ends the run)
    assert [m.step for m in loads] == list(range(20))
    steps = len(loads) - 1
    lift = np.array([m.lift for m in loads])
    # t = 0: the lattice at rest in an empty wake carries no circulation, so no load at all
    assert lift[0] == 0.0
    assert np.all(np.asarray(loads[0].node_forces) == 0.0) and np.all(np.asarray(loads[0].node_moments) == 0.0)
    assert np.all(np.asarray(loads[0].spanwise_cl) == 0.0) and len(loads[0].spanwise_cl) == small_cfg.wing.elements
    ref = _uvlm_impulsive_lift(base, steps)
    # Step n of the run is the UVLM's step n from rest at t_n = n dt: the same kernels on the same
    # lattice (the aero node rebuilds it from the strains in /wing/state, exactly), so only
    # round-off may differ (measured: none); 1e-12 of the lift is a few thousand ulps, and any change of the start
    # (a wake not empty, a step off by one: the response moves by > 10 % per step early on) is far above.
    np.testing.assert_allclose(lift[1:], ref, rtol=1e-12, atol=0.0)
    # the response is an impulsive start's (the guard above can fail against a steady start): the
    # added-mass load of the first step, then a Wagner-like build-up from below the steady lift
    steady = np.array([m.lift for m in read_topic(tmp_path / "e", "/aero/loads")])
    assert np.ptp(steady) < 1e-9 * steady[0]  # the steady start of a rigid wing stays put
    assert lift[1] > 1.5 * steady[0]
    assert np.all(lift[2:] < steady[0])
    # Rising from step 3 on while the starting vortex is still in the wake's regular rows: ceil(4
    # chords / (U dt) = 28.6 mm) = 15 rows. Then it passes into the far row (which holds the last
    # row's circulation) and the lift jumps once: the truncated wake's own artefact, in the UVLM's
    # response as much as in the run's.
    rows = int(np.ceil(base.aero.wake_length_chords * base.wing.chord / (SPEED * base.run.dt)))
    assert rows == 15 and np.all(np.diff(lift[3:rows]) > 0.0)


# ---------------------------------------------------------------------------------------------
# Flexible wing: from zero deflection to the equilibrium


DURATION = 4.0  # s simulated (2000 steps, ~4 s of wall time); why this long: see the test


def _fixed_wake_equilibrium(cfg) -> np.ndarray:
    """q of the static aeroelastic equilibrium with the run's fixed wake: the rows laid at t = 0
    behind the undeformed trailing edge (UnsteadyVLM.initialize on the undeformed lattice), the UVLM
    stepped on each shape until its wake holds the trailing edge's circulation, the static beam
    solved under those loads and gravity; repeated until q no longer changes."""
    from flexwing_ros.assembly import build_model
    from flexwing_ros.core.aeroelastic.coupling import WingKinematics
    from flexwing_ros.core.aeroelastic.static import solve_static_aero
    from flexwing_ros.core.beam import StaticSolver

    model = build_model(cfg)
    beam = model.beam
    part = model.aero_part(SPEED)
    state, _ = part.initialize(WingKinematics.of_beam(beam, np.zeros(beam.n_dof)), cfg.run.dt, steady=False)
    q = solve_static_aero(model, SPEED).q  # start from the steady-wake equilibrium
    solver = StaticSolver(beam, tol=1e-11)
    D = beam.dof_scale
    for _ in range(60):
        kin = WingKinematics.of_beam(beam, q)
        for _ in range(150):  # 150 steps: 2.1 m of travel, five times the 4-chord wake
            state, loads = part.solve(state, kin)
        new = solver.solve(loads.beam_loads(model.gravity), steps=1, q0=q).q
        change = float(np.linalg.norm((new - q) / D) / np.linalg.norm(new / D))
        q = new
        if change < 1e-9:
            return q
    raise AssertionError("the fixed-wake equilibrium did not converge")


def test_flexible_wing_starts_undeformed_and_settles_to_the_equilibrium(small_cfg, tmp_path):
    base = replace(small_cfg, gust=None, sensors=None, sdt=None, viz=VizConfig(enabled=False))
    run_tunnel(_with(base, initial_state="undeformed", duration=DURATION), tmp_path / "u")
    run_tunnel(_with(base, duration=0.004), tmp_path / "e")
    states = read_topic(tmp_path / "u", "/wing/state")
    assert len(states) == round(DURATION / base.run.dt) + 1
    from flexwing_ros.assembly import structural_model

    beam = structural_model(base).beam
    rest = beam.kinematics(np.zeros(beam.n_dof)).positions
    s0 = states[0]
    # step 0 is the undeformed wing at rest, exactly
    assert s0.step == 0
    for field in ("strains", "strain_rates", "velocities", "angular_velocities"):
        assert np.all(np.asarray(getattr(s0, field)) == 0.0), field
    assert np.array_equal(np.asarray(s0.positions).reshape(-1, 3), rest)
    z_eq = _tip_z(read_topic(tmp_path / "e", "/wing/state")[0])  # what `equilibrium` starts from
    assert z_eq > 0.1  # 108 mm: the lift bends the wing up
    t = base.run.dt * np.arange(len(states))
    z = np.array([_tip_z(s) for s in states])
    assert z[0] == 0.0 and z[1] < 1e-3 * z_eq  # it starts from zero deflection, not from z_eq
    late = t >= DURATION - 0.4  # the last half period of the first flap mode (1.25 Hz)

    # How close the transient has come by then: the first flap mode (0.8 s period) is damped
    # mostly by the air. Quasi-steady strip theory: damping per span 0.5 rho U c CL_a = 4.4 N s/m^2
    # (CL_a = 5.1 at aspect ratio 9), over a generalized mass 0.19 kg (0.55 kg/m x 0.9 m x 0.25 for
    # the first cantilever mode, plus the 0.062 kg tip mass): zeta = 0.34 (the run shows 0.37:
    # the swing shrinks to 0.31 of itself per half period). Even at 0.7 x that estimate
    # (zeta = 0.24) the initial 108 mm decays by exp(-0.24 x 7.85 rad/s x 3.6 s) = 1.1e-3 by
    # t = 3.6 s: 0.12 mm. So the late tip must sit within 0.15 mm of where the run settles to.
    transient = 0.15e-3

    # Where it settles: the static equilibrium of the run's own model. The fixed wake's rows stay
    # where they were laid at t = 0, behind the undeformed wing, while the `equilibrium` start lays
    # them behind its deformed one: the tip's trailing vortices sit up to 108 mm (a chord) below
    # the wing, which lowers the downwash at the tip (measured on the equilibrium shape: +0.77 % of
    # lift). The equilibrium under that wake is computed here independently of the graph.
    from flexwing_ros.assembly import build_model

    q_fw = _fixed_wake_equilibrium(base)
    z_fw = float(build_model(base).beam.kinematics(q_fw).positions[-1, 2])
    assert np.abs(z[late] - z_fw).max() < transient
    # (measured: within 3 um) ... which is the equilibrium up to that offset: 1.7 mm higher (1.5 %
    # of 108 mm). The swing began 108 mm away and overshot to 144 mm; the late tip stays within the
    # offset and the transient of z_eq and keeps still: settled on it, not passing by.
    offset = z_fw - z_eq
    assert 0.0 < offset < 0.02 * z_eq
    assert np.abs(z[late] - z_eq).max() < offset + transient
    assert np.ptp(z[late]) < 2 * transient


def test_rest_loads_refuse_a_state_with_circulation(small_cfg):
    """UnsteadyVLM.rest_loads are the zero loads of a start from rest, and only of one."""
    from flexwing_ros.assembly import build_model
    from flexwing_ros.core.aeroelastic.coupling import WingKinematics

    model = build_model(small_cfg)
    part = model.aero_part(SPEED)
    kin = WingKinematics.of_beam(model.beam, np.zeros(model.beam.n_dof))
    grid = part.grid(kin)[0]
    rest, loads = part.initialize(kin, small_cfg.run.dt, steady=False)
    assert loads.lift == 0.0 and np.all(loads.forces == 0.0) and np.all(loads.result.delta_p == 0.0)
    steady, _ = part.initialize(kin, small_cfg.run.dt)
    with pytest.raises(ValueError, match="not at rest"):
        part.unsteady.rest_loads(steady, grid)
