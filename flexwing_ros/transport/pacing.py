"""Pacing a simulated clock against the wall clock (the tunnel node's real-time mode)."""

from __future__ import annotations

import time
from typing import Any, Callable


class RealtimePacer:
    """Hold simulated time to ``factor`` x wall time, and measure how late every step was.

    ``wait(sim_time)`` returns once ``wall_elapsed >= sim_time / factor`` (measured from the
    first call); ``factor <= 0`` means as fast as possible (never sleeps, measures nothing).
    Every call after the first is a paced step, and its lateness is measured when ``wait``
    returns: how far past its due time the wall clock is then, whether the step arrived late
    (the graph took longer than the step allows) or the sleep overshot. ``worst_lag`` is the
    largest lateness of any step, ``overruns`` the steps later than ``tolerance``.

    The sleep stops ``spin`` seconds short of the due time and the rest is waited out on the
    clock: ``time.sleep`` overshoots by 50-100 us on an idle Linux machine, far more under load.

    Args:
        factor: real-time factor to hold (1 = real time, 2 = twice as fast); <= 0 disables.
        tolerance: s of lateness not yet counted as an overrun.
        spin: s before the due time at which sleeping gives way to polling the clock (0: none).
        clock, sleep: injectable for tests (default time.perf_counter, time.sleep).
    """

    def __init__(self, factor: float, tolerance: float = 1e-3, spin: float = 0.0,
                 clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.factor = float(factor)
        self.tolerance = tolerance
        self.spin = max(0.0, float(spin))
        self._clock, self._sleep = clock, sleep
        self._t0_wall: float | None = None
        self._t0_sim = 0.0
        self.steps = 0
        self.overruns = 0
        self.worst_lag = 0.0

    @property
    def active(self) -> bool:
        return self.factor > 0

    def wait(self, sim_time: float) -> float:
        """Wait until wall time catches up with ``sim_time`` (s); returns the step's lateness (s, >= 0)."""
        now = self._clock()
        if self._t0_wall is None:
            self._t0_wall, self._t0_sim = now, sim_time
            return 0.0
        if self.factor <= 0:
            return 0.0
        due = self._t0_wall + (sim_time - self._t0_sim) / self.factor
        if due - now > self.spin:
            self._sleep(due - now - self.spin)
            now = self._clock()
        while now < due:
            now = self._clock()
        lag = now - due
        self.steps += 1
        if lag > self.worst_lag:
            self.worst_lag = lag
        if lag > self.tolerance:
            self.overruns += 1
        return lag

    def report(self) -> dict[str, Any]:
        """What a run summary carries: overruns, worst_lag_s, paced_steps, tolerance_s, factor."""
        return {"overruns": self.overruns, "worst_lag_s": self.worst_lag, "paced_steps": self.steps,
                "tolerance_s": self.tolerance, "factor": self.factor}
