"""Nonlinear flutter boundary in the time domain, as the paper finds it (section 4.2).

At each speed: the static aeroelastic equilibrium (gravity, root angle of attack, follower
aerodynamic loads); from it a small velocity disturbance of the element bending strains (kappa2
and kappa3 rates); the transient of the loosely coupled system; the growth rate of the
oscillation from an envelope fit (:func:`~.signals.growth_rate`, the logarithmic decrement
averaged over all cycles) of the tip vertical displacement, the tip chordwise displacement and
the tip twist, each about its static value; the probe's growth rate is the largest of the three
(the least damped mode shows in at least one of them) and its frequency is that signal's
oscillation frequency. The boundary is bracketed and narrowed with the Illinois regula falsi of
:func:`~.boundary.find_boundary`, and the crossing interpolated on the one mode that is unstable
at the bracket's unstable end, followed across the probes by frequency continuity and signal
identity (:func:`~.tracking.track_crossing`; status "mode-lost" and the bracket when it cannot be
followed). Above the boundary the oscillation grows until the geometric
nonlinearity limits it: the limit-cycle amplitude is read from the end of the unstable transient.
"""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .boundary import BoundaryResult, Probe, find_boundary, tracked_boundary
from .dynamic import CoupledStepper, History, run_transient
from .model import AeroelasticModel
from .signals import growth_rate
from .static import StaticAeroResult, solve_static_aero

Array = NDArray[np.float64]
log = logging.getLogger(__name__)

#: The signals the growth rate is measured on (History attribute, component or None, label).
SIGNALS: tuple[tuple[str, int | None, str], ...] = (
    ("tip_displacement", 2, "tip_uz"),
    ("tip_displacement", 1, "tip_uy"),
    ("tip_twist", None, "tip_twist"),
)


@dataclass(frozen=True)
class FlutterSettings:
    """How each flutter probe is run.

    Attributes:
        duration: s of transient per probe.
        dt: time step, s.
        disturbance: initial rate of every element bending strain (kappa2 and kappa3), 1/(m s).
        skip: s at the start left out of the growth fit (the initial transient of the
            disturbance, while the heavily damped modes die out).
        subiterations: predictor-corrector passes per step (0 = the paper's loose scheme).
        signals: labels (of :data:`SIGNALS`) the growth rate is measured on. A wing without
            structural damping has a neutral in-plane mode whose measured rate scatters about zero;
            leaving its signal out keeps it from passing for flutter.
    """

    duration: float = 3.0
    dt: float = 0.002
    disturbance: float = 0.02
    skip: float = 0.5
    subiterations: int = 0
    signals: tuple[str, ...] = ("tip_uz", "tip_uy", "tip_twist")

    def __post_init__(self) -> None:
        if not (self.duration > self.skip >= 0 and self.dt > 0 and self.disturbance > 0):
            raise ValueError("need duration > skip >= 0, dt > 0 and disturbance > 0")
        known = {lab for _, _, lab in SIGNALS}
        if not self.signals or not set(self.signals) <= known:
            raise ValueError(f"`signals` must be a non-empty subset of {sorted(known)}")


@dataclass(frozen=True, eq=False)
class FlutterProbe:
    """One transient at one speed.

    Attributes:
        probe: speed, growth rate (1/s, > 0 unstable) and frequency (Hz) for the boundary search.
        signal: which signal set the growth rate.
        rates: growth rate (1/s) of every signal that oscillated, by label.
        frequencies: their frequencies, Hz.
        static: the static equilibrium the transient started from.
        history: the transient.
        amplitude: (3,) half peak-to-peak of tip Uz (m), Uy (m) and twist (rad) over the last second.
    """

    probe: Probe
    signal: str
    rates: dict[str, float]
    frequencies: dict[str, float]
    static: StaticAeroResult
    history: History
    amplitude: Array


def bending_disturbance(model: AeroelasticModel, magnitude: float) -> Array:
    """(n,) strain rates: ``magnitude`` on every kappa2 and kappa3 DOF, zero elsewhere."""
    qd = np.zeros(model.beam.n_dof)
    qd[np.isin(model.beam.dof_strain, (4, 5))] = magnitude
    return qd


def _signal(h: History, attr: str, comp: int | None) -> Array:
    x = getattr(h, attr)
    return x if comp is None else x[:, comp]


def run_probe(
    model: AeroelasticModel,
    speed: float,
    settings: FlutterSettings = FlutterSettings(),
    *,
    q0: Array | None = None,
    callback: Callable[[int, int, object], None] | None = None,
) -> FlutterProbe:
    """Static equilibrium at ``speed``, disturbance, transient and growth rate (module doc).

    Args:
        q0: (n,) start of the static iteration (e.g. the equilibrium at a nearby speed).
        callback: progress, ``callback(step, n_steps, state)``.
    """
    static = solve_static_aero(model, speed, q0=q0)
    return probe_from_static(model, speed, settings, static, callback=callback)


def probe_from_static(
    model: AeroelasticModel,
    speed: float,
    settings: FlutterSettings,
    static: StaticAeroResult,
    *,
    callback: Callable[[int, int, object], None] | None = None,
) -> FlutterProbe:
    """The disturbance, transient and growth rate of :func:`run_probe` from a solved ``static``."""
    stepper = CoupledStepper(model, speed, settings.dt, subiterations=settings.subiterations)
    state = stepper.initial_state(static.q, bending_disturbance(model, settings.disturbance))
    _, hist = run_transient(stepper, state, settings.duration, callback=callback, stop_on_failure=True)
    rates: dict[str, float] = {}
    freqs: dict[str, float] = {}
    for attr, comp, label in SIGNALS:
        if label not in settings.signals:
            continue
        x = _signal(hist, attr, comp)
        try:
            g = growth_rate(hist.t, x, skip=settings.skip)
        except ValueError as exc:  # no oscillation in this signal (e.g. overdamped): skip it
            log.debug("%s at %.3f m/s: %s", label, speed, exc)
            continue
        if np.isfinite(g.rate):
            rates[label], freqs[label] = g.rate, g.frequency_hz
    if hist.failure is not None and hist.t[-1] - hist.t[0] < settings.skip + 0.5 * (settings.duration - settings.skip):
        # the structure failed early: the oscillation grew violently. Measure what there is, and
        # if even that is too short, bound the growth from the amplitude ratio over the run.
        x = hist.tip_displacement[:, 2] - hist.tip_displacement[0, 2]
        first = max(float(np.abs(x[: max(2, x.size // 4)]).max()), 1e-300)
        bound = float(np.log(max(float(np.abs(x).max()), first) / first) / max(hist.t[-1] - hist.t[0], 1e-9))
        rates.setdefault("divergence_bound", max(bound, 1e-6))
        freqs.setdefault("divergence_bound", float("nan"))
    if not rates:
        raise ValueError(f"no signal oscillated at {speed} m/s: cannot measure a growth rate")
    best = max(rates, key=lambda k: rates[k])
    last = hist.t >= hist.t[-1] - 1.0
    if hist.failure is not None:
        log.warning("probe at %.3f m/s ended early (%s)", speed, hist.failure)
    amp = np.array([
        0.5 * np.ptp(hist.tip_displacement[last, 2]),
        0.5 * np.ptp(hist.tip_displacement[last, 1]),
        0.5 * np.ptp(hist.tip_twist[last]),
    ])
    probe = Probe(speed, rates[best], freqs[best], {"signal": best, "rates": dict(rates), "frequencies": dict(freqs),
                                                   "fit_window_s": float(hist.t[-1] - hist.t[0] - settings.skip)})
    return FlutterProbe(probe, best, rates, freqs, static, hist, amp)


@dataclass(frozen=True, eq=False)
class FlutterResult:
    """The outcome of :func:`flutter_boundary`.

    Attributes:
        boundary: the bracketed crossing and every probe (speed, growth rate, frequency).
        probes: the full probes, in the order run (static states, histories, amplitudes).
        lco_amplitude: (3,) half peak-to-peak of tip Uz, Uy (m) and twist (rad) at the end of the
            fastest unstable probe, or None when no probe was unstable.
        lco_speed: the speed of that probe, m/s.
        lco_saturated: whether the oscillation had stopped growing there (last-second amplitude
            within 10 % of the second-to-last's), i.e. a limit cycle rather than a growing one.
    """

    boundary: BoundaryResult
    probes: tuple[FlutterProbe, ...]
    lco_amplitude: Array | None
    lco_speed: float | None
    lco_saturated: bool


def _flutter_mode_frequency(b: BoundaryResult) -> BoundaryResult:
    """Speed and frequency of the mode that goes unstable, followed across ``b.probes``.

    Below the boundary the least-damped signal may belong to another mode (e.g. the structurally
    damped chordwise mode) than the one that flutters above it; interpolating between their rates
    and frequencies would mix two modes. The mode unstable at the bracket's unstable end is
    followed down to the stable end by frequency continuity and signal identity
    (:func:`~.tracking.track_crossing`) and the crossing is interpolated on it alone; where it
    cannot be followed the result is the bracket, status "mode-lost".
    """
    if b.bracket is None:
        return b
    return tracked_boundary(b.bracket, b.probes)


def flutter_boundary(
    model: AeroelasticModel,
    low: float,
    high: float,
    settings: FlutterSettings = FlutterSettings(),
    *,
    tolerance: float = 0.1,
    max_probes: int = 10,
    scan_step: float | None = None,
    on_probe: Callable[[FlutterProbe], None] | None = None,
    workers: int = 1,
    submit: Callable[[float, FlutterSettings, StaticAeroResult], Any] | None = None,
) -> FlutterResult:
    """Locate the lowest speed in [low, high] where the transient's growth rate crosses zero.

    With ``scan_step`` (m/s) the speeds low, low + step, ... are probed first, up to the first
    unstable one (the paper's "series of flow velocities"): a hump mode that is unstable only in
    a narrow window (the deformation-dependent torsion-chord mode crossing a flap mode) is not
    skipped over, as a bracketing from the two ends alone could. The crossing is then narrowed
    between the last stable and the first unstable speed by the Illinois regula falsi
    (``max_probes`` more probes at most). Without ``scan_step`` the bracketing starts from the two
    ends. ``on_probe`` is called after every probe (progress reports).

    With ``submit`` and ``workers`` > 1 the scan's transients run elsewhere, up to ``workers``
    speeds ahead (:func:`_scan_ahead`): ``submit(speed, settings, static)`` starts
    :func:`probe_from_static` of the model on that speed and equilibrium and returns a future
    (``result()``, ``cancel()``: a Dask or concurrent.futures future). The probes kept, their
    order and every number are those of the serial search, and so is the refinement, which needs
    each probe's growth rate before the next and runs in this process.
    """
    done: list[FlutterProbe] = []
    cache: dict[float, FlutterProbe] = {}

    def commit(v: float, p: FlutterProbe) -> None:
        done.append(p)
        cache[round(float(v), 9)] = p
        if on_probe is not None:
            on_probe(p)

    def probe(v: float) -> Probe:
        key = round(float(v), 9)
        if key in cache:  # the refinement re-probes the bracket ends: reuse them
            return cache[key].probe
        near = min(done, key=lambda p: abs(p.probe.speed - v)) if done else None
        p = run_probe(model, v, settings, q0=None if near is None else near.static.q)
        commit(v, p)
        return p.probe

    if workers < 1:
        raise ValueError("`workers` must be >= 1")
    if workers > 1 and submit is None:
        raise ValueError("`workers` > 1 needs `submit` (where the transients run)")
    lo_v, hi_v = low, high
    if scan_step is not None:
        if not scan_step > 0:
            raise ValueError("`scan_step` must be > 0")
        speeds = [float(v) for v in np.arange(low, high + 1e-9 * high, scan_step)]
        first: int | None = None
        if workers > 1 and len(speeds) > 1:
            assert submit is not None
            first = _scan_ahead(model, speeds, settings, workers, submit, commit)
        else:
            for k, v in enumerate(speeds):
                if probe(v).growth_rate > 0:
                    first = k
                    break
        if first is not None:
            lo_v, hi_v = (speeds[0], speeds[0]) if first == 0 else (speeds[first - 1], speeds[first])
    if lo_v == hi_v:  # unstable already at the low end
        result = find_boundary(probe, low, high, tolerance=tolerance, max_probes=max_probes)
    else:
        result = find_boundary(probe, lo_v, hi_v, tolerance=tolerance, max_probes=max_probes + 2)
    # the mode followed across every probe made (the scan's too), not only the refinement's
    result = _flutter_mode_frequency(BoundaryResult(result.speed, result.frequency_hz, result.bracket,
                                                    tuple(p.probe for p in done), result.status))
    unstable = [p for p in done if p.probe.growth_rate > 0]
    lco, lco_v, sat = None, None, False
    if unstable:
        top = max(unstable, key=lambda p: p.probe.speed)
        lco, lco_v = top.amplitude, top.probe.speed
        h = top.history
        x = h.tip_displacement[:, 2]
        w1 = h.t >= h.t[-1] - 1.0
        w0 = (h.t >= h.t[-1] - 2.0) & ~w1
        if w0.any():
            a1, a0 = np.ptp(x[w1]), np.ptp(x[w0])
            sat = bool(a0 > 0 and abs(a1 / a0 - 1.0) < 0.1)
    return FlutterResult(result, tuple(done), lco, lco_v, sat)


def _scan_ahead(
    model: AeroelasticModel,
    speeds: list[float],
    settings: FlutterSettings,
    workers: int,
    submit: Callable[[float, FlutterSettings, StaticAeroResult], Any],
    commit: Callable[[float, FlutterProbe], None],
) -> int | None:
    """The serial scan (probe ``speeds`` in order up to the first unstable one), its transients
    run ``workers`` at a time through ``submit``; returns the index of the first unstable speed.

    Why it equals the serial scan exactly: each static equilibrium is solved here, in order, from
    the previous speed's (as the serial scan warm-starts from its nearest, i.e. previous, probe);
    a transient depends only on the model, the speed, the settings and that equilibrium, and runs
    the same code with one BLAS thread where it runs; the probes are committed in speed order, and
    those started beyond the first unstable one are cancelled unseen.
    """
    pending: deque = deque()
    state = {"next": 0, "q": None}

    def start() -> None:
        v = speeds[state["next"]]
        state["next"] += 1
        try:
            static = solve_static_aero(model, v, q0=state["q"])
        except Exception as exc:  # noqa: BLE001 - raised when the serial scan would reach it
            state["next"] = len(speeds)  # the warm-start chain ends here, as the serial scan would
            pending.append((v, exc))
            return
        state["q"] = static.q
        pending.append((v, submit(v, settings, static)))

    try:
        while state["next"] < len(speeds) and len(pending) < workers:
            start()
        k = 0
        while pending:
            v, job = pending.popleft()
            if isinstance(job, Exception):
                raise job
            p = job.result()
            commit(v, p)
            if p.probe.growth_rate > 0:
                return k
            k += 1
            if state["next"] < len(speeds):
                start()
        return None
    finally:
        for _, job in pending:  # the speeds started beyond the first unstable one
            if not isinstance(job, Exception):
                job.cancel()


__all__ = ["SIGNALS", "FlutterProbe", "FlutterResult", "FlutterSettings", "bending_disturbance",
           "flutter_boundary", "probe_from_static", "run_probe"]
