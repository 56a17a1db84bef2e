"""Following one aeroelastic mode across the probes of a flutter search, before a crossing is
interpolated.

A time-domain probe measures, on each of its signals (tip Uz, tip Uy, tip twist), the growth rate
and the frequency of the oscillation that signal carries; the probe's own growth rate is the
largest of them. Below a boundary the largest may belong to another mode than the one that goes
unstable above it (e.g. the structurally damped chordwise mode, whose rate does not change with
speed), and a straight line through the probes' own growth rates then joins two modes and crosses
zero at a speed neither of them crosses at.

So the mode that is unstable at the bracket's unstable end (the signal that set that probe's
growth rate, and its frequency) is followed from probe to probe in speed order, and the crossing
is interpolated between that mode's rates at the two bracket ends only. The probes carry no mode
shapes, only per-signal rates and frequencies, so a mode is identified by frequency continuity and
signal identity, not by a modal assurance criterion (the p-k sweep of :mod:`.linear`, which has
eigenvectors, uses one):

* at one probe, the signals whose frequencies agree within :data:`SAME_MODE_FRACTION` show the same
  mode (its readings); its growth rate is the largest of theirs, as a probe's is of all its signals;
* at the next probe (adjacent in speed), the mode is the reading nearest the previous frequency,
  within :data:`MAX_FREQUENCY_JUMP` of it, and with no other mode's reading nearly as near
  (:data:`UNIQUE_RATIO`). No reading within that window, or another mode's nearly as near, and the
  mode is lost there: the crossing is not interpolated, the bracket is reported instead;
* between the bracket ends the line is drawn on one signal that shows the mode at both ends (the
  unstable end's own signal first), so both rates come from the same measurement; where no signal
  shows it at both, on each end's largest reading of the mode.

Everything here is a pure function of the probes (no I/O, no transient runs).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

#: Largest relative change of the followed mode's frequency between two adjacent probes,
#: ``|f - f_previous| <= MAX_FREQUENCY_JUMP * f_previous``; beyond it the mode is lost. The largest
#: drift of a flutter mode between the adjacent probes of a committed search is 9.6 % (8.98 ->
#: 8.12 Hz from 18 to 19 m/s on the hung wing, 1 m/s apart, docs/figures/data/flutter.json; the
#: undeformed wing's moves 5 % in 2 m/s, 10.46 -> 9.95 Hz from 30 to 32 m/s,
#: docs/figures/data/linear_flutter.json): 15 % admits that with half as much again to spare, and
#: rejects the jump to another mode of the flutter range (the torsion mode at 18.4 Hz and the
#: chordwise one at 25.4 Hz are 1.8 and 2.5 times the ~10 Hz flutter frequency).
MAX_FREQUENCY_JUMP = 0.15

#: Within the window the nearest reading is the mode only if every other mode's reading is at
#: least this many times as far from the previous frequency. Two modes that were Delta apart and
#: each drift by delta between the probes put the right match within delta and the wrong one at
#: least Delta - delta away, so a ratio of 2 holds while delta < Delta / 3; closer than that the
#: two are coalescing and frequency alone cannot tell them apart (ambiguous: lost).
UNIQUE_RATIO = 2.0

#: Signals of one probe whose frequencies agree within this fraction show the same mode. One mode
#: seen in two signals reads within 1.2 % (12.33 and 12.48 Hz at 15 m/s; 9.949 and 9.945 Hz at
#: 32 m/s about the undeformed wing, docs/figures/data/linear_flutter.json), while the wing's
#: natural modes lie at least 15 % apart (18.4 and 21.1 Hz, docs/reproduction.md Table 2).
SAME_MODE_FRACTION = 0.02
#: ... and a short probe reads one mode less sharply: fitted over a window of T s, one mode seen in
#: two signals (each mixing in the others' modes) can read up to about half a cycle per window
#: apart, 1 / (2 f T) relative. The 3 s probes of the committed searches (T = 2.5 s, 9-12 Hz) give
#: 1.7-2.2 %, the fraction above; 1 s probes (T = 0.8 s, 9 Hz) 7 %, still half the 15 % between
#: the natural modes. Applied where a probe says its fit window (``extra["fit_window_s"]``).
HALF_CYCLE = 0.5

#: Said in every result: what a mode's identity rests on.
BASIS = "signal identity and frequency continuity (the probes carry per-signal rates and frequencies, no mode shapes)"


@dataclass(frozen=True)
class Reading:
    """One signal's oscillation at one probe: its growth rate (1/s) and frequency (Hz)."""

    signal: str
    growth_rate: float
    frequency_hz: float
    window_s: float = math.inf  # the fit window the frequency was measured over (s)

    def same_mode_fraction(self, floor: float) -> float:
        """The relative frequency difference within which another reading shows this one's mode."""
        f = self.frequency_hz
        return max(floor, HALF_CYCLE / (f * self.window_s)) if f > 0 and self.window_s > 0 else floor


@dataclass(frozen=True)
class ModePoint:
    """The followed mode at one probe.

    Attributes:
        speed: m/s.
        growth_rate: the largest rate (1/s) among ``readings``.
        frequency_hz: the frequency of that reading.
        signal: that reading's signal.
        readings: every signal of the probe that shows this mode.
    """

    speed: float
    growth_rate: float
    frequency_hz: float
    signal: str
    readings: tuple[Reading, ...]

    def reading(self, signal: str) -> Reading | None:
        return next((r for r in self.readings if r.signal == signal), None)


@dataclass(frozen=True)
class TrackedCrossing:
    """The crossing of one followed mode, or why it could not be interpolated.

    Attributes:
        status: ``"tracked"`` (``speed`` and ``frequency_hz`` interpolated on the followed mode) or
            ``"lost"`` (the mode could not be followed from the unstable bracket end to the stable
            one: ``speed`` and ``frequency_hz`` are None, ``bracket`` is the answer).
        speed: m/s, where the followed mode's growth rate crosses zero (linear between the ends).
        frequency_hz: its frequency there (linear between the ends).
        bracket: (stable, unstable) end speeds, m/s.
        stable, unstable: the mode at the bracket ends (``stable`` None when lost before it).
        signals: the signals the line was drawn on, at the (stable, unstable) end.
        branch: the mode at every probe it was followed through, by increasing speed.
        reason: what was matched, or where and why the mode was lost.
        max_frequency_jump, same_mode_fraction, unique_ratio: the matching parameters used.
    """

    status: str
    speed: float | None
    frequency_hz: float | None
    bracket: tuple[float, float]
    stable: ModePoint | None
    unstable: ModePoint | None
    signals: tuple[str, str] | None
    branch: tuple[ModePoint, ...]
    reason: str
    max_frequency_jump: float = MAX_FREQUENCY_JUMP
    same_mode_fraction: float = SAME_MODE_FRACTION
    unique_ratio: float = UNIQUE_RATIO

    def record(self) -> dict[str, Any]:
        """A JSON-ready dict of the result (every number keyed by a name with a unit)."""

        def point(p: ModePoint | None) -> dict[str, Any] | None:
            return None if p is None else {"speed": p.speed, "growth_rate": p.growth_rate,
                                           "frequency_hz": p.frequency_hz, "signal": p.signal}

        return {
            "status": self.status,
            "reason": self.reason,
            "basis": BASIS,
            "bracket": list(self.bracket),
            "signals": None if self.signals is None else list(self.signals),
            "stable": point(self.stable),
            "unstable": point(self.unstable),
            "branch": [point(p) for p in self.branch],
            "max_frequency_jump": self.max_frequency_jump,
            "same_mode_fraction": self.same_mode_fraction,
            "unique_ratio": self.unique_ratio,
        }


def readings_of(speed: float, growth_rate: float, frequency_hz: float, extra: dict[str, Any] | None) -> list[Reading]:
    """The per-signal readings of a probe (``extra["rates"]``, ``extra["frequencies"]``, by signal);
    a probe that carries none reads as one signal (``extra["signal"]``, else ``"probe"``) with its
    own rate and frequency."""
    extra = extra or {}
    rates = extra.get("rates") or {}
    freqs = extra.get("frequencies") or extra.get("frequencies_hz") or {}
    window = float(extra.get("fit_window_s") or math.inf)
    out = [Reading(str(s), float(r), float(freqs.get(s, math.nan)), window) for s, r in rates.items()]
    if not out:
        out = [Reading(str(extra.get("signal", "probe")), float(growth_rate), float(frequency_hz), window)]
    return out


def _group(readings: Sequence[Reading], centre: Reading, same_mode: float) -> tuple[Reading, ...]:
    """The readings that show the mode of ``centre``: frequencies within ``same_mode`` of its, or
    within what its fit window resolves (:meth:`Reading.same_mode_fraction`)."""
    tol = centre.same_mode_fraction(same_mode)
    return tuple(r for r in readings if math.isfinite(r.frequency_hz)
                 and abs(r.frequency_hz - centre.frequency_hz) <= tol * centre.frequency_hz)


def _point(speed: float, group: tuple[Reading, ...]) -> ModePoint:
    top = max(group, key=lambda r: r.growth_rate)
    return ModePoint(float(speed), top.growth_rate, top.frequency_hz, top.signal, group)


def match_mode(
    reference_hz: float,
    readings: Sequence[Reading],
    *,
    max_jump: float = MAX_FREQUENCY_JUMP,
    same_mode: float = SAME_MODE_FRACTION,
    unique_ratio: float = UNIQUE_RATIO,
) -> tuple[tuple[Reading, ...] | None, str]:
    """The readings at a probe that continue a mode last seen at ``reference_hz``.

    Returns ``(readings of the mode, reason)``, or ``(None, reason)`` when no reading lies within
    ``max_jump`` of ``reference_hz`` (relative), or another mode's reading lies within
    ``unique_ratio`` times the nearest one's distance (ambiguous).
    """
    if not (math.isfinite(reference_hz) and reference_hz > 0):
        return None, f"no frequency to follow ({reference_hz} Hz)"
    window = [r for r in readings if math.isfinite(r.frequency_hz)
              and abs(r.frequency_hz - reference_hz) <= max_jump * reference_hz]
    if not window:
        seen = ", ".join(f"{r.signal} {r.frequency_hz:.3g} Hz" for r in readings) or "no oscillation"
        return None, f"no signal within {max_jump:.0%} of {reference_hz:.4g} Hz ({seen})"
    nearest = min(window, key=lambda r: abs(r.frequency_hz - reference_hz))
    group = _group(readings, nearest, same_mode)
    d = abs(nearest.frequency_hz - reference_hz)
    rival = [r for r in window if r not in group and abs(r.frequency_hz - reference_hz) < unique_ratio * d]
    if rival:
        o = rival[0]
        return None, (f"ambiguous: {nearest.signal} {nearest.frequency_hz:.4g} Hz and {o.signal} {o.frequency_hz:.4g} Hz "
                      f"(two modes) both near {reference_hz:.4g} Hz")
    return group, f"{nearest.signal} {nearest.frequency_hz:.4g} Hz continues {reference_hz:.4g} Hz"


def track_crossing(
    probes: Sequence[tuple[float, float, float, dict[str, Any] | None]],
    bracket: tuple[float, float],
    *,
    max_jump: float = MAX_FREQUENCY_JUMP,
    same_mode: float = SAME_MODE_FRACTION,
    unique_ratio: float = UNIQUE_RATIO,
) -> TrackedCrossing:
    """Follow the mode that is unstable at ``bracket[1]`` through ``probes`` and interpolate its
    zero crossing between the bracket ends (module doc).

    Args:
        probes: ``(speed, growth_rate, frequency_hz, extra)`` of every probe, in any order (``extra``
            holds the per-signal ``rates`` and ``frequencies`` and the probe's ``signal``; see
            :func:`readings_of`). Of probes at one speed the first is used.
        bracket: (stable, unstable) speeds, m/s; each matched to the probe nearest it.
        max_jump: see :data:`MAX_FREQUENCY_JUMP`.
        same_mode: see :data:`SAME_MODE_FRACTION`.
        unique_ratio: see :data:`UNIQUE_RATIO`.
    """
    if not probes:
        raise ValueError("no probes")
    by_speed: dict[float, list[Reading]] = {}
    own: dict[float, str | None] = {}
    for v, g, f, extra in probes:
        if float(v) not in by_speed:
            by_speed[float(v)] = readings_of(v, g, f, extra)
            own[float(v)] = (extra or {}).get("signal")
    speeds = sorted(by_speed)
    lo_v, hi_v = (min(speeds, key=lambda s: abs(s - b)) for b in bracket)
    brk = (float(bracket[0]), float(bracket[1]))

    def lost(reason: str, stable: ModePoint | None = None, unstable: ModePoint | None = None,
             branch: tuple[ModePoint, ...] = ()) -> TrackedCrossing:
        return TrackedCrossing("lost", None, None, brk, stable, unstable, None, branch, reason, max_jump, same_mode,
                               unique_ratio)

    if not lo_v < hi_v:
        return lost(f"the bracket's stable end ({lo_v} m/s) is not below its unstable end ({hi_v} m/s)")
    # the unstable mode: the reading that set the unstable probe's growth rate
    hi_read = by_speed[hi_v]
    sig = own[hi_v]
    anchor = next((r for r in hi_read if r.signal == sig), None) or max(hi_read, key=lambda r: r.growth_rate)
    if not math.isfinite(anchor.frequency_hz):
        return lost(f"the unstable probe at {hi_v:.4g} m/s measured no frequency on {anchor.signal}: "
                    "the mode cannot be followed")
    top = _point(hi_v, _group(hi_read, anchor, same_mode))
    if not top.growth_rate > 0:
        return lost(f"no growing mode at the unstable end ({hi_v:.4g} m/s)", unstable=top)

    def follow(order: list[float]) -> tuple[list[ModePoint], str]:
        pts, ref = [], top
        for v in order:
            group, why = match_mode(ref.frequency_hz, by_speed[v], max_jump=max_jump, same_mode=same_mode,
                                    unique_ratio=unique_ratio)
            if group is None:
                return pts, f"lost at {v:.4g} m/s: {why}"
            ref = _point(v, group)
            pts.append(ref)
        return pts, ""

    i = speeds.index(hi_v)
    down, why_down = follow(speeds[:i][::-1])
    up, _ = follow(speeds[i + 1:])
    branch = tuple(down[::-1]) + (top,) + tuple(up)
    low = next((p for p in down if p.speed == lo_v), None)
    if low is None:
        return lost(f"the mode unstable at {hi_v:.4g} m/s ({top.signal}, {top.frequency_hz:.4g} Hz) "
                    f"could not be followed down to {lo_v:.4g} m/s; {why_down}", unstable=top, branch=branch)
    # one signal at both ends: the unstable end's own first, then its others by rate
    pair = None
    for r_hi in sorted(top.readings, key=lambda r: (r.signal != top.signal, -r.growth_rate)):
        r_lo = low.reading(r_hi.signal)
        if r_lo is not None and r_lo.growth_rate <= 0 < r_hi.growth_rate:
            pair = (r_lo, r_hi)
            break
    if pair is None:
        if not low.growth_rate <= 0:
            return lost(f"the followed mode grows at the stable end too ({low.growth_rate:+.4g} 1/s at {lo_v:.4g} m/s)",
                        low, top, branch)
        pair = (Reading(low.signal, low.growth_rate, low.frequency_hz), Reading(top.signal, top.growth_rate, top.frequency_hz))
    a, b = pair
    w = -a.growth_rate / (b.growth_rate - a.growth_rate)
    speed = lo_v + w * (hi_v - lo_v)
    freq = a.frequency_hz + w * (b.frequency_hz - a.frequency_hz)
    reason = (f"followed from {hi_v:.4g} m/s ({b.signal} {b.growth_rate:+.4g} 1/s, {b.frequency_hz:.4g} Hz) "
              f"to {lo_v:.4g} m/s ({a.signal} {a.growth_rate:+.4g} 1/s, {a.frequency_hz:.4g} Hz)")
    return TrackedCrossing("tracked", speed, freq, brk, low, top, (a.signal, b.signal), branch, reason,
                           max_jump, same_mode, unique_ratio)


__all__ = ["BASIS", "MAX_FREQUENCY_JUMP", "SAME_MODE_FRACTION", "UNIQUE_RATIO", "ModePoint", "Reading", "TrackedCrossing",
           "match_mode", "readings_of", "track_crossing"]
