"""Limit-cycle classification against the Hopf normal form, and the ``analyze lco`` command.

The normal form r' = mu r + a r^3 - b r^5, theta' = 2 pi f is integrated directly and its signal
x = r cos(theta) fed to the classification. Its answers are known: for a < 0 (b = 0) the cycle is
born at mu = 0 with r = sqrt(-mu / a) (supercritical); for a > 0, b > 0 a stable cycle
r^2 = (a + sqrt(a^2 + 4 b mu)) / (2 b) exists from the fold mu_f = -a^2 / (4 b) up, beside the
stable rest state for mu_f < mu < 0 (subcritical, with hysteresis between mu_f and 0).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flexwing_ros.core.aeroelastic.lco import (
    BranchPoint, classify_bifurcation, classify_envelope, validity, window_amplitudes,
)

F_HZ = 4.7    # not a divisor of the 500 Hz sampling: the sampled peaks miss the true ones
DT = 0.002
DURATION = 40.0  # the slowest approach to a cycle here is at rate 2 mu = 0.4 1/s: e^-11 by the end
SPEEDS = [8.0, 9.0, 10.0, 11.0, 12.0]
SMALL, LARGE = 0.05, 0.8
#: the sampled peak of r cos(2 pi f t) is within half a sample of the true one: relative error at
#: most 1 - cos(pi f dt) = 4.4e-4; the approach to the cycle leaves < 1e-4 (e^-11 of the initial
#: distance, as above); 1e-3 holds both with margin and is far below the 10 % that would let a
#: wrong branch (the nearest other answer differs by > 20 %) pass.
AMP_RTOL = 1e-3
#: amplitudes at or below this are nothing: the integrator's atol (1e-14) keeps a decayed r at
#: ~1e-13 noise, whose envelope neither grows nor falls; every cycle here is above 0.4
FLOOR = 1e-9


def mu_of(v: float) -> float:
    return 0.4 * (v - 10.5)  # the onset at 10.5, between the sweep's speeds 10 and 11


def integrate(mu: float, a: float, b: float, r0: float) -> tuple[np.ndarray, np.ndarray, float]:
    t = np.arange(0.0, DURATION + 0.5 * DT, DT)
    sol = solve_ivp(lambda _t, r: mu * r + a * r**3 - b * r**5, (0.0, DURATION), [r0], t_eval=t,
                    rtol=1e-10, atol=1e-14, method="DOP853")
    r = sol.y[0]
    return t, r * np.cos(2 * np.pi * F_HZ * t), float(r[-1])


def sweep(a: float, b: float, amplitudes=(SMALL, LARGE), down: bool = True) -> list[BranchPoint]:
    """Up from each r0 at each speed; down, each chain continued from its previous speed's end."""
    pts, end = [], {}
    for v in SPEEDS:
        for r0 in amplitudes:
            t, x, rend = integrate(mu_of(v), a, b, r0)
            env = classify_envelope(t, x, floor=FLOOR)
            pts.append(BranchPoint("up", v, r0, env.state, env.amplitude))
            end[r0] = rend
    if down:
        for v in reversed(SPEEDS[:-1]):
            for r0 in amplitudes:
                t, x, rend = integrate(mu_of(v), a, b, end[r0])
                env = classify_envelope(t, x, floor=FLOOR)
                pts.append(BranchPoint("down", v, r0, env.state, env.amplitude))
                end[r0] = rend
    return pts


def test_supercritical_normal_form_amplitudes_and_kind():
    a = -1.0
    pts = sweep(a, 0.0)
    for p in pts:
        mu = mu_of(p.speed)
        if mu < 0:
            assert p.state == "decay", p
        else:
            assert p.state == "lco", p
            # the same cycle from both disturbances and both directions: r = sqrt(-mu / a)
            assert p.amplitude == pytest.approx(math.sqrt(-mu / a), rel=AMP_RTOL), p
    bif = classify_bifurcation(pts)
    assert bif.kind == "supercritical", bif.reason
    assert bif.onset_speed == 11.0 and bif.last_decay_speed == 10.0
    # A^2 = 0.4 (V - 10.5) exactly: the line through 11 and 12 reaches zero at the onset 10.5; the
    # amplitudes carry < 1e-3 relative error (AMP_RTOL), i.e. < 2e-3 on A^2, which moves the zero by
    # < 2e-3 x A^2 / slope = 2e-3 x 0.2 / 0.4 = 1e-3 (m/s), so 0.01 holds it with margin
    assert bif.zero_amplitude_speed == pytest.approx(10.5, abs=0.01)
    assert bif.hysteresis["present"] is False


def test_subcritical_normal_form_fold_and_hysteresis():
    a, b = 1.0, 1.0  # fold at mu = -1/4 (speed 9.875); the rest state loses stability at mu = 0 (10.5)
    pts = sweep(a, b)
    stable = {v: math.sqrt((a + math.sqrt(a * a + 4 * b * mu_of(v))) / (2 * b)) for v in SPEEDS
              if a * a + 4 * b * mu_of(v) >= 0}
    at = {(p.direction, p.speed, p.amplitude_in): p for p in pts}
    # at 10 (mu = -0.2, between the fold and 0) the small disturbance decays, the large one (above the
    # unstable cycle r = 0.526) reaches the stable cycle, and so does the down sweep from the cycle at 11
    assert at[("up", 10.0, SMALL)].state == "decay"
    for key in (("up", 10.0, LARGE), ("down", 10.0, SMALL), ("down", 10.0, LARGE)):
        assert at[key].state == "lco", at[key]
        assert at[key].amplitude == pytest.approx(stable[10.0], rel=AMP_RTOL)
    for v in (11.0, 12.0):
        for r0 in (SMALL, LARGE):
            assert at[("up", v, r0)].amplitude == pytest.approx(stable[v], rel=AMP_RTOL)
    # below the fold (9 and 8) nothing survives, up or down
    assert all(p.state == "decay" for p in pts if p.speed < 9.875)
    bif = classify_bifurcation(pts)
    assert bif.kind == "subcritical", bif.reason
    assert bif.onset_speed == 11.0
    h = bif.hysteresis
    assert h["present"] is True and h["up_down_differ_speeds"] == [10.0] and h["coexisting_speeds"] == [10.0]
    assert h["down_lowest_sustained_speed"] == 10.0


def test_subcritical_jump_is_seen_from_small_disturbances_alone():
    """Without a large disturbance or a down sweep, the finite amplitude at the onset tells: A^2 is
    (1 + sqrt(1 + 4 mu)) / 2, 1.17 at 11 and 1.42 at 12, whose line reaches zero near 6.3, far
    below the last decaying speed 10 (a supercritical branch would reach it between 9 and 11)."""
    pts = sweep(1.0, 1.0, amplitudes=(SMALL,), down=False)
    bif = classify_bifurcation(pts)
    assert bif.kind == "subcritical", bif.reason
    assert bif.zero_amplitude_speed < 9.0


def test_no_cycle_anywhere_is_none_and_growth_without_saturation_is_unknown():
    decays = [BranchPoint("up", v, SMALL, "decay", 0.0) for v in SPEEDS]
    assert classify_bifurcation(decays).kind == "none"
    growing = decays[:3] + [BranchPoint("up", v, SMALL, "growing", 1.0) for v in SPEEDS[3:]]
    bif = classify_bifurcation(growing)
    assert bif.kind == "unknown" and bif.onset_speed == 11.0


def test_envelope_states_and_rates_of_exponentials():
    t = np.arange(0.0, 6.0 + DT / 2, DT)
    for sigma, state in ((0.5, "growing"), (-0.5, "decay"), (0.0, "lco")):
        x = 0.01 * np.exp(sigma * t) * np.cos(2 * np.pi * F_HZ * t) + 0.3  # a static offset does not count
        env = classify_envelope(t, x)
        assert env.state == state
        # the window's peak may fall anywhere in its last period: the log-amplitude of each window is
        # off by at most |sigma| / f = 0.106, and by the sampled peak's 4.4e-4 (AMP_RTOL's note), so the
        # slope over the fitted 2 s by at most 0.106 + 4.4e-4 1/s
        assert env.growth_rate == pytest.approx(sigma, abs=abs(sigma) / F_HZ + 5e-4)
        assert len(env.window_amplitudes) == 6


def test_bursting_envelope_is_irregular_not_a_decay():
    """An envelope that swells and collapses (0.005 to 0.195 at 0.15 Hz, crest at 5 s) is neither a
    cycle nor a decay, though its last three windows (5-8 s) all fall: the burst test sees the rise
    into the crest before them (window 3-4 s to 4-5 s: 0.156 to 0.195, +25 %, beyond the 20 % jump)."""
    t = np.arange(0.0, 8.0 + DT / 2, DT)
    env_true = 0.1 + 0.095 * np.sin(2 * np.pi * 0.15 * t - np.pi)
    env = classify_envelope(t, env_true * np.cos(2 * np.pi * F_HZ * t))
    a = np.asarray(env.window_amplitudes)
    assert np.all(np.diff(a[-3:]) < 0)  # the last three windows fall: a 3-window fit would say "decay"
    assert env.growth_rate < -0.1
    assert env.state == "irregular"
    # the reported amplitude is the envelope's bound over the last five windows (3-8 s): the true
    # envelope's crest, 0.195; the sampled peak is within 4.4e-4 of it (AMP_RTOL's note) and the
    # envelope moves < 1e-3 of itself within a period of the crest
    assert env.amplitude == pytest.approx(env_true[t >= 3.0].max(), rel=2e-3)


def test_window_amplitudes_count_back_from_the_end():
    t = np.arange(0.0, 2.5 + DT / 2, DT)
    x = np.where(t > 1.5, 2.0, 0.0) * np.cos(2 * np.pi * F_HZ * t)
    a = window_amplitudes(t, x, 1.0)
    assert a.size == 2 and a[-1] == pytest.approx(2.0, rel=1e-3) and a[0] < 2.0


def test_validity_flags_the_angle_of_attack_and_the_wake_excursion():
    t = np.arange(0.0, 2.0, DT)
    w = 2 * np.pi * F_HZ
    speed, dt = 20.0, DT  # wake rows of 40 mm
    twist = math.radians(4.0) * np.sin(w * t)
    uz = np.zeros_like(t)
    calm = validity(t, uz, twist, np.full_like(t, 0.01), root_alpha=math.radians(3.0), speed=speed, dt=dt, window=1.0)
    assert calm.valid and calm.alpha_max_deg == pytest.approx(7.0, abs=0.01)  # 3 + 4 deg, sampled peak
    # heave 0.05 m at 4.7 Hz: the plunge adds atan(w h / V) = 4.2 deg of incidence; with 7 deg of
    # pitch in phase quadrature the peak is sqrt(7^2 + 4.2^2)-ish above 3: beyond 10 deg
    uz = 0.05 * np.cos(w * t)
    wild = validity(t, uz, twist, np.full_like(t, 0.05), root_alpha=math.radians(3.0), speed=speed, dt=dt, window=1.0)
    assert not wild.valid and len(wild.reasons) == 2
    assert wild.alpha_geometric_max_deg == pytest.approx(7.0, abs=0.01) and wild.alpha_max_deg > 10.0
    assert wild.wake_row_length == pytest.approx(0.04)
    assert calm.lost_at is None and calm.lost_at_tip_uz_amplitude is None
    # every sample's trailing edge is 0.05 m off (> 0.04 m): beyond from the first sample, no size to read
    assert wild.lost_at == 0.0 and wild.lost_at_tip_uz_amplitude is None and "fixed wake" in wild.lost_by
    # an oscillation that grows through the limit: twist A(t) sin(w t), A = 1 + 4.5 t deg, with 3 deg
    # of root angle passes 10 deg just before its crest at t = 7.25 / f (A there 7.9 deg); the window
    # ending then reaches from +7 deg (the crossing) down to the trough at 6.75 / f, -A(6.75 / f)
    amp_deg = 1.0 + 4.5 * t
    growth = np.radians(amp_deg) * np.sin(w * t)
    grown = validity(t, np.zeros_like(t), growth, np.zeros_like(t), root_alpha=math.radians(3.0), speed=speed,
                     dt=dt, window=1.0)
    crossing = np.flatnonzero(3.0 + np.degrees(growth) > 10.0)[0]
    assert grown.lost_at == pytest.approx(t[crossing]) and 7.0 / F_HZ < grown.lost_at < 7.25 / F_HZ
    expected = 0.5 * (7.0 + (1.0 + 4.5 * 6.75 / F_HZ))
    # the first sample past 10 deg overshoots 7 deg by at most one step's rise there: at the crossing
    # sin = 7 / 7.9, so the twist rises at about A w cos = 7.9 x 2 pi f x 0.46 = 108 deg/s, 0.22 deg a
    # step, half of it in the half-span; the sampled trough misses by 4.4e-4 of 7.5 deg
    rise = 7.9 * w * math.sqrt(1 - (7.0 / 7.9) ** 2) * dt
    assert math.degrees(grown.lost_at_twist_amplitude) == pytest.approx(expected + rise / 4, abs=rise / 4 + 0.01)
    assert grown.lost_by == "attached flow"
    assert grown.limits["attached_flow"][0] == grown.lost_at and grown.limits["fixed_wake"] == (None, None, None)


def test_lco_command_on_the_small_wing(run_cli, tmp_path):
    """Well below the small wing's flutter (about 18 m/s, as the tunnel wing it coarsens), at 10 m/s
    both disturbances decay, and they are small: the decaying response is linear in the disturbance,
    so the tenfold disturbance gives the tenfold amplitude; the decay rate does not depend on it."""
    out = tmp_path / "lco.json"
    code, stdout, err = run_cli("analyze", "lco", "test/nodes/small.yaml", "--speeds", "10", "10", "--step", "1",
                                "--amplitudes", "0.02", "0.2", "--duration", "3", "--convergence-speed", "10",
                                "--json", out, "--plots", tmp_path)
    assert code == 0, err
    doc = json.loads(out.read_text())
    assert [b["direction"] for b in doc["branches"]] == ["up", "up"]  # one speed: no down sweep
    small, large = doc["branches"]
    assert small["state"] == large["state"] == "decay"
    assert doc["bifurcation"] == "none" and doc["hysteresis"]["present"] is False
    # linear to O(disturbance^2): the 0.2 case's tip moves ~1e-4 m on a 0.9 m wing, its quadratic
    # part ~1e-4 of its linear one; 1 % leaves room for the sampled peaks of the two windows
    assert large["tip_uz_amplitude"] / small["tip_uz_amplitude"] == pytest.approx(10.0, rel=0.01)
    assert large["growth_rate"] == pytest.approx(small["growth_rate"], rel=0.01)
    assert small["growth_rate"] < -0.1  # well damped (the rate tolerance: below it, not "lco")
    assert small["valid"] and large["valid"] and small["invalid_reason"] is None
    assert small["wake_row_length"] == pytest.approx(10.0 * 0.002)
    conv = doc["dt_convergence"]
    assert conv["status"] == "not-a-cycle" and [r["dt"] for r in conv["runs"]] == [0.002, 0.001]
    assert (tmp_path / "lco_amplitude.png").exists() and (tmp_path / "lco_transients.png").exists()
    assert "bifurcation: none" in stdout


def test_lco_command_rejects_a_convergence_speed_off_the_sweep(run_cli):
    code, _, err = run_cli("analyze", "lco", "test/nodes/small.yaml", "--speeds", "10", "12", "--step", "1",
                           "--convergence-speed", "10.5", "--duration", "3")
    assert code == 2 and "convergence-speed" in err


def test_a_chain_continued_from_the_equilibrium_stays_there():
    """continued_state lays the wake at the speed's static equilibrium and the bound circulation on
    the wing where it is: started at that equilibrium at rest it is the fixed point of the coupled
    step that initial_state gives (test_coupled.py), so nothing moves."""
    from wings import tunnel_wing

    from flexwing_ros.core.aeroelastic import CoupledStepper, run_transient, solve_static_aero
    from flexwing_ros.core.aeroelastic import WingKinematics as WingKin
    from flexwing_ros.core.aeroelastic.lco import continued_state

    m = tunnel_wing(gravity=True)
    r = solve_static_aero(m, 14.0, tol=1e-11)
    st = CoupledStepper(m, 14.0, 0.004)
    s0 = continued_state(st, r, r.q, np.zeros_like(r.q))
    ref = st.initial_state(r.q)
    assert np.array_equal(s0.aero.wake_grid, ref.aero.wake_grid)
    _, h = run_transient(st, s0, 0.1)
    drift = np.abs(h.tip_displacement - h.tip_displacement[0]).max()
    # as for initial_state: the drift is set by the static tolerance and the Newton tolerance (1e-10),
    # far below the 0.1 m deflection
    assert drift < 1e-8 and r.tip_displacement[2] > 0.05
    assert abs(h.lift[-1] - h.lift[0]) < 1e-7 * abs(h.lift[0])
    # continued from the 13 m/s equilibrium, the wake is still the 14 m/s equilibrium's, not laid
    # behind the wing where it starts (the 13 m/s shape, 17 mm lower at the tip)
    r13 = solve_static_aero(m, 13.0, tol=1e-11)
    s13 = continued_state(st, r, r13.q, np.zeros_like(r.q))
    assert np.array_equal(s13.aero.wake_grid, ref.aero.wake_grid)
    off = np.abs(st.initial_state(r13.q).aero.wake_grid - ref.aero.wake_grid).max()
    assert off > 1e-3 and np.allclose(s13.kinematics.positions, WingKin.of_beam(m.beam, r13.q).positions)


def _fake_lco_run(dt: float, state: str, amplitude: float, twist_deg: float, lost_uz: float | None):
    from types import SimpleNamespace

    limit = (None, None, None) if lost_uz is None else (1.0, lost_uz, math.radians(3.0))
    validity = SimpleNamespace(lost_at=limit[0], lost_at_tip_uz_amplitude=lost_uz, lost_at_twist_amplitude=limit[2],
                               limits={"attached_flow": limit, "fixed_wake": (None, None, None)})
    heave = SimpleNamespace(state=state, amplitude=amplitude, growth_rate=0.0)
    return SimpleNamespace(dt=dt, speed=20.0, amplitude_in=0.02, heave=heave, twist_amplitude=math.radians(twist_deg),
                           validity=validity, history=SimpleNamespace(wall_time=1.0))


def test_the_dt_convergence_record_extrapolates_the_three_finest_steps():
    """Amplitudes A(dt) = A0 + a dt, the coupled scheme's first order, at dt 4, 2, 1 ms: the three
    finest observe order 1 (exactly: the data is linear in dt) and extrapolate to A0; two
    steps keep the old first-order estimate 2 A(dt/2) - A(dt), which is exact here too."""
    from flexwing_ros.analysis.aeroelastic import dt_convergence_record

    dts = [0.004, 0.002, 0.001, 0.0005]
    runs = [_fake_lco_run(h, "lco", 0.05 + 10.0 * h, 12.0 + 500.0 * h, 0.015 - 1.0 * h) for h in dts]
    rec = dt_convergence_record(runs)
    assert rec["status"] == "compared" and rec["dt_sequence"] == dts
    for key, exact in (("tip_uz_amplitude", 0.05), ("twist_amplitude_deg", 12.0),
                       ("attached_flow_lost_tip_uz_amplitude", 0.015)):
        assert rec[f"{key}_status"] == "converged" and rec[f"{key}_order"] == pytest.approx(1.0, abs=1e-9)
        assert rec[f"extrapolated_{key}"] == pytest.approx(exact, rel=1e-9)  # exact but for round-off
    # every number the record holds has a unit in the JSON's units map
    from flexwing_ros.commands.units import KEY_UNITS, numeric_keys

    assert not numeric_keys(rec, set()) - set(KEY_UNITS)
    # the change between the two finest steps: 10 x 0.5e-3 of 0.06 = 8.3 %
    assert rec["relative_change_tip_uz"] == pytest.approx(0.005 / 0.06)
    two = dt_convergence_record(runs[:2])
    assert "tip_uz_amplitude_order" not in two and two["extrapolated_tip_uz_amplitude"] == pytest.approx(0.05)


def test_the_dt_convergence_record_extrapolates_only_the_loss_of_validity_when_the_end_is_no_cycle():
    """A run still growing at the end has no cycle amplitude: the end amplitudes are not
    extrapolated; the size at which attached flow was left, read in the growth, is. A doubling
    sequence of differences (diverging) is refused, not extrapolated."""
    from flexwing_ros.analysis.aeroelastic import dt_convergence_record

    runs = [_fake_lco_run(0.002, "lco", 0.055, 16.7, 0.0150), _fake_lco_run(0.001, "growing", 0.084, 23.3, 0.0137),
            _fake_lco_run(0.0005, "growing", 0.09, 24.0, 0.01305)]
    rec = dt_convergence_record(runs)
    assert rec["status"] == "state-changed" and "dt 2 ms 'lco'" in rec["reason"]
    assert rec["extrapolated_tip_uz_amplitude"] is None and rec["tip_uz_amplitude_status"] == "not-a-cycle"
    assert rec["attached_flow_lost_tip_uz_amplitude_status"] == "converged"
    assert rec["extrapolated_attached_flow_lost_tip_uz_amplitude"] == pytest.approx(0.01305 - 0.00065)
    runs[2] = _fake_lco_run(0.0005, "growing", 0.09, 24.0, 0.0111)  # differences -1.3e-3, -2.6e-3
    assert dt_convergence_record(runs)["attached_flow_lost_tip_uz_amplitude_status"] == "not-converging"

