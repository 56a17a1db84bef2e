"""Gust generator: A_g against a 2-D discrete-vortex simulation, servo dynamics and limits, gusts."""

from __future__ import annotations

import numpy as np
import pytest

from flexwing_ros.core.rig.gust_generator import (
    GustGenerator,
    GustSettings,
    ServoSettings,
    circulation_ratio,
    discrete_vortex_gust,
    gust_coefficient,
)


def test_circulation_ratio_limits() -> None:
    assert circulation_ratio(0.0) == 1.0
    assert abs(circulation_ratio(1e-4) - 1.0) < 1e-2  # quasi-steady limit (log k correction)
    assert abs(circulation_ratio(2.0)) < 1.0  # the wake lowers the bound circulation at high k


@pytest.mark.parametrize("freq", [1.0, 2.0, 3.0])
def test_gust_coefficient_against_discrete_vortex_simulation(freq: float) -> None:
    # One blade, 2-D (no span factor): the analytic model vs the DVM. alpha = sin(wt) =
    # Re(-i e^{iwt}), so w = Re(-i A e^{iwt}) = Im(A) cos + Re(A) sin: the fit's (sin, cos) pair.
    A = gust_coefficient(14.0, freq, finite_span=False, blades=1)
    ref = discrete_vortex_gust(14.0, freq, blades=1)
    # Two independent derivations: Theodorsen's closed form with the wake sheet integrated by
    # quadrature, and a time-stepped discrete-vortex simulation. The closed form lumps the bound
    # vorticity at the quarter chord (a dipole error ~ (c / 4L)^2 ~ 0.1 % of the bound part) and the
    # DVM has 8 panels and a one-panel time step (its panel refinement below moves it < 0.1 %):
    # 1 % of the amplitude, 0.01 rad of phase.
    assert abs(A) == pytest.approx(abs(ref), rel=1e-2)
    assert abs(np.angle(A / ref)) < 1e-2


def test_discrete_vortex_gust_converges_with_panels() -> None:
    a8 = discrete_vortex_gust(14.0, 2.0, blades=2, panels=8)
    a16 = discrete_vortex_gust(14.0, 2.0, blades=2, panels=16)
    assert abs(a16 / a8 - 1.0) < 2e-3  # a few 1e-4 between 8 and 16 panels


def _vortex_gust_stepped(speed: float, frequency_hz: float, blades: int = 2, panels: int = 8, periods: float = 6.0,
                         distance: float = 2.0, chord: float = 0.3, separation: float = 0.6, pivot: float = 0.25) -> complex:
    """discrete_vortex_gust as first written: every step moves each wake vortex and sums the
    Biot-Savart terms of the whole wake afresh (the reference of its age-table form)."""
    M, dx = panels, chord / panels
    m = max(1, int((1.0 / (300.0 * frequency_hz)) / (dx / speed)))
    dt = m * dx / speed
    y_le = -pivot * chord
    yv, yc = y_le + dx * (np.arange(M) + 0.25), y_le + dx * (np.arange(M) + 0.75)
    y_shed = y_le + chord + 0.25 * speed * dt
    zb = np.array([0.5 * separation]) if blades == 1 else np.array([0.5 * separation, -0.5 * separation])
    nb = zb.size

    def w_ind(gam, ys, zs, yp, zp):  # type: ignore[no-untyped-def]
        dy, dz = yp[:, None] - ys[None, :], zp[:, None] - zs[None, :]
        return (gam[None, :] * dy / (2.0 * np.pi * (dy * dy + dz * dz))).sum(axis=1)

    cy, cz, by, bz = np.tile(yc, nb), np.repeat(zb, M), np.tile(yv, nb), np.repeat(zb, M)
    n = nb * (M + 1)
    A, eye = np.zeros((n, n)), np.eye(n)
    sy, sz = np.concatenate([by, np.full(nb, y_shed)]), np.concatenate([bz, zb])
    for j in range(n):
        A[: nb * M, j] = w_ind(eye[j], sy, sz, cy, cz)
    for b in range(nb):
        A[nb * M + b, b * M : (b + 1) * M] = 1.0
        A[nb * M + b, nb * M + b] = 1.0
    Ainv, w = np.linalg.inv(A), 2.0 * np.pi * frequency_hz
    steps = int(np.ceil(periods / frequency_hz / dt))
    wake_y, wake_z, wake_g = np.zeros(steps * nb), np.tile(zb, steps), np.zeros(steps * nb)
    prev_total, ts, ws = np.zeros(nb), np.empty(steps), np.empty(steps)
    p_y, p_z = np.array([distance]), np.array([0.0])
    for k in range(1, steps + 1):
        t, nw = k * dt, (k - 1) * nb
        wake_y[:nw] += speed * dt
        rhs = np.empty(n)
        rhs[: nb * M] = -speed * np.sin(w * t) - w * np.cos(w * t) * cy - w_ind(wake_g[:nw], wake_y[:nw], wake_z[:nw], cy, cz)
        rhs[nb * M :] = prev_total
        sol = Ainv @ rhs
        prev_total = sol[: nb * M].reshape(nb, M).sum(axis=1)
        wake_y[nw : nw + nb] = y_shed
        wake_g[nw : nw + nb] = sol[nb * M :]
        ts[k - 1] = t
        ws[k - 1] = (w_ind(sol[: nb * M], by, bz, p_y, p_z) + w_ind(wake_g[: nw + nb], wake_y[: nw + nb], wake_z[: nw + nb], p_y, p_z))[0]
    keep = ts > ts[-1] - 2.0 / frequency_hz
    X = np.column_stack([np.sin(w * ts[keep]), np.cos(w * ts[keep]), np.ones(int(keep.sum()))])
    cs, *_ = np.linalg.lstsq(X, ws[keep], rcond=None)
    return complex(cs[0], cs[1])


@pytest.mark.parametrize("args", [(14.0, 2.0), (14.0, 0.5), (10.0, 5.0, 1), (14.0, 2.0, 2, 16), (20.0, 0.2)])
def test_discrete_vortex_gust_equals_the_stepped_wake_simulation(args: tuple) -> None:
    # The same simulation: only the wake's positions (y_shed + age U dt, not the sum of age steps
    # U dt) and the order of its Biot-Savart sums differ, round-off of ~2000 terms (1e-15 seen).
    got, ref = discrete_vortex_gust(*args), _vortex_gust_stepped(*args)
    assert abs(got - ref) <= 1e-12 * abs(ref)


def test_two_blade_interference_lowers_the_gust_5_to_20_percent_consistency_of_vortex_and_closed_form() -> None:
    # The closed form neglects the blades' mutual interference; the DVM of both blades measures
    # it: each blade sits in the other's downwash, lowering both circulations. Quasi-steadily the
    # other blade's bound vortex (0.6 m across, 0.15 m ahead of the 3/4-chord point) induces
    # w = 0.0624 Gamma there, so Gamma falls by 1/(1 + 0.0624 pi c) = 5.6 %; the other blade's
    # shed wake, passing 0.6 m away, adds a comparable share in unsteady flow. A band of 5-20 %
    # (ratio 0.8-0.95) catches a sign or factor error in the coupling; the DVM gives 12 %.
    single = discrete_vortex_gust(14.0, 2.0, blades=1)
    both = discrete_vortex_gust(14.0, 2.0, blades=2)
    ratio = abs(both / (2 * single))
    assert 0.8 < ratio < 0.95
    # The two gust models of the generator against each other (both ours, so a consistency check):
    # the closed form of two blades is twice one blade's DVM (no interference; the same 1 % as the
    # one-blade comparison above), and the `vortex` model carries the interference it lacks.
    closed = gust_coefficient(14.0, 2.0, finite_span=False, blades=2, model="theodorsen")
    assert abs(closed) == pytest.approx(2 * abs(single), rel=1e-2)
    vortex = gust_coefficient(14.0, 2.0, finite_span=False, model="vortex")
    assert 0.8 < abs(vortex / closed) < 0.95
    # Its finite-span factor is the lifting-line AR / (AR + 2), AR = 2.0 m / 0.3 m (rounding only).
    aspect = 2.0 / 0.3
    assert gust_coefficient(14.0, 2.0, model="vortex") / vortex == pytest.approx(aspect / (aspect + 2.0), rel=1e-12)


def test_servo_small_signal_matches_second_order_response() -> None:
    sv = ServoSettings(bandwidth_hz=8.0, damping_ratio=0.5, rate_limit_deg_s=1e6, travel_deg=7.0)
    f = 4.0
    gen = GustGenerator(GustSettings(frequency_hz=f, blade_amplitude_deg=1.0, servo=sv, model="theodorsen"), 14.0)
    state = gen.initial_state()
    dt = 1e-3
    ts, angs = [], []
    for k in range(1, 4001):
        state, smp = gen.step(state, k * dt, dt)
        ts.append(smp.t)
        angs.append(smp.blade_angle)
        assert not smp.rate_limited and not smp.position_limited
    ts, angs = np.array(ts), np.array(angs)
    keep = ts > 2.0  # transients (time constant 1/(zeta wn) = 40 ms) long gone
    w = 2 * np.pi * f
    X = np.column_stack([np.sin(w * ts[keep]), np.cos(w * ts[keep])])
    cs, *_ = np.linalg.lstsq(X, angs[keep], rcond=None)
    got = complex(cs[0], cs[1]) / np.radians(1.0)  # response to sin: gain * (cos phi, sin phi)
    wn = 2 * np.pi * 8.0
    H = wn**2 / (wn**2 - w**2 + 2j * 0.5 * wn * w)
    # The command is held at each sub-step's midpoint (100 per servo period): error < 1e-3.
    assert abs(got - H) < 2e-3


def test_rate_and_travel_limits_and_backlash() -> None:
    sv = ServoSettings(bandwidth_hz=30.0, damping_ratio=0.7, rate_limit_deg_s=60.0, travel_deg=7.0)
    gen = GustGenerator(GustSettings(frequency_hz=3.0, blade_amplitude_deg=10.0, servo=sv, model="theodorsen"), 14.0)
    state = gen.initial_state()
    rates, angles, lim_r, lim_p = [], [], False, False
    for k in range(1, 2001):
        state, smp = gen.step(state, k * 1e-3)
        rates.append(state.servo_rate)
        angles.append(smp.blade_angle)
        lim_r |= smp.rate_limited
        lim_p |= smp.position_limited and k > 1000  # the start transient may hit the stop
    assert lim_r
    assert np.max(np.abs(rates)) <= np.radians(60.0) * (1 + 1e-12)
    assert np.max(np.abs(angles)) <= np.radians(7.0) * (1 + 1e-12)
    # 60 deg/s cannot follow 10 deg at 3 Hz: the blade makes a triangle of half-height at most
    # 60 / (4 * 3) = 5 deg (possibly off-centre), so the travel stop is never reached.
    late = np.array(angles[1000:])
    assert 0.5 * (late.max() - late.min()) <= np.radians(5.0) * (1 + 1e-9) and not lim_p
    # Backlash: a slow sine through a linkage with 1 deg of play loses 0.5 deg of amplitude.
    sv2 = ServoSettings(bandwidth_hz=30.0, damping_ratio=0.7, rate_limit_deg_s=1e4, backlash_deg=1.0)
    gen2 = GustGenerator(GustSettings(frequency_hz=0.5, blade_amplitude_deg=4.0, servo=sv2, model="theodorsen"), 14.0)
    st2 = gen2.initial_state()
    ang = []
    for k in range(1, 4001):
        st2, smp = gen2.step(st2, k * 1e-3)
        ang.append(smp.blade_angle)
    # servo lag at 0.5 Hz: |H| differs from 1 by < 1e-3; play removes half of 1 deg.
    assert np.max(np.abs(ang[2000:])) == pytest.approx(np.radians(3.5), abs=np.radians(0.01))


def test_gust_at_the_wing_is_the_delayed_scaled_blade_motion_consistency_with_the_vortex_simulation() -> None:
    sv = ServoSettings(bandwidth_hz=40.0, damping_ratio=0.7, rate_limit_deg_s=1e4)
    st = GustSettings(frequency_hz=2.0, blade_amplitude_deg=5.0, servo=sv)
    assert st.model == "vortex" and st.finite_span
    gen = GustGenerator(st, 14.0)
    gain, tau = gen.transfer()
    # The expected transfer, built here rather than taken from the generator: the 2-D
    # discrete-vortex simulation of the settings' two blades (another code path of ours, hence
    # 'consistency') times the lifting-line factor AR / (AR + 2) of their aspect ratio.
    aspect = st.blade_span / st.blade_chord
    A = aspect / (aspect + 2.0) * discrete_vortex_gust(
        14.0, 2.0, blades=2, distance=st.distance, chord=st.blade_chord, separation=st.blade_spacing, pivot=st.blade_pivot)
    assert gain == pytest.approx(abs(A))
    # the smallest causal delay of the gust behind the blade: its phase lag, within one period
    assert tau == pytest.approx(np.mod(-np.angle(A) / (2 * np.pi * 2.0), 0.5))
    assert 0.0 <= tau < 0.5
    state = gen.initial_state()
    ts, ws = [], []
    for k in range(1, 3001):
        state, smp = gen.step(state, k * 1e-3)
        ts.append(smp.t)
        ws.append(smp.w_ref)
    ts, ws = np.array(ts), np.array(ws)
    keep = ts > 1.5
    w = 2 * np.pi * 2.0
    X = np.column_stack([np.sin(w * ts[keep]), np.cos(w * ts[keep])])
    cs, *_ = np.linalg.lstsq(X, ws[keep], rcond=None)
    wn = 2 * np.pi * 40.0
    H = wn**2 / (wn**2 - w**2 + 2j * 0.7 * wn * w)
    expected = abs(A) * np.radians(5.0) * H * np.exp(1j * np.angle(A))  # servo, then the aerodynamics
    assert abs(complex(cs[0], cs[1]) - expected) < 1e-2 * abs(expected)  # history interpolation at 1 ms
    # The frozen field: a point 0.1 m downstream of the leading edge sees w_ref 0.1/U earlier.
    y = np.array([st.reference_y, st.reference_y + 0.1])
    prof = gen.field_at(state, y)
    assert prof[0] == pytest.approx(ws[-1], rel=1e-12)
    assert prof[1] == pytest.approx(np.interp(ts[-1] - 0.1 / 14.0, ts, ws), abs=2e-3 * np.max(np.abs(ws)))  # two linear interpolations of one signal
    # A calibrated coefficient overrides the model (m/s per rad), delayed by pure convection.
    gen_c = GustGenerator(GustSettings(coefficient=5.0, servo=sv), 14.0)
    assert gen_c.transfer() == pytest.approx((5.0, 2.0 / 14.0))


def test_external_command_drives_the_servo_to_a_step() -> None:
    sv = ServoSettings(bandwidth_hz=10.0, damping_ratio=0.7, rate_limit_deg_s=1e4)
    gen = GustGenerator(GustSettings(servo=sv), 14.0)
    state = gen.initial_state()
    for k in range(1, 1001):
        state, smp = gen.step(state, k * 1e-3, command=np.radians(3.0))
    # A step settles to the command (type-1 loop: no steady error) within 1 s >> 1/(zeta wn).
    assert smp.blade_angle == pytest.approx(np.radians(3.0), rel=1e-6)
    assert smp.commanded_angle == pytest.approx(np.radians(3.0))
    state, smp = gen.step(state, 1.001, command=np.radians(20.0))
    for k in range(2, 1001):
        state, smp = gen.step(state, 1.0 + k * 1e-3, command=np.radians(20.0))
    assert smp.blade_angle == pytest.approx(np.radians(7.0)) and smp.position_limited  # travel stop


def test_one_minus_cosine_and_sampled_gusts() -> None:
    # length 5.6 m at 14 m/s: 0.4 s long.
    gen = GustGenerator(GustSettings(kind="one_minus_cosine", amplitude=2.0, length=5.6, start_time=0.1), 14.0)
    state = gen.initial_state()
    vals = {}
    for k in range(1, 701):
        state, smp = gen.step(state, k * 1e-3)
        vals[k] = smp.w_ref
    assert vals[50] == 0.0 and vals[600] == 0.0
    assert vals[300] == pytest.approx(2.0)  # peak at the middle
    assert vals[200] == pytest.approx(1.0)  # a quarter in: (1 - cos(pi/2)) / 2 * 2
    gs = GustGenerator(GustSettings(kind="sampled", samples=((0.0, 0.0), (1.0, 3.0))), 14.0)
    s2, smp = gs.step(gs.initial_state(), 0.5)
    assert smp.w_ref == pytest.approx(1.5)
    with pytest.raises(ValueError, match="samples"):
        GustGenerator(GustSettings(kind="sampled", samples=((0.0, 1.0),)), 14.0)
    with pytest.raises(ValueError, match="kind"):
        GustGenerator(GustSettings(kind="storm"), 14.0)
