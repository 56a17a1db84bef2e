"""Locating a stability boundary from probes of the growth rate at chosen speeds.

The nonlinear flutter boundary (the paper's section 4.2) is the speed where the growth rate of the
transient about the static equilibrium crosses zero. Each probe is expensive (a transient run), so
the search brackets the crossing and narrows it with the Illinois variant of regula falsi, which
keeps the bracket (like bisection) but converges superlinearly on a smooth growth-rate curve.

The crossing is interpolated between the bracket ends on one mode only, the one unstable at the
bracket's unstable end, followed across the probes by :func:`~.tracking.track_crossing`: a probe's
own growth rate is its least damped signal's, which below the boundary may be another mode's. When
that mode cannot be followed to the stable end, no crossing is interpolated (status
``"mode-lost"``, the bracket is the answer).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from .tracking import TrackedCrossing, track_crossing

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Probe:
    """The outcome of one transient at one speed."""

    speed: float
    growth_rate: float  # 1/s; > 0 unstable
    frequency_hz: float
    extra: dict = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class BoundaryResult:
    """The bracketed crossing and every probe made.

    ``status`` is "found" (``speed`` and ``frequency_hz`` interpolated on the tracked mode),
    "mode-lost" (a sign change in ``bracket`` but the unstable mode could not be followed across
    it: ``speed`` and ``frequency_hz`` None), "stable-in-range" or "unstable-at-low-end".
    ``tracking`` says which mode was followed where, or why it was lost.
    """

    speed: float | None  # None when the range holds no crossing or the mode was lost
    frequency_hz: float | None
    bracket: tuple[float, float] | None
    probes: tuple[Probe, ...]
    status: str  # "found", "mode-lost", "stable-in-range", "unstable-at-low-end"
    tracking: TrackedCrossing | None = None


def find_boundary(
    probe: Callable[[float], Probe],
    low: float,
    high: float,
    *,
    tolerance: float = 0.05,
    max_probes: int = 12,
) -> BoundaryResult:
    """Find the speed in [low, high] where ``probe(speed).growth_rate`` changes sign.

    Args:
        probe: runs one transient at a speed.
        low, high: the speed range (m/s), low < high.
        tolerance: stop when the bracket is narrower than this (m/s).
        max_probes: budget of probes, the two end points included.
    """
    if not low < high:
        raise ValueError("need low < high")
    probes: list[Probe] = []

    def run(v: float) -> Probe:
        p = probe(v)
        probes.append(p)
        log.info("probe %.3f m/s: growth %.4f 1/s at %.3f Hz", v, p.growth_rate, p.frequency_hz)
        return p

    a, b = run(low), run(high)
    if a.growth_rate > 0:
        return BoundaryResult(None, None, None, tuple(probes), "unstable-at-low-end")
    if b.growth_rate <= 0:
        return BoundaryResult(None, None, None, tuple(probes), "stable-in-range")
    fa, fb = a.growth_rate, b.growth_rate
    side = 0
    while b.speed - a.speed > tolerance and len(probes) < max_probes:
        v = (a.speed * fb - b.speed * fa) / (fb - fa)
        # keep a probe clear of the bracket ends, so each one shrinks it materially
        margin = 0.1 * (b.speed - a.speed)
        v = min(max(v, a.speed + margin), b.speed - margin)
        c = run(v)
        if c.growth_rate > 0:
            b, fb = c, c.growth_rate
            if side == 1:
                fa *= 0.5  # Illinois: halve the stale end's weight
            side = 1
        else:
            a, fa = c, c.growth_rate
            if side == -1:
                fb *= 0.5
            side = -1
    return tracked_boundary((a.speed, b.speed), probes)


def tracked_boundary(bracket: tuple[float, float], probes: Sequence[Probe]) -> BoundaryResult:
    """The crossing in ``bracket`` (stable, unstable speeds) of the mode unstable at its unstable
    end, followed across ``probes`` (:func:`~.tracking.track_crossing`): its growth rate
    interpolated linearly between the bracket ends; status "mode-lost" and no speed when the mode
    could not be followed there."""
    t = track_crossing([(p.speed, p.growth_rate, p.frequency_hz, p.extra) for p in probes], bracket)
    if t.status != "tracked":
        log.warning("bracket %.3f-%.3f m/s: %s", bracket[0], bracket[1], t.reason)
        return BoundaryResult(None, None, t.bracket, tuple(probes), "mode-lost", t)
    return BoundaryResult(t.speed, t.frequency_hz, t.bracket, tuple(probes), "found", t)


__all__ = ["BoundaryResult", "Probe", "find_boundary", "tracked_boundary"]
