"""Limit-cycle oscillations above (and below) the flutter boundary: amplitude against speed.

Two layers:

* pure classification, numpy only, testable on any signal: :func:`classify_envelope` (a
  transient's envelope over its last windows -> ``lco`` / ``decay`` / ``growing``, the saturated
  amplitude and the end growth rate) and :func:`classify_bifurcation` (amplitude against speed on
  the up and down sweeps -> supercritical / subcritical / none / unknown, and the hysteresis);
* the sweep on the coupled wing (:func:`lco_sweep`): up from the lowest speed, each speed from its
  static aeroelastic equilibrium disturbed by each initial bending strain rate (the flutter probes'
  disturbance, :func:`~.flutter.bending_disturbance`); then down, each speed continued from the
  previous (faster) speed's final state of the same disturbance's chain, so that an oscillation
  that survives below the onset (hysteresis) is followed.

Validity of the fixed-wake, attached-flow model along the cycle (:func:`validity`): the tip
section's effective angle of attack and the trailing edge's excursion from where the fixed wake
was laid, against the wake's row length |V| dt.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from .coupling import WingKinematics
from .dynamic import CoupledState, CoupledStepper, History, run_transient
from .flutter import bending_disturbance
from .model import STREAM_DIRECTION, AeroelasticModel
from .static import StaticAeroResult, pitch_angle, solve_static_aero

Array = NDArray[np.float64]

#: Attached flow ends here (deg of the section's effective angle of attack): a thin section at
#: chord Reynolds numbers near 1e5 (the tunnel wing: 0.1 m at 15-25 m/s, Re 1.0-1.7e5) stalls
#: statically at about 8-11 deg (a laminar separation bubble bursts); the UVLM has no separation,
#: so beyond it its loads, and the limit cycle they set, are not the wing's. Dynamic stall delays
#: separation on an oscillating section, which makes the bound conservative, not optimistic.
ATTACHED_FLOW_ALPHA_DEG = 10.0

#: The trailing edge may move at most this many wake rows (|V| dt each) from where the fixed wake
#: was laid: the first wake row joins the moving trailing edge to the fixed sheet behind it, so at
#: one row length it is tilted 45 deg, and beyond it the vorticity shed in the last step (the
#: wake's largest contribution to the downwash on the wing) lies further off the sheet than it is
#: behind the edge. The flat sheet then no longer stands for the wake the motion sheds.
WAKE_ROW_EXCURSION = 1.0


# ------------------------------------------------------------------------------- classification
@dataclass(frozen=True)
class EnvelopeResult:
    """What the end of a transient does.

    Attributes:
        state: "lco" (the envelope has stopped changing: a limit cycle), "decay" (it falls, or has
            fallen to nothing), "growing" (it still grows at the end) or "irregular" (a bounded
            oscillation whose envelope rises and falls from window to window: bursts, no single
            cycle).
        amplitude: half peak-to-peak of the signal over the last window (its unit); for
            "irregular", the largest over the windows the irregularity was seen in.
        growth_rate: log-slope of the window amplitudes over the last ``fit_windows`` windows, 1/s.
        window_amplitudes: half peak-to-peak of every whole window from the start (its unit).
        window: the window length, s.
    """

    state: str
    amplitude: float
    growth_rate: float
    window_amplitudes: tuple[float, ...]
    window: float


def window_amplitudes(t: Array, x: Array, window: float) -> Array:
    """Half peak-to-peak of ``x`` in consecutive windows of ``window`` s, counted back from the end
    (so the last window always ends at the last sample); returned oldest first."""
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    if t.ndim != 1 or t.shape != x.shape or t.size < 2:
        raise ValueError("need matching 1-D arrays t and x")
    n = int(math.floor((t[-1] - t[0]) / window + 1e-9))
    out = []
    for k in range(n):
        hi = t[-1] - k * window
        sel = (t > hi - window - 1e-12) & (t <= hi + 1e-12)
        out.append(0.5 * float(np.ptp(x[sel])) if sel.sum() >= 2 else 0.0)
    return np.asarray(out[::-1])


def classify_envelope(
    t: Array,
    x: Array,
    *,
    window: float = 1.0,
    rate_tolerance: float = 0.1,
    decay_fraction: float = 0.02,
    fit_windows: int = 3,
    floor: float = 0.0,
    irregular_windows: int = 5,
    irregular_jump: float = 0.2,
) -> EnvelopeResult:
    """Limit cycle, decay or growth from the envelope of ``x(t)`` over its last windows.

    The amplitude of each window is its half peak-to-peak (about the window's own level, so a
    static offset does not count). The end growth rate is the slope of log(amplitude) against time
    over the last ``fit_windows`` windows. The state:

    * "decay" when the last amplitude is at most ``decay_fraction`` of the largest window
      amplitude or at most ``floor`` (the oscillation has died out: its rate is then noise);
    * "irregular" when, over the last ``irregular_windows`` windows, the amplitude both rises and
      falls by more than ``irregular_jump`` (a fifth by default: twice the 10 % a second the
      saturation test lets an envelope drift) from one window to the next: a settling, growing or
      decaying envelope is monotone, a bursting one is not, and three windows alone can catch a
      burst's falling flank and call it a decay;
    * "decay" also when the rate is below ``-rate_tolerance``;
    * "growing" when the rate is above ``+rate_tolerance``;
    * "lco" otherwise: the envelope changes by less than ``rate_tolerance`` per second. The default
      0.1 1/s is the flutter search's saturation test (the last two 1 s windows within 10 %).

    Raises:
        ValueError: fewer than ``fit_windows`` whole windows.
    """
    if not (window > 0 and rate_tolerance > 0 and 0 <= decay_fraction < 1 and fit_windows >= 2):
        raise ValueError("need window > 0, rate_tolerance > 0, 0 <= decay_fraction < 1, fit_windows >= 2")
    a = window_amplitudes(t, x, window)
    if a.size < fit_windows:
        raise ValueError(f"{a.size} whole windows of {window:g} s: need at least {fit_windows}")
    last = float(a[-1])
    tail = a[-fit_windows:]
    if np.all(tail > 0):
        centres = window * np.arange(fit_windows)
        rate = float(np.polyfit(centres, np.log(tail), 1)[0])
    else:
        rate = -math.inf
    recent = a[-min(a.size, irregular_windows):]
    ratios = recent[1:] / np.where(recent[:-1] > 0, recent[:-1], np.inf)
    bursts = bool(np.any(ratios > 1 + irregular_jump) and np.any(ratios < 1 / (1 + irregular_jump)))
    if last <= decay_fraction * float(a.max()) or last <= floor:
        state = "decay"
    elif bursts:
        state, last = "irregular", float(recent.max())
    elif rate < -rate_tolerance:
        state = "decay"
    elif rate > rate_tolerance:
        state = "growing"
    else:
        state = "lco"
    return EnvelopeResult(state, last, rate, tuple(float(v) for v in a), float(window))


@dataclass(frozen=True)
class BranchPoint:
    """One transient of a sweep, for :func:`classify_bifurcation`.

    Attributes:
        direction: "up" or "down". speed: the parameter (m/s for the wing). amplitude_in: the
        initial disturbance (its size orders the disturbances). state: "lco", "decay", "growing" or
        "irregular" (:func:`classify_envelope`). amplitude: the saturated amplitude (meaningful for "lco").
    """

    direction: str
    speed: float
    amplitude_in: float
    state: str
    amplitude: float


@dataclass(frozen=True)
class Bifurcation:
    """The kind of Hopf bifurcation a sweep shows.

    Attributes:
        kind: "supercritical", "subcritical", "none" (no sustained oscillation anywhere) or
            "unknown" (the sweep cannot tell; ``reason`` says why).
        reason: how the kind was decided.
        onset_speed: the lowest up-sweep speed where the smallest disturbance does not decay.
        last_decay_speed: the fastest up-sweep speed below it where the smallest disturbance decays.
        zero_amplitude_speed: where the line through the squared LCO amplitudes of the first two
            saturated up-sweep speeds reaches zero (a supercritical branch, A^2 ~ V - V_c, starts
            from zero between the last decay and the onset), or None.
        hysteresis: speeds where the up and down sweeps (or a small and a large disturbance) end
            differently, the down sweep's lowest sustained speed, and whether there is any.
    """

    kind: str
    reason: str
    onset_speed: float | None
    last_decay_speed: float | None
    zero_amplitude_speed: float | None
    hysteresis: dict[str, object] = field(default_factory=dict)


SUSTAINED = ("lco", "growing", "irregular")


def _same(a: float, b: float, rtol: float) -> bool:
    return abs(a - b) <= rtol * max(abs(a), abs(b))


def classify_bifurcation(points: Sequence[BranchPoint], *, amplitude_rtol: float = 0.1) -> Bifurcation:
    """Supercritical or subcritical onset, and hysteresis, from the sweeps' end states.

    * The onset is the lowest speed of the up sweep where the smallest disturbance does not decay
      (the linear instability, as the flutter search sees it).
    * Subcritical: a sustained oscillation at a speed below the onset, from a larger disturbance
      (a finite-amplitude cycle the small disturbance does not reach) or on the down sweep (the
      cycle survives below the onset: hysteresis); or, failing those, the squared amplitudes of the
      first two saturated speeds extrapolate to zero more than one speed step below the last
      decaying speed (the cycle is born at a finite amplitude: a jump at the onset).
    * Supercritical: none of that, every disturbance reaching the same cycle (within
      ``amplitude_rtol``) at each saturated up-sweep speed, and the squared amplitudes of the first
      two saturated speeds extrapolating to zero within [last decay speed - step, onset] (A^2
      grows linearly from zero at the onset, A ~ sqrt(V - V_c), the Hopf normal form's branch).
    * None: nothing sustained anywhere. Unknown: anything else (too few saturated speeds, the
      oscillation still growing at the end, amplitudes that disagree).
    """
    up = [p for p in points if p.direction == "up"]
    down = [p for p in points if p.direction == "down"]
    hyst = _hysteresis(up, down, amplitude_rtol)
    if not any(p.state in SUSTAINED for p in points):
        return Bifurcation("none", "every transient decays", None, None, None, hyst)
    if not up:
        return Bifurcation("unknown", "no up sweep", None, None, None, hyst)
    small = min(p.amplitude_in for p in up)
    speeds = sorted({p.speed for p in up})
    by = {(p.speed, p.amplitude_in): p for p in up}
    onset = next((v for v in speeds if (v, small) in by and by[(v, small)].state in SUSTAINED), None)
    if onset is None:
        below = [p for p in points if p.state in SUSTAINED]
        return Bifurcation("subcritical", f"the smallest disturbance decays at every speed, but {len(below)} transient(s) "
                           "from larger disturbances or on the down sweep sustain an oscillation", None, None, None, hyst)
    decays = [v for v in speeds if v < onset and (v, small) in by and by[(v, small)].state == "decay"]
    last_decay = max(decays) if decays else None
    early = sorted({p.speed for p in points if p.state in SUSTAINED and p.speed < onset})
    if early:
        kinds = sorted({f"{p.direction} from {p.amplitude_in:g}" for p in points
                        if p.state in SUSTAINED and p.speed < onset})
        return Bifurcation("subcritical", f"sustained oscillation below the onset {onset:g} at {early} "
                           f"({', '.join(kinds)}): a finite-amplitude cycle where small disturbances decay",
                           onset, last_decay, None, hyst)
    sat = [v for v in speeds if v >= onset]
    lco_speeds = []
    for v in sat:
        here = [p for p in up if p.speed == v]
        if all(p.state == "lco" for p in here):
            lco_speeds.append(v)
        else:
            break  # the branch is followed from the onset up while it saturates
    if len(lco_speeds) < 2:
        return Bifurcation("unknown", f"{len(lco_speeds)} saturated speed(s) from the onset up: need two to see how "
                           "the amplitude starts (longer transients, or a finer step)", onset, last_decay, None, hyst)
    amp = {}
    for v in lco_speeds[:2]:
        here = [p.amplitude for p in up if p.speed == v]
        if not all(_same(a, here[0], amplitude_rtol) for a in here):
            return Bifurcation("unknown", f"at {v:g} the disturbances end on different cycles ({here}) with no decay "
                               "below the onset", onset, last_decay, None, hyst)
        amp[v] = float(np.mean(here))
    v1, v2 = lco_speeds[:2]
    a1, a2 = amp[v1] ** 2, amp[v2] ** 2
    zero = v1 - a1 * (v2 - v1) / (a2 - a1) if a2 != a1 else -math.inf
    step = (v2 - v1) if last_decay is None else (onset - last_decay)
    lower = (last_decay if last_decay is not None else onset - step) - step
    if a2 > a1 and lower <= zero <= onset:
        return Bifurcation("supercritical", f"no cycle below the onset {onset:g}; the same cycle from every disturbance; "
                           f"A^2 reaches zero at {zero:.4g}, within [{lower:.4g}, {onset:g}]: A grows from zero",
                           onset, last_decay, zero, hyst)
    if a2 > a1 and zero < lower:
        return Bifurcation("subcritical", f"A^2 extrapolates to zero at {zero:.4g}, below {lower:.4g}: the cycle is born "
                           "at a finite amplitude (a jump at the onset)", onset, last_decay, zero, hyst)
    return Bifurcation("unknown", f"the amplitude does not grow from the onset as a Hopf branch would (A^2 {a1:.4g} at "
                       f"{v1:g}, {a2:.4g} at {v2:g})", onset, last_decay, None if not math.isfinite(zero) else zero, hyst)


def _hysteresis(up: Sequence[BranchPoint], down: Sequence[BranchPoint], rtol: float) -> dict[str, object]:
    """Where the up and down sweeps of one disturbance end differently, and where disturbances disagree."""
    ups = {(p.speed, p.amplitude_in): p for p in up}
    differ = []
    for d in down:
        u = ups.get((d.speed, d.amplitude_in))
        if u is None:
            continue
        su, sd = u.state in SUSTAINED, d.state in SUSTAINED
        if su != sd or (u.state == d.state == "lco" and not _same(u.amplitude, d.amplitude, rtol)):
            differ.append(d.speed)
    coexist = []
    for v in sorted({p.speed for p in up}):
        states = {p.state in SUSTAINED for p in up if p.speed == v}
        if len(states) == 2:
            coexist.append(v)
    sustained_down = [d.speed for d in down if d.state in SUSTAINED]
    sustained_up = [u.speed for u in up if u.state in SUSTAINED]
    return {
        "present": bool(differ or coexist),
        "up_down_differ_speeds": sorted(set(differ)),
        "coexisting_speeds": coexist,
        "up_lowest_sustained_speed": min(sustained_up) if sustained_up else None,
        "down_lowest_sustained_speed": min(sustained_down) if sustained_down else None,
    }


# ------------------------------------------------------------------------------- the wing
@dataclass(frozen=True)
class LCOSettings:
    """How each transient of the sweep runs and is read.

    Attributes:
        duration: s per transient. dt: time step, s. subiterations: predictor-corrector passes.
        window: s per envelope window (the amplitude is read over the last one).
        rate_tolerance: 1/s, the envelope's saturation test (:func:`classify_envelope`).
        decay_fraction: end amplitude below this fraction of the largest = decayed.
        fit_windows: windows of the end growth-rate fit.
        irregular_windows, irregular_jump: the burst test of :func:`classify_envelope`.
        floor: tip Uz amplitude (m) at or below which the oscillation is nothing (decayed): a
            micron at the tip is far below any cycle and far above round-off.
    """

    duration: float = 6.0
    dt: float = 0.002
    subiterations: int = 0
    window: float = 1.0
    rate_tolerance: float = 0.1
    decay_fraction: float = 0.02
    fit_windows: int = 3
    floor: float = 1e-6
    irregular_windows: int = 5
    irregular_jump: float = 0.2

    def __post_init__(self) -> None:
        if not (self.dt > 0 and self.window > 0 and self.duration >= self.fit_windows * self.window * (1 - 1e-9)):
            raise ValueError(f"need dt > 0, window > 0 and duration >= fit_windows x window "
                             f"({self.fit_windows} x {self.window:g} s)")
        if self.subiterations < 0:
            raise ValueError("subiterations must be >= 0")


@dataclass(frozen=True)
class Validity:
    """The model's validity along the last window of a transient.

    Attributes:
        alpha_max_deg: the largest |effective angle of attack| of the tip section, deg: root angle
            + tip twist - atan(tip heave rate / V) (the plunge's induced incidence).
        alpha_geometric_max_deg: the largest |root angle + tip twist|, deg.
        te_excursion: the trailing edge's largest excursion normal to the fixed wake's sheet from
            where the wake was laid (any span station), m.
        wake_row_length: |V| dt, m.
        reasons: why the transient is outside the model (empty: within it).
        lost_at: the first time (s) either limit is passed anywhere in the transient, or None.
        lost_at_tip_uz_amplitude, lost_at_twist_amplitude: half peak-to-peak of tip Uz (m) and of
            the tip twist (rad) over the window ending then: the oscillation's size where the
            model stops standing for the wing (None with ``lost_at``, or when it is the first sample:
            a start already beyond the limits).
        lost_by: which limit was passed first ("attached flow", "fixed wake" or both).
        limits: per limit ("attached_flow", "fixed_wake"), (time, tip Uz amplitude, twist
            amplitude) when it was first passed, as ``lost_at`` and its amplitudes.
    """

    alpha_max_deg: float
    alpha_geometric_max_deg: float
    te_excursion: float
    wake_row_length: float
    reasons: tuple[str, ...]
    lost_at: float | None = None
    lost_at_tip_uz_amplitude: float | None = None
    lost_at_twist_amplitude: float | None = None
    lost_by: str | None = None
    limits: dict[str, tuple[float | None, float | None, float | None]] = field(default_factory=dict)

    @property
    def valid(self) -> bool:
        return not self.reasons


def validity(
    t: Array, tip_uz: Array, twist: Array, te_excursion: Array, *, root_alpha: float, speed: float, dt: float,
    window: float, alpha_limit_deg: float = ATTACHED_FLOW_ALPHA_DEG, row_limit: float = WAKE_ROW_EXCURSION,
) -> Validity:
    """Attached flow and the fixed wake over the last ``window`` s (module constants say why).

    ``twist`` (rad) is the tip's pitch relative to the root, ``root_alpha`` (rad) the root's;
    ``te_excursion`` (m) the trailing edge's distance normal to the wake's sheet from where the
    wake was laid, per sample."""
    last = t >= t[-1] - window - 1e-12
    uz_rate = np.gradient(tip_uz, t) if t.size > 1 else np.zeros_like(tip_uz)
    geo = root_alpha + twist
    eff = geo - np.arctan2(uz_rate, speed)
    a_eff = math.degrees(float(np.abs(eff[last]).max()))
    a_geo = math.degrees(float(np.abs(geo[last]).max()))
    te = float(np.max(te_excursion[last]))
    row = speed * dt
    reasons = []
    if a_eff > alpha_limit_deg:
        reasons.append(f"tip angle of attack up to {a_eff:.1f} deg (geometric {a_geo:.1f}): beyond attached flow "
                       f"({alpha_limit_deg:g} deg)")
    if te > row_limit * row:
        reasons.append(f"trailing edge moves {te * 1e3:.1f} mm from the fixed wake, {te / row:.2f} wake rows "
                       f"of {row * 1e3:.1f} mm: beyond the fixed-wake assumption ({row_limit:g} row)")
    stall = np.abs(eff) > math.radians(alpha_limit_deg)
    off_wake = te_excursion > row_limit * row

    def first(mask: Array) -> tuple[float | None, float | None, float | None]:
        hit = np.flatnonzero(mask)
        if not hit.size:
            return None, None, None
        i = int(hit[0])
        if i == 0:  # beyond from the first sample (a start inside a large cycle): no size to read
            return float(t[0]), None, None
        sel = (t >= t[i] - window - 1e-12) & (t <= t[i] + 1e-12)
        return float(t[i]), 0.5 * float(np.ptp(tip_uz[sel])), 0.5 * float(np.ptp(twist[sel]))

    limits = {"attached_flow": first(stall), "fixed_wake": first(off_wake)}
    lost, amp, tw = first(stall | off_wake)
    by = None
    if lost is not None:
        i = int(np.flatnonzero(stall | off_wake)[0])
        by = " and ".join(name for name, hit in (("attached flow", stall[i]), ("fixed wake", off_wake[i])) if hit)
    return Validity(a_eff, a_geo, te, row, tuple(reasons), lost, amp, tw, by, limits)


@dataclass(frozen=True, eq=False)
class LCORun:
    """One transient of the sweep.

    Attributes:
        direction: "up" (from the static equilibrium) or "down" (continued from the faster speed).
        speed: m/s. amplitude_in: the chain's initial bending strain rate, 1/(m s).
        dt: s. heave: the envelope of tip Uz (state, amplitude m, growth rate).
        twist_amplitude: half peak-to-peak of the tip twist over the last window, rad.
        validity: the model's validity over the last window. history: the transient.
        static: the equilibrium at this speed. restart: the state the next (slower) speed of the
        down sweep starts from.
    """

    direction: str
    speed: float
    amplitude_in: float
    dt: float
    heave: EnvelopeResult
    twist_amplitude: float
    validity: Validity
    history: History
    static: StaticAeroResult
    restart: CoupledState | None = None


def continued_state(stepper: CoupledStepper, static: StaticAeroResult, q: Array, qd: Array) -> CoupledState:
    """The state at strains ``q`` and rates ``qd`` with the fixed wake laid at the speed's static
    equilibrium ``static`` (where the oscillation is about), not where the wing happens to be.

    As :meth:`~.dynamic.CoupledStepper.initial_state` does for a start at ``q``: the bound
    circulation is the steady solution on the wing at ``q`` (at rest), the loads those on the
    moving wing; only the wake (its sheet and circulations) comes from the static equilibrium. A
    chain continued from another speed's state would otherwise lay its wake where that speed's
    mean shape was, off this speed's by the change of static deflection between the speeds."""
    beam = stepper.model.beam
    t = 0.0
    aero, _ = stepper.aero.initialize(WingKinematics.of_beam(beam, static.q, None, t), stepper.dt)
    grid, _ = stepper.aero.grid(WingKinematics.of_beam(beam, q, None, t))
    gamma = stepper.aero.steady.solve(grid, stepper.aero.freestream, None, t=t).gamma
    aero = replace(aero, gamma=np.array(gamma), gamma_prev=np.array(gamma))
    kin = WingKinematics.of_beam(beam, q, qd, t)
    loads = stepper.aero.steady_loads(kin, moving=True)
    return CoupledState(stepper.structure.initial_state(q, qd, loads, t), aero, loads, kin)


def run_lco(
    model: AeroelasticModel,
    speed: float,
    settings: LCOSettings,
    static: StaticAeroResult,
    *,
    amplitude_in: float,
    direction: str = "up",
    start: CoupledState | None = None,
    callback: Callable[[int, int, object], None] | None = None,
) -> LCORun:
    """One transient at ``speed``: from ``static`` disturbed by ``amplitude_in`` (the flutter probes'
    bending strain rate), or from ``start``'s strains and rates (:func:`continued_state`: the wake
    laid at this speed's static equilibrium). The trailing edge's excursion is measured from where
    the wake was laid, the static equilibrium's trailing edge."""
    stepper = CoupledStepper(model, speed, settings.dt, subiterations=settings.subiterations)
    if start is None:
        state = stepper.initial_state(static.q, bending_disturbance(model, amplitude_in))
    else:
        state = continued_state(stepper, static, start.beam.q, start.beam.qd)
    xi_te = float(model.layout.xi[-1])

    def te_line(k: WingKinematics) -> Array:
        return k.positions + xi_te * k.rotations[:, :, 1]

    te0 = te_line(WingKinematics.of_beam(model.beam, static.q))  # where the fixed wake was laid
    # the sheet's normal at each station: across the stream and the trailing-edge line (a motion
    # along the edge or downstream keeps the edge on the sheet)
    normal = np.cross(np.gradient(te0, axis=0), STREAM_DIRECTION)
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)

    def excursion(k: WingKinematics) -> float:
        return float(np.abs(np.einsum("ki,ki->k", te_line(k) - te0, normal)).max())
    n_steps = int(round(settings.duration / settings.dt))
    te_exc = np.zeros(n_steps + 1)
    keep = max(2, int(round(settings.window / settings.dt)))
    tail: deque[CoupledState] = deque(maxlen=keep)

    def on_step(k: int, n: int, s: object) -> None:
        assert isinstance(s, CoupledState)
        te_exc[k] = excursion(s.kinematics)
        tail.append(s)
        if callback is not None:
            callback(k, n, s)

    te_exc[0] = excursion(state.kinematics)
    _, hist = run_transient(stepper, state, settings.duration, callback=on_step, stop_on_failure=True)
    te_exc = te_exc[: hist.t.size]
    uz = hist.tip_displacement[:, 2]
    try:
        env = classify_envelope(hist.t, uz, window=settings.window, rate_tolerance=settings.rate_tolerance,
                                decay_fraction=settings.decay_fraction, fit_windows=settings.fit_windows,
                                floor=settings.floor, irregular_windows=settings.irregular_windows,
                                irregular_jump=settings.irregular_jump)
    except ValueError:
        if hist.failure is None:
            raise
        # the structure failed before enough windows: the oscillation grew violently
        env = EnvelopeResult("growing", 0.5 * float(np.ptp(uz)), math.inf, (), settings.window)
    last = hist.t >= hist.t[-1] - settings.window - 1e-12
    twist_amp = 0.5 * float(np.ptp(hist.tip_twist[last]))
    root_alpha = float(pitch_angle(static.kinematics.rotations[[0]])[0])
    val = validity(hist.t, uz, hist.tip_twist, te_exc, root_alpha=root_alpha, speed=speed, dt=settings.dt,
                   window=settings.window)
    if hist.failure is not None:
        val = replace(val, reasons=val.reasons + (f"the structural step failed at t = {hist.t[-1]:.3g} s",))
    restart = None
    if tail and hist.failure is None:
        # the down sweep continues from mid-stroke of the last window (the tip nearest its mean): the
        # restart's steady bound circulation is then that of a wing near its mean shape
        states = list(tail)
        z = np.array([s.kinematics.positions[-1][2] for s in states])
        restart = states[int(np.argmin(np.abs(z - z.mean())))]
    return LCORun(direction, float(speed), float(amplitude_in), settings.dt, env, twist_amp, val, hist, static, restart)


@dataclass(frozen=True, eq=False)
class LCOSweep:
    """The up and down sweeps (:func:`lco_sweep`): every transient, in the order run."""

    runs: tuple[LCORun, ...]
    statics: dict[float, StaticAeroResult]

    def points(self) -> list[BranchPoint]:
        return [BranchPoint(r.direction, r.speed, r.amplitude_in, r.heave.state, r.heave.amplitude) for r in self.runs]

    def bifurcation(self, amplitude_rtol: float = 0.1) -> Bifurcation:
        return classify_bifurcation(self.points(), amplitude_rtol=amplitude_rtol)


def lco_sweep(
    model: AeroelasticModel,
    speeds: Sequence[float],
    amplitudes: Sequence[float],
    settings: LCOSettings = LCOSettings(),
    *,
    down: bool = True,
    on_run: Callable[[LCORun], None] | None = None,
) -> LCOSweep:
    """Up through ``speeds`` (increasing), each from its static equilibrium disturbed by each of
    ``amplitudes``; then (``down``) back down from the second fastest, each disturbance's chain
    continued from its own previous (faster) speed's final state (:func:`run_lco`). A chain whose
    structure failed is not continued."""
    speeds = [float(v) for v in speeds]
    if not speeds or any(b <= a for a, b in zip(speeds, speeds[1:])):
        raise ValueError("speeds must be increasing")
    if not amplitudes or any(not a > 0 for a in amplitudes):
        raise ValueError("amplitudes must be > 0")
    runs: list[LCORun] = []
    statics: dict[float, StaticAeroResult] = {}
    q = None
    last: dict[float, LCORun] = {}
    for v in speeds:
        static = solve_static_aero(model, v, q0=q)
        q = static.q
        statics[v] = static
        for a in amplitudes:
            r = run_lco(model, v, settings, static, amplitude_in=a, direction="up")
            runs.append(r)
            last[a] = r
            if on_run is not None:
                on_run(r)
    if down:
        for v in reversed(speeds[:-1]):
            for a in amplitudes:
                prev = last.get(a)
                if prev is None or prev.restart is None:
                    last.pop(a, None)
                    continue
                r = run_lco(model, v, settings, statics[v], amplitude_in=a, direction="down", start=prev.restart)
                runs.append(r)
                last[a] = r
                if on_run is not None:
                    on_run(r)
    return LCOSweep(tuple(runs), statics)


__all__ = ["ATTACHED_FLOW_ALPHA_DEG", "WAKE_ROW_EXCURSION", "Bifurcation", "BranchPoint", "EnvelopeResult", "LCORun",
           "LCOSettings", "LCOSweep", "Validity", "classify_bifurcation", "classify_envelope", "lco_sweep", "run_lco",
           "continued_state", "validity", "window_amplitudes"]
