"""The time-domain coupled step as a discrete-time linear system (core/aeroelastic/step_map.py).

Three checks: the wind-off map is the Newmark rule's exact amplification of every structural mode
(a closed form); the linearized map propagates a small disturbance as the nonlinear step does (every
state the step reads is in the packed vector); and its least stable eigenvalue is the growth rate
and frequency a flutter probe of the time domain measures.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from wings import tunnel_wing

from flexwing_ros.core.aeroelastic import CoupledStepper, solve_static_aero
from flexwing_ros.core.aeroelastic.flutter import FlutterSettings, probe_from_static
from flexwing_ros.core.aeroelastic.step_map import StepMap, discrete_modes, pack, unpack


def test_wind_off_the_map_is_the_trapezoidal_amplification_of_every_structural_mode():
    """Average-acceleration Newmark on M qdd + C qd + K q = 0 is the trapezoidal rule on its first-
    order form: each continuous eigenvalue s maps to mu = (1 + s dt / 2) / (1 - s dt / 2) exactly.
    At a vanishing air density (1e-9 kg/m^3: the loads are 1e-9 of the tunnel's) about the
    undeformed wing, the beam block of J carries exactly these; the accelerations' own n roots are
    0 (they are algebraic), and the UVLM's bound and wake block adds its own, inside the circle.
    Tolerance 1e-6: J is known to ~1e-7 relative (step_map.NEWTON_TOL / RELATIVE_STEP) and the
    loads' feedback is 1e-9."""
    m = tunnel_wing(elements=4, panels=2, alpha_deg=0.0, density=1e-9, wake_chords=2.0, damping_ratio=0.02)
    dt = 0.004
    st = CoupledStepper(m, 10.0, dt)
    sm = StepMap(st, st.initial_state(np.zeros(m.beam.n_dof)))
    mu = np.linalg.eigvals(sm.jacobian())
    beam = m.beam
    n = beam.n_dof
    M, K, C = beam.mass_matrix(np.zeros(n)), beam.stiffness, m.damping
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    s = scipy.linalg.eigvals(A)
    cayley = (1 + s * dt / 2) / (1 - s * dt / 2)
    # one eigenvalue of J for each of the 2n Cayley values (a one-to-one match: the stiff modes all
    # sit near -1, and a nearest-value check would let one root of J stand for several)
    rows, cols = scipy.optimize.linear_sum_assignment(np.abs(cayley[:, None] - mu[None, :]))
    gaps = np.abs(cayley[rows] - mu[cols])
    assert rows.size == 2 * n and gaps.max() < 1e-6, gaps.max()
    # the accelerations' n roots: 0 but for J's noise (they are algebraic)
    assert np.sum(np.abs(mu) < 1e-5) >= n
    # the low modes are resolved (|mu| = exp(-zeta w dt) to O(dt^2)): the test is not about mu = -1 alone
    low = np.sort(np.abs(s.imag))[0]
    assert low * dt < 0.2


@pytest.fixture(scope="module")
def loaded_map():
    """The coarse tunnel wing at 14 m/s with gravity, about its static aeroelastic equilibrium, in
    the paper's loose coupling: the held loads then drive the whole structural step (a corrector
    pass would replace them), so every block of the state acts at full strength."""
    m = tunnel_wing(elements=4, panels=2, gravity=True, wake_chords=3.0, damping_ratio=0.01)
    r = solve_static_aero(m, 14.0, tol=1e-11)
    st = CoupledStepper(m, 14.0, 0.004, subiterations=0)
    sm = StepMap(st, st.initial_state(r.q))
    return m, r, sm, sm.jacobian()


def test_the_linearized_step_propagates_a_small_disturbance_as_the_step_does(loaded_map):
    """40 steps of the coupled stepper on its own states (CoupledState in, CoupledState out: the
    step reads what it reads, not what the packed vector holds) from the equilibrium plus a
    disturbance of 1e-5 of each block's size in every packed state (strains, rates, loads,
    circulations), against J^k dx. The difference is the quadratic part, O(1e-5) of the response,
    and the fixed point's own drift (static tolerance 1e-11); 1e-3 of the largest response leaves a
    factor 100 above that. A state the step reads but the vector lacks carries the base state's
    value through the linearization and the disturbed one through the steps: with the loads
    dropped from the vector this fails at once (the loose coupling's held loads drive the step).
    The circulations of t - dt act only through the dGamma/dt term, weakly at these reduced
    frequencies: dropping them stays under this bound, and the probe comparison below catches it
    (the growth rate moves by more than its 5 %)."""
    m, _, sm, J = loaded_map
    stepper = CoupledStepper(m, 14.0, 0.004, subiterations=0)
    stepper.structure.integrator.tol = sm.stepper.structure.integrator.tol
    rng = np.random.default_rng(0)
    dz = 1e-5 * rng.standard_normal(sm.layout.size)  # in scaled units
    ref, state = sm.base, unpack(sm.x0 + dz * sm.scales, sm.base)
    z = dz.copy()
    worst = 0.0
    biggest = 0.0
    for _ in range(40):
        ref, state = stepper.step(ref).state, stepper.step(state).state
        z = J @ z
        nonlinear = (pack(state) - pack(ref)) / sm.scales
        worst = max(worst, float(np.max(np.abs(nonlinear - z))))
        biggest = max(biggest, float(np.max(np.abs(z))))
    assert biggest > 1e-6  # the disturbance is carried, not damped out in a step
    assert worst < 1e-3 * biggest, (worst, biggest)


def test_pack_and_unpack_are_inverse(loaded_map):
    _, _, sm, _ = loaded_map
    x = sm.x0 + np.arange(sm.layout.size) * 1e-9
    assert np.array_equal(pack(unpack(x, sm.base)), x)


def test_the_least_stable_eigenvalue_is_the_growth_rate_a_flutter_probe_measures():
    """Just above the coarse wing's flutter onset (between 16 and 18 m/s at dt 4 ms), at 18 m/s, the
    time domain's probe (2 s from the equilibrium, the bending disturbance) fits the growth rate and
    frequency of its signals (0.595 1/s, 8.47 Hz); the least stable oscillatory eigenvalue of the
    step's Jacobian is that mode's exp((sigma + i w) dt) (0.589 1/s, 8.48 Hz). The probe's fit over a
    finite record, with the other modes' decaying remainder in it, is good to a few per cent of
    sigma: 5 % for the rate, 1 % for the frequency. (At 20 m/s, where two modes 0.06 Hz apart
    beat, the fit is off by a quarter: the eigenvalues are the sharper tool there.)"""
    m = tunnel_wing(elements=4, panels=2, gravity=True, wake_chords=3.0, damping_ratio=0.01)
    v, dt = 18.0, 0.004
    r = solve_static_aero(m, v, tol=1e-11)
    probe = probe_from_static(m, v, FlutterSettings(duration=2.0, dt=dt, subiterations=1), r)
    st = CoupledStepper(m, v, dt, subiterations=1)
    sm = StepMap(st, st.initial_state(r.q))
    modes = discrete_modes(sm.jacobian(), sm)
    structural = modes.participation > 1e-3 * modes.participation.max()
    i = np.flatnonzero(structural)[np.argmax(modes.growth_rate[structural])]
    assert probe.probe.growth_rate > 0.3  # flutter, clearly: the comparison is about an unstable mode
    assert modes.growth_rate[i] == pytest.approx(probe.probe.growth_rate, rel=0.05)
    assert modes.frequency_hz[i] == pytest.approx(probe.probe.frequency_hz, rel=0.01)


def test_the_state_space_sweep_finds_the_onset_of_the_linearized_step():
    """analyze flutter-linear --about each --method state-space on the small test wing (dt 4 ms,
    one corrector pass): every branch is followed across 15-21 m/s (MAC of adjacent shapes >= 0.5),
    the torsion branch goes unstable between 17 and 18 m/s and back between 20 and 21, and its
    refined onset is the one Brent's method finds on the least stable root directly
    (state_space_boundary, to 1e-5): the sweep refines to EACH_XTOL, 1e-3 of the speed."""
    from flexwing_ros.analysis.linear_flutter import EACH_XTOL, run_linear_flutter_each, state_space_boundary
    from flexwing_ros.config import load_config

    cfg = load_config(Path(__file__).resolve().parents[2] / "test" / "nodes" / "small.yaml")
    res = run_linear_flutter_each(cfg, np.arange(15.0, 21.5, 1.0), method="state-space", dt=0.004, subiterations=1)
    assert all(not br.lost_at() for br in res.branches)
    fl, rs = res.flutter, res.restabilization
    assert fl is not None and fl.kind == "torsion" and fl.bracket == (17.0, 18.0)
    assert rs is not None and rs.bracket == (20.0, 21.0)
    direct = state_space_boundary(cfg, 17.0, 18.0, 0.004, subiterations=1)
    assert fl.speed == pytest.approx(direct["speed"], abs=EACH_XTOL * 17.0)
    # the frequency moves ~0.3 Hz per m/s along the branch: 0.017 m/s apart is 0.005 Hz, 0.06 %
    assert fl.frequency_hz == pytest.approx(direct["frequency_hz"], rel=1e-3)
