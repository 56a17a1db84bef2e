"""Gust generator: two oscillating NACA0015 blades, their servo and linkage, and the gust they make.

Paper section 3.4: two identical blades (chord 300 mm, span 2000 mm, 600 mm apart, NACA0015,
travel +-7 deg) driven by a servo through a planar linkage, 2000 mm upstream of the wing; the gust
is written ``w_g = A_g(V, f) a_m sin(2 pi f t)`` with a coefficient the paper does not give.

Here ``A_g`` is derived (docs/rig.md has the derivation) from 2-D unsteady thin-aerofoil theory in
the plane normal to the blade spans (stream along +Y, the wing's out-of-plane direction Z across):

1. each blade pitches about its pivot, ``alpha = Re(a e^{i w t})``; its quasi-steady circulation
   is ``Gamma_qs = -2 pi b (U alpha + b (1/2 - a_p) alpha_dot)`` (Theodorsen, NACA Rep. 496; sign:
   circulation about +X, so that lift is along +Z);
2. the total bound circulation follows from the Kutta condition and Kelvin's theorem with a wake
   convecting at U (k = w b / U):
   ``Gamma_b / Gamma_qs = 2 i e^{-ik} / (pi k (H1(k) + i H0(k)))`` (Hankel functions of the 2nd kind);
3. the wake behind each blade is a sheet of vorticity ``gamma(y) = -i (w/U) Gamma_b e^{-i w (y - y_te)/U}``
   (what Kelvin's theorem leaves behind), lying along the blade's lateral position z_b;
4. the lateral velocity at the wing's leading edge (on the centre line between the blades, a
   distance ``distance`` downstream of the pivots) is the Biot-Savart sum of the bound vortex
   (lumped at the quarter chord) and of the wake sheet of each blade:
   ``w = sum_b [Gamma_b dy_b / (2 pi r_b^2) + (1/2 pi) int gamma(y) (y_w - y) / ((y_w - y)^2 + z_b^2) dy]``;
5. a finite-span factor ``AR / (AR + 2)`` (lifting line, elliptic loading) scales the circulation
   for the blades' aspect ratio 6.7;
6. mutual interference of the two blades (each sits in the other's upwash and wake) is what the
   closed form leaves out: :func:`discrete_vortex_gust` solves both blades together by a 2-D
   discrete-vortex simulation. The two agree to 0.1 % for one blade (test_gust_generator.py), and
   interference lowers the two-blade gust by about 12 % at the paper's 600 mm spacing, so the
   simulation (``model = "vortex"``) is the default.

The complex ratio ``A = w / a`` (m/s per rad) gives the gust amplitude ``|A| a_m`` and its phase.
In the time domain ``w_ref(t) = |A| alpha_blade(t - tau)`` with the smallest causal delay
``tau = (-arg A / w) mod T``: exact in the periodic steady state of a sinusoidal blade motion (any
branch of tau gives the same periodic signal), the natural quasi-linear extension when the servo
distorts the motion, and only approximate in the first cycle (the onset of a real gust is spread
over about distance / U). ``coefficient`` overrides ``|A|`` with a calibrated value (m/s per rad;
then ``tau = distance / U``). 1-cos and sampled gusts are specified directly at
the wing's leading edge.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from flexwing_ros.core import _backend
from flexwing_ros.core.rig.settings import GustSettings, ServoSettings

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
KINDS = ("none", "sinusoidal", "one_minus_cosine", "sampled")


@dataclass(frozen=True)
class GustState:
    """Explicit state: servo angle and rate (rad, rad/s), blade angle after the linkage (rad), and the
    blade-angle history (times s, angles rad) covering the convection delay."""

    t: float = 0.0
    servo_angle: float = 0.0
    servo_rate: float = 0.0
    blade_angle: float = 0.0
    history_t: FloatArray = field(default_factory=lambda: np.zeros(0))
    history_a: FloatArray = field(default_factory=lambda: np.zeros(0))


@dataclass(frozen=True)
class GustSample:
    """What the generator publishes at one time (servo and field topics)."""

    t: float
    kind: str
    commanded_angle: float  # rad
    blade_angle: float  # rad
    blade_rate: float  # rad/s
    position_limited: bool
    rate_limited: bool
    w_ref: float  # m/s, gust velocity (+Z of B) at the wing's leading edge
    reference_y: float  # m
    convection_speed: float  # m/s
    frequency: float  # Hz
    amplitude: float  # m/s
    phase: float  # rad, 2 pi f (t - delay - start)
    delay: float  # s, blade motion to gust at the leading edge
    direction: tuple[float, float, float] = (0.0, 0.0, 1.0)  # unit vector of the gust velocity in B


def circulation_ratio(k: float) -> complex:
    """Total bound over quasi-steady circulation of a harmonically moving thin aerofoil, -.

    ``2 i e^{-ik} / (pi k (H1(k) + i H0(k)))`` (from Kelvin's theorem and the Kutta condition); 1 at k = 0.
    """
    if k <= 0.0:
        return 1.0 + 0.0j
    from scipy.special import hankel2  # here: the vortex model and a given coefficient never load scipy.special

    return complex(2j * np.exp(-1j * k) / (np.pi * k * (hankel2(1, k) + 1j * hankel2(0, k))))


def _sheet_integral(kappa: float, y_te: float, y_w: float, z_b: float) -> complex:
    """``int_{y_te}^inf e^{-i kappa (y - y_te)} (y_w - y) / ((y_w - y)^2 + z_b^2) dy`` (QAWF for the tail)."""
    from scipy.integrate import quad  # here: scipy.integrate takes longer to import than a run's set-up

    f = lambda y: (y_w - y) / ((y_w - y) ** 2 + z_b**2)  # noqa: E731
    # Near part by adaptive quadrature with the oscillatory weight, far part by Fourier quadrature.
    y_mid = max(y_w + 20.0 * abs(z_b), y_te)
    parts = []
    for wt in ("cos", "sin"):
        near = quad(f, y_te, y_mid, weight=wt, wvar=kappa, limit=400)[0] if y_mid > y_te else 0.0
        far = quad(f, y_mid, np.inf, weight=wt, wvar=kappa, limlst=200)[0]
        parts.append(near + far)
    c, s = parts
    return complex(np.exp(1j * kappa * y_te) * (c - 1j * s))


@lru_cache(maxsize=256)
def gust_coefficient(
    speed: float, frequency_hz: float, distance: float = 2.0, chord: float = 0.3, separation: float = 0.6,
    pivot: float = 0.25, blade_span: float = 2.0, finite_span: bool = True, blades: int = 2,
    model: str = "theodorsen",
) -> complex:
    """Complex gust transfer ``A = w_ref / alpha`` at the wing's leading edge, (m/s)/rad.

    Args:
        speed: tunnel speed U, m/s. frequency_hz: f > 0, Hz. distance: pivots to wing LE, m.
        chord, separation, blade_span: m. pivot: chord fraction. blades: 1 (one blade at
        lateral offset separation/2) or 2 (the generator). model: ``theodorsen`` (closed form,
        mutual interference neglected) or ``vortex`` (:func:`discrete_vortex_gust`, included).

    Returns:
        complex A; ``|A|`` m/s per rad and ``arg(A)`` the phase of the gust relative to the blade angle.
    """
    if speed <= 0.0 or frequency_hz <= 0.0 or chord <= 0.0:
        raise ValueError("`speed`, `frequency_hz` and `chord` must be positive")
    span_factor = (blade_span / chord) / (blade_span / chord + 2.0) if finite_span else 1.0
    if model == "vortex":
        return span_factor * discrete_vortex_gust(speed, frequency_hz, blades, distance=distance, chord=chord, separation=separation, pivot=pivot)
    if model != "theodorsen":
        raise ValueError(f"`model` must be 'vortex' or 'theodorsen', got {model!r}")
    b = 0.5 * chord
    w = 2.0 * np.pi * frequency_hz
    k = w * b / speed
    a_p = 2.0 * pivot - 1.0  # pivot in semichords aft of mid-chord
    gamma_qs = -2.0 * np.pi * b * (speed + 1j * w * b * (0.5 - a_p))  # per unit blade angle
    gamma_b = gamma_qs * circulation_ratio(k) * span_factor
    y_le = -pivot * chord  # blade leading edge, pivot at y = 0
    y_qc = y_le + 0.25 * chord
    y_te = y_le + chord
    z_b = 0.5 * separation
    dy = distance - y_qc
    bound = gamma_b * dy / (2.0 * np.pi * (dy * dy + z_b * z_b))
    gamma_w = -1j * (w / speed) * gamma_b
    sheet = gamma_w * _sheet_integral(w / speed, y_te, distance, z_b) / (2.0 * np.pi)
    return complex(blades * (bound + sheet))



def discrete_vortex_gust(
    speed: float, frequency_hz: float, blades: int = 2, panels: int = 8, periods: float = 6.0,
    distance: float = 2.0, chord: float = 0.3, separation: float = 0.6, pivot: float = 0.25,
) -> complex:
    """Complex gust transfer ``A = w_ref / alpha`` (m/s per rad) from a 2-D discrete-vortex simulation.

    The blades are flat plates of ``panels`` lumped-vortex panels each (vortex at the panel's
    quarter point, no-penetration at its three-quarter point; Katz & Plotkin, Low-Speed
    Aerodynamics, ch. 13), pitching ``alpha = sin(w t)`` about the pivot, in linearized form (the
    plates and their wakes stay on their mean lines, the wake convects at U, as in Theodorsen's
    theory). Each step sheds one vortex per blade (Kelvin's theorem) a quarter panel behind the
    trailing edge and moves the wake with the stream. Both blades are solved together, so
    their mutual interference is included. The lateral velocity at the wing point over the last
    two periods is fitted with ``w = Re(A) sin + Im(A) cos`` (so that ``w = Re(A a e^{iwt})``
    for ``alpha = Re(a e^{iwt})``).
    """
    if speed <= 0.0 or frequency_hz <= 0.0 or panels < 1 or blades not in (1, 2):
        raise ValueError("`speed`, `frequency_hz` must be positive, `panels` >= 1, `blades` 1 or 2")
    M = panels
    dx = chord / M
    # The wake moves a whole number m of panels per step, m = 1 unless a period has more than 300
    # steps: at low frequency coarser wake spacing U dt (still below c/2 for 300 steps per
    # period at these speeds) misrepresents the sheet at the wing's lateral offset z_b = 0.3 m by
    # only ~exp(-2 pi z_b / (U dt)) < 1e-5, and the cost falls as m^2.
    m = max(1, int((1.0 / (300.0 * frequency_hz)) / (dx / speed)))
    dt = m * dx / speed
    y_le = -pivot * chord
    yv = y_le + dx * (np.arange(M) + 0.25)
    yc = y_le + dx * (np.arange(M) + 0.75)
    y_shed = y_le + chord + 0.25 * speed * dt  # Katz & Plotkin: a quarter of the step's travel
    zb = np.array([0.5 * separation]) if blades == 1 else np.array([0.5 * separation, -0.5 * separation])
    nb = zb.size

    def w_ind(gam: FloatArray, ys: FloatArray, zs: FloatArray, yp: FloatArray, zp: FloatArray) -> FloatArray:
        dy = yp[:, None] - ys[None, :]
        dz = zp[:, None] - zs[None, :]
        return (gam[None, :] * dy / (2.0 * np.pi * (dy * dy + dz * dz))).sum(axis=1)

    cy, cz = np.tile(yc, nb), np.repeat(zb, M)
    by, bz = np.tile(yv, nb), np.repeat(zb, M)
    n = nb * (M + 1)
    A = np.zeros((n, n))
    eye = np.eye(n)
    sy, sz = np.concatenate([by, np.full(nb, y_shed)]), np.concatenate([bz, zb])
    for j in range(n):
        A[: nb * M, j] = w_ind(eye[j], sy, sz, cy, cz)
    for b in range(nb):  # Kelvin: bound total + newly shed = previous bound total
        A[nb * M + b, b * M : (b + 1) * M] = 1.0
        A[nb * M + b, nb * M + b] = 1.0
    Ainv = np.linalg.inv(A)
    w = 2.0 * np.pi * frequency_hz
    steps = int(np.ceil(periods / frequency_hz / dt))
    ts = dt * np.arange(1, steps + 1)
    # The wake convects uniformly: at step k the vortex shed at step s sits at y_shed + (k - s) U dt,
    # so its influence depends on its age alone. One table of the influence of every age (block c
    # holds age steps - c, one column per blade) at the collocation points and the wing point
    # turns each step's wake sums into a matrix-vector product over a contiguous slice of it.
    age = np.arange(steps, -1, -1)
    wy, wz = np.repeat(y_shed + age * (speed * dt), nb), np.tile(zb, steps + 1)
    dy = np.concatenate([cy, [distance]])[:, None] - wy[None, :]
    dz = np.concatenate([cz, [0.0]])[:, None] - wz[None, :]
    table = dy / (2.0 * np.pi * (dy * dy + dz * dz))
    to_cols, to_wing = table[: nb * M], table[nb * M]
    bound_to_wing = (distance - by) / (2.0 * np.pi * ((distance - by) ** 2 + bz * bz))
    # No penetration, linearized: induced w = -U alpha - alpha_dot (y - y_pivot), pivot at y = 0.
    forcing = -speed * np.sin(w * ts)[:, None] - (w * np.cos(w * ts))[:, None] * cy[None, :]
    wake_g = np.zeros(steps * nb)
    ws = np.empty(steps)
    rhs = np.zeros(n)
    for k in range(1, steps + 1):
        lo, nw = (steps - k + 1) * nb, (k - 1) * nb
        rhs[: nb * M] = forcing[k - 1] - to_cols[:, lo : steps * nb] @ wake_g[:nw]
        sol = Ainv @ rhs
        rhs[nb * M :] = sol[: nb * M].reshape(nb, M).sum(axis=1)  # Kelvin: the next step's bound total
        wake_g[nw : nw + nb] = sol[nb * M :]
        ws[k - 1] = bound_to_wing @ sol[: nb * M] + to_wing[lo:] @ wake_g[: nw + nb]
    keep = ts > ts[-1] - 2.0 / frequency_hz
    X = np.column_stack([np.sin(w * ts[keep]), np.cos(w * ts[keep]), np.ones(int(keep.sum()))])
    cs, *_ = np.linalg.lstsq(X, ws[keep], rcond=None)
    return complex(cs[0], cs[1])


if _backend.HAVE_NUMBA:

    @_backend.njit(cache=True, nogil=True)
    def _servo_nb(t0, h, n, theta, rate, blade, Phi, Gam, builtin, external, sinusoidal, params, out, flags):  # type: ignore[no-untyped-def]
        # GustGenerator._advance_servo's sub-steps (its numpy loop is the reference), in its order
        start, ramp_cycles, freq, amp_rad = params[0], params[1], params[2], params[3]
        gain, travel, rate_limit, backlash = params[4], params[5], params[6], params[7]
        pos_lim = False
        rate_lim = False
        lim = travel / gain
        half = 0.5 * backlash
        for j in range(n):
            t_j = t0 + j * h
            if builtin:
                tc = t_j + 0.5 * h
                target = 0.0
                if sinusoidal and tc >= start:
                    tau = tc - start
                    ramp = 1.0 if ramp_cycles <= 0.0 else min(1.0, tau * freq / ramp_cycles)
                    target = ramp * amp_rad * np.sin(2.0 * np.pi * freq * tau)
            else:
                target = external
            cmd = min(max(target / gain, -travel), travel)
            beyond = abs(target / gain) > travel
            x0 = Phi[0, 0] * theta + Phi[0, 1] * rate + Gam[0] * cmd
            x1 = Phi[1, 0] * theta + Phi[1, 1] * rate + Gam[1] * cmd
            mean_rate = (x0 - theta) / h
            if abs(mean_rate) > rate_limit or abs(x1) > rate_limit:
                rate_lim = True
                theta = theta + min(max(mean_rate, -rate_limit), rate_limit) * h
                rate = min(max(x1, -rate_limit), rate_limit)
            else:
                theta, rate = x0, x1
            if abs(theta) > lim:
                theta = (1.0 if theta > 0.0 else -1.0) * lim
                rate = 0.0
                pos_lim = True
            elif beyond and abs(theta) >= lim * (1.0 - 1e-4):
                pos_lim = True
            drive = gain * theta
            blade = min(max(blade, drive - half), drive + half)
        out[0], out[1], out[2] = theta, rate, blade
        flags[0], flags[1] = pos_lim, rate_lim

    @_backend.njit(cache=True, nogil=True)
    def _interp_left0(x, xp, fp, lo, hi):  # type: ignore[no-untyped-def]
        # np.interp(x, xp[lo:hi], fp[lo:hi], left=0.0) for increasing xp, numpy's branches and
        # arithmetic (numpy/_core/src/multiarray/compiled_base.c, arr_interp)
        last = hi - 1
        if x > xp[last]:
            return fp[last]
        if x < xp[lo]:
            return 0.0
        if x == xp[last]:
            return fp[last]
        a, b = lo, last  # xp[a] <= x < xp[b]
        while b - a > 1:
            m = (a + b) >> 1
            if xp[m] <= x:
                a = m
            else:
                b = m
        if xp[a] == x:
            return fp[a]
        slope = (fp[a + 1] - fp[a]) / (xp[a + 1] - xp[a])
        r = slope * (x - xp[a]) + fp[a]
        if np.isnan(r):
            r = slope * (x - xp[a + 1]) + fp[a + 1]
            if np.isnan(r) and fp[a] == fp[a + 1]:
                r = fp[a]
        return r

    @_backend.njit(cache=True, nogil=True)
    def _gust_stream_nb(t0, t, h, n, servo, Phi, Gam, params, flags, ht, ha, ix, cut, gain, delay,  # type: ignore[no-untyped-def]
                        profile_y, reference_y, u, profile, out):
        # GustStream.advance: GustGenerator.step (sinusoidal, built-in command) and field_at in
        # their order; the history lives in ht/ha[ix[0]:ix[1]] (compacted when the end is reached)
        # keep from one point before the window (step's searchsorted, side left, minus one)
        lo, hi = ix[0], ix[1]
        a, b = lo, hi
        while a < b:
            m = (a + b) >> 1
            if ht[m] < cut:
                a = m + 1
            else:
                b = m
        lo = max(lo, a - 1)
        if hi == ht.shape[0]:  # the end of the buffer: move the kept tail to its start
            k = hi - lo
            if k >= ht.shape[0]:
                return False  # no room: nothing changed, the caller grows the buffers
            for i in range(k):
                ht[i] = ht[lo + i]
                ha[i] = ha[lo + i]
            lo, hi = 0, k
        prev_blade = servo[2]
        res = np.empty(3)
        _servo_nb(t0, h, n, servo[0], servo[1], servo[2], Phi, Gam, True, 0.0, True, params, res, flags)
        servo[0], servo[1], servo[2] = res[0], res[1], res[2]
        out[1] = (res[2] - prev_blade) / (t - t0)
        ht[hi] = t
        ha[hi] = res[2]
        hi += 1
        ix[0], ix[1] = lo, hi
        out[0] = gain * _interp_left0(t - delay, ht, ha, lo, hi)
        for i in range(profile_y.shape[0]):
            lag = (profile_y[i] - reference_y) / u
            if not lag > 0.0:
                lag = 0.0
            profile[i] = gain * _interp_left0((t - lag) - delay, ht, ha, lo, hi)  # _w_ref(t - lag)
        return True
else:  # pragma: no cover
    _servo_nb = None
    _gust_stream_nb = None


class GustGenerator:
    """The generator: ``step(state, t, dt, speed) -> (state, GustSample)``.

    Args:
        settings: configuration.
        speed: tunnel speed U (m/s) used when ``step`` is not given one.
        reference: run the servo's sub-steps in numpy (the reference) instead of the compiled
            kernel, and recompute the gust transfer at every call.
    """

    def __init__(self, settings: GustSettings, speed: float, reference: bool = False) -> None:
        if settings.model not in ("vortex", "theodorsen"):
            raise ValueError(f"`model` must be 'vortex' or 'theodorsen', got {settings.model!r}")
        if settings.kind not in KINDS:
            raise ValueError(f"`kind` must be one of {KINDS}, got {settings.kind!r}")
        sv = settings.servo
        if sv.bandwidth_hz <= 0.0 or sv.damping_ratio <= 0.0 or sv.rate_limit_deg_s <= 0.0 or sv.travel_deg <= 0.0:
            raise ValueError("`servo` bandwidth, damping, rate limit and travel must be positive")
        if settings.kind == "sinusoidal" and settings.frequency_hz <= 0.0:
            raise ValueError("`frequency_hz` must be positive for a sinusoidal gust")
        samples = np.asarray(settings.samples, dtype=float).reshape(-1, 2) if settings.samples else np.zeros((0, 2))
        if settings.kind == "sampled" and (samples.shape[0] < 2 or np.any(np.diff(samples[:, 0]) <= 0.0)):
            raise ValueError("`samples` must be at least two [t, w] pairs with increasing t")
        self.samples = samples
        if speed <= 0.0:
            raise ValueError("`speed` must be positive")
        self.settings = settings
        self.speed = float(speed)
        self.travel = np.radians(sv.travel_deg)
        self.rate_limit = np.radians(sv.rate_limit_deg_s)
        self.wn = 2.0 * np.pi * sv.bandwidth_hz
        self.backlash = np.radians(sv.backlash_deg)
        self.h_max = 1.0 / (100.0 * sv.bandwidth_hz)  # sub-step: 100 per servo period
        self._disc: dict[float, tuple[FloatArray, FloatArray]] = {}
        self.reference = reference or not _backend.HAVE_NUMBA
        self._transfers: dict[float, tuple[float, float]] = {}  # per speed (it changes only with the schedule)
        self._amp_rad = np.radians(settings.blade_amplitude_deg)  # np.float64, as computed per step before
        # the servo kernel's constants: start, ramp cycles, frequency, amplitude (rad), linkage
        # gain, travel, rate limit, backlash
        self._servo_params = np.array([settings.start_time, settings.ramp_cycles, settings.frequency_hz,
                                       float(self._amp_rad), sv.linkage_gain, self.travel, self.rate_limit, self.backlash])
        self._servo_out = np.empty(3)
        self._servo_flags = np.zeros(2, dtype=np.bool_)

    # --- command and gust transfer -------------------------------------------------------------
    def command(self, t: float) -> float:
        """Commanded blade angle at t, rad (sinusoidal kind; 0 otherwise)."""
        st = self.settings
        if st.kind != "sinusoidal" or t < st.start_time:
            return 0.0
        tau = t - st.start_time
        ramp = 1.0 if st.ramp_cycles <= 0.0 else min(1.0, tau * st.frequency_hz / st.ramp_cycles)
        return float(ramp * np.radians(st.blade_amplitude_deg) * np.sin(2.0 * np.pi * st.frequency_hz * tau))

    def transfer(self, speed: float | None = None) -> tuple[float, float]:
        """(|A_g| in m/s per rad, delay tau in s) of blade angle to gust at the wing's leading edge."""
        u = self.speed if speed is None else float(speed)
        if self.reference:
            return self._transfer(u)
        got = self._transfers.get(u)
        if got is None:
            got = self._transfers[u] = self._transfer(u)
        return got

    def _transfer(self, u: float) -> tuple[float, float]:
        st = self.settings
        conv = st.distance / u
        if st.coefficient is not None:
            return float(st.coefficient), conv
        A = gust_coefficient(u, st.frequency_hz, st.distance, st.blade_chord, st.blade_spacing, st.blade_pivot, st.blade_span, st.finite_span, model=st.model)
        w = 2.0 * np.pi * st.frequency_hz
        period = 1.0 / st.frequency_hz
        tau = float(np.mod(-np.angle(A) / w, period))  # the smallest causal delay
        return float(abs(A)), tau

    # --- servo ---------------------------------------------------------------------------------
    def _discrete(self, h: float) -> tuple[FloatArray, FloatArray]:
        """Exact zero-order-hold discretization of the linear servo loop over h."""
        if h not in self._disc:
            z, wn = self.settings.servo.damping_ratio, self.wn
            A = np.array([[0.0, 1.0], [-wn * wn, -2.0 * z * wn]])
            M = expm(np.block([[A, np.array([[0.0], [wn * wn]])], [np.zeros((1, 3))]]) * h)
            self._disc[h] = (M[:2, :2], M[:2, 2])
        return self._disc[h]

    def _advance_servo(self, state: GustState, t_new: float, command: float | None = None) -> tuple[float, float, float, bool, bool]:
        """Servo and linkage from state.t to t_new: (servo angle, rate, blade angle, pos-lim, rate-lim)."""
        sv = self.settings.servo
        theta, rate, blade = state.servo_angle, state.servo_rate, state.blade_angle
        span = t_new - state.t
        n = max(1, int(np.ceil(span / self.h_max - 1e-9)))
        h = span / n
        pos_lim = rate_lim = False
        if span > 0.0 and not self.reference:
            Phi, Gam = self._discrete(round(h, 15))
            st = self.settings
            sinusoidal = command is None and st.kind == "sinusoidal"
            out, flags = self._servo_out, self._servo_flags
            _servo_nb(state.t, h, n, theta, rate, blade, Phi, Gam, command is None, 0.0 if command is None else float(command),
                      sinusoidal, self._servo_params, out, flags)
            return float(out[0]), float(out[1]), float(out[2]), bool(flags[0]), bool(flags[1])
        if span > 0.0:
            Phi, Gam = self._discrete(round(h, 15))
            for j in range(n):
                t_j = state.t + j * h
                target = self.command(t_j + 0.5 * h) if command is None else command
                cmd = np.clip(target / sv.linkage_gain, -self.travel, self.travel)
                beyond = abs(target / sv.linkage_gain) > self.travel  # the command is clipped to the travel
                x = Phi @ np.array([theta, rate]) + Gam * cmd
                # Rate limit: the servo's velocity saturates, so both the end rate and the mean
                # rate over the sub-step are clipped (position moves at most rate_limit * h).
                mean_rate = (float(x[0]) - theta) / h
                if abs(mean_rate) > self.rate_limit or abs(float(x[1])) > self.rate_limit:
                    rate_lim = True
                    theta = theta + float(np.clip(mean_rate, -self.rate_limit, self.rate_limit)) * h
                    rate = float(np.clip(x[1], -self.rate_limit, self.rate_limit))
                else:
                    theta, rate = float(x[0]), float(x[1])
                lim = self.travel / sv.linkage_gain
                if abs(theta) > lim:
                    theta, rate = float(np.sign(theta) * lim), 0.0
                    pos_lim = True
                elif beyond and abs(theta) >= lim * (1.0 - 1e-4):
                    pos_lim = True  # resting on the stop with the command beyond it
                # Linkage free play: the blade moves only when the servo takes up the gap.
                drive = sv.linkage_gain * theta
                half = 0.5 * self.backlash
                blade = float(np.clip(blade, drive - half, drive + half))
        return theta, rate, blade, pos_lim, rate_lim

    def _w_ref(self, times: FloatArray, ht: FloatArray, ha: FloatArray, u: float) -> FloatArray:
        """Gust velocity at the reference point at past times (M,), m/s, from the blade history."""
        st = self.settings
        if st.kind == "sinusoidal":
            gain, delay = self.transfer(u)
            return gain * np.interp(times - delay, ht, ha, left=0.0)
        if st.kind == "one_minus_cosine":
            tau = times - st.start_time
            duration = st.length / u
            inside = (tau >= 0.0) & (tau <= duration)
            return np.where(inside, 0.5 * st.amplitude * (1.0 - np.cos(2.0 * np.pi * tau / duration)), 0.0)
        if st.kind == "sampled":
            return np.interp(times, self.samples[:, 0], self.samples[:, 1], left=0.0, right=0.0)
        return np.zeros_like(times)

    def field_at(self, state: GustState, y: FloatArray, speed: float | None = None) -> FloatArray:
        """Frozen convecting gust at stream-wise positions y (M,) in B at time state.t, m/s (+Z).

        ``w(y, t) = w_ref(t - (y - reference_y) / U)``; points further downstream than
        ``profile_extent`` from the reference see the oldest retained history, points upstream of
        it see the present value (the future is not known).
        """
        u = self.speed if speed is None else float(speed)
        lag = np.clip((np.asarray(y, dtype=float) - self.settings.reference_y) / u, 0.0, None)
        return self._w_ref(state.t - lag, state.history_t, state.history_a, u)

    # --- public step ---------------------------------------------------------------------------
    def initial_state(self, t0: float = 0.0) -> GustState:
        """Blades at rest at zero angle at t0."""
        return GustState(t=t0, history_t=np.array([t0]), history_a=np.array([0.0]))

    def step(
        self, state: GustState, t: float, dt: float | None = None, speed: float | None = None, command: float | None = None
    ) -> tuple[GustState, GustSample]:
        """Advance to time t (from state.t; ``dt`` is accepted for symmetry and checked) and sample.

        Args:
            state: the state at state.t. t: the new time, s (>= state.t). dt: optional, t - state.t.
            speed: tunnel speed now, m/s (default the constructor's).
            command: an external blade-angle command (rad) held over the step, replacing the
                built-in sinusoid (e.g. from a command topic); the gust transfer stays that of
                ``frequency_hz``.
        """
        if dt is not None and abs((t - state.t) - dt) > 1e-9 * max(1.0, abs(dt)):
            raise ValueError("`dt` does not match t - state.t")
        if t < state.t - 1e-12:
            raise ValueError("time must not go backwards")
        st = self.settings
        u = self.speed if speed is None else float(speed)
        prev_blade = state.blade_angle
        theta, rate, blade, pos_lim, rate_lim = self._advance_servo(state, t, command)
        blade_rate = (blade - prev_blade) / (t - state.t) if t > state.t else 0.0
        freq = st.frequency_hz if st.kind == "sinusoidal" else 0.0
        amp_w, delay, phase = 0.0, st.distance / u, 0.0
        if st.kind == "sinusoidal":
            gain, delay = self.transfer(u)
            amp_w = gain * self._amp_rad
            phase = 2.0 * np.pi * st.frequency_hz * (t - delay - st.start_time)
        # History long enough for the delay and the profile extent (plus a margin of 2 steps).
        window = delay + st.profile_extent / u + 2.0 * max(t - state.t, 1e-6)
        # the times are non-decreasing (t the newest): what is kept is a tail of the history plus
        # the new point, from one point before the window (for interpolation)
        old_t, old_a = state.history_t, state.history_a
        start = max(0, int(old_t.searchsorted(t - window - 1e-9)) - 1)
        m = old_t.size - start
        ht, ha = np.empty(m + 1), np.empty(m + 1)
        ht[:m], ht[m] = old_t[start:], t
        ha[:m], ha[m] = old_a[start:], blade
        if st.kind == "one_minus_cosine":
            amp_w = st.amplitude
        elif st.kind == "sampled":
            amp_w = float(np.max(np.abs(self.samples[:, 1])))
        w_ref = float(self._w_ref(np.array([t]), ht, ha, u)[0])
        new = GustState(t=t, servo_angle=theta, servo_rate=rate, blade_angle=blade, history_t=ht, history_a=ha)
        return new, GustSample(
            t=t, kind=st.kind, commanded_angle=self.command(t) if command is None else float(command), blade_angle=blade, blade_rate=blade_rate,
            position_limited=pos_lim, rate_limited=rate_lim, w_ref=w_ref, reference_y=st.reference_y,
            convection_speed=u, frequency=freq, amplitude=amp_w, phase=phase, delay=delay,
        )


class GustStream:
    """A sinusoidal generator driven by its built-in command, advanced one clock at a time in one
    compiled call: :meth:`GustGenerator.step` then :meth:`GustGenerator.field_at`, the same
    numbers (test/rig/test_node_fast_paths.py), with the blade history in buffers it keeps
    instead of a new :class:`GustState` per step.

    Args:
        generator: the compiled generator (``available`` is False for the reference, another
            kind, or without numba). state: where to start. profile_y: (M,) stream-wise points of
            the profile, m. capacity: history buffer length (compacted when full).
    """

    def __init__(self, generator: GustGenerator, state: GustState, profile_y: FloatArray, capacity: int = 4096) -> None:
        self.generator = generator
        self.available = (_gust_stream_nb is not None and not generator.reference
                          and generator.settings.kind == "sinusoidal")
        self.profile_y = np.ascontiguousarray(profile_y, dtype=np.float64)
        self._cap = int(capacity)
        self.load(state)

    def load(self, state: GustState) -> None:
        """Continue from ``state``."""
        m = state.history_t.size
        cap = max(self._cap, 2 * m + 2)
        self._ht, self._ha = np.empty(cap), np.empty(cap)
        self._ht[:m], self._ha[:m] = state.history_t, state.history_a
        self._ix = np.array([0, m], dtype=np.int64)
        self._servo = np.array([state.servo_angle, state.servo_rate, state.blade_angle])
        self._flags = np.zeros(2, dtype=np.bool_)
        self._out = np.empty(2)
        self.t = float(state.t)

    def _grow(self) -> None:
        """Twice the buffer (a history longer than it: a longer delay or shorter steps)."""
        lo, hi = self._ix
        cap = 2 * self._ht.size
        ht, ha = np.empty(cap), np.empty(cap)
        ht[:hi - lo], ha[:hi - lo] = self._ht[lo:hi], self._ha[lo:hi]
        self._ht, self._ha = ht, ha
        self._ix[0], self._ix[1] = 0, hi - lo

    def state(self) -> GustState:
        """The :class:`GustState` the step path would hold now."""
        lo, hi = self._ix
        return GustState(t=self.t, servo_angle=float(self._servo[0]), servo_rate=float(self._servo[1]),
                         blade_angle=float(self._servo[2]), history_t=self._ht[lo:hi].copy(), history_a=self._ha[lo:hi].copy())

    def advance(self, t: float, u: float, out: FloatArray | None = None,
                ) -> tuple[float, bool, bool, float, float, float, FloatArray] | None:
        """To time ``t`` (s, later than the last) at tunnel speed ``u`` (m/s); ``out``: a (M,)
        C-contiguous float64 array to write the profile into (a prepared message's view) instead
        of a fresh one.

        Returns:
            (blade angle rad, position limited, rate limited, blade rate rad/s, w_ref m/s,
            delay s, profile (M,) m/s, fresh), or None where the step path must run (t not
            after the last time, or not :attr:`available`).
        """
        g = self.generator
        if not self.available or not t > self.t:
            return None
        span = t - self.t
        n = max(1, int(np.ceil(span / g.h_max - 1e-9)))
        h = span / n
        Phi, Gam = g._discrete(round(h, 15))
        gain, delay = g.transfer(u)
        st = g.settings
        cut = t - (delay + st.profile_extent / u + 2.0 * max(span, 1e-6)) - 1e-9
        profile = np.empty(self.profile_y.size) if out is None else out
        out, flags = self._out, self._flags
        while not _gust_stream_nb(self.t, t, h, n, self._servo, Phi, Gam, g._servo_params, flags, self._ht, self._ha,
                                  self._ix, cut, gain, delay, self.profile_y, st.reference_y, u, profile, out):
            self._grow()
        self.t = t
        return float(self._servo[2]), bool(flags[0]), bool(flags[1]), float(out[1]), float(out[0]), delay, profile


__all__ = [
    "KINDS",
    "GustStream",
    "GustGenerator",
    "GustSample",
    "GustSettings",
    "GustState",
    "ServoSettings",
    "circulation_ratio",
    "discrete_vortex_gust",
    "gust_coefficient",
]
