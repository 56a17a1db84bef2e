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

    Stalls: between two releases this thread either runs (its CPU time, ``cpu_clock``) or sleeps
    as asked; any other wall time it spent off the processor (preempted by another task, or, on a
    virtual machine, its vCPU given to another guest: hypervisor steal; also the sleep's
    overshoot). An overrun that would have been on time without the stall time since the last
    step that was on time is a ``stall_overrun``: late because the process was not running, not
    because the graph computed too long. ``worst_stall`` is the largest stall of one step.

    Work: the thread's CPU time from one release to the next call of ``wait`` is the step's own
    computation on this thread (on inproc, the whole graph's but for a worker thread's).
    ``slow_steps`` counts the steps whose computation alone took longer than a step's wall period
    (``tolerance``), ``worst_step_cpu`` is the longest. The same graph computes the same work every
    step, so on a quiet machine these stay far below the period; steps that took two or three
    times their usual CPU time on the same code are the machine running slower (on a virtual
    machine, a busy host), not the graph doing more.

    Args:
        factor: real-time factor to hold (1 = real time, 2 = twice as fast); <= 0 disables.
        tolerance: s of lateness not yet counted as an overrun.
        spin: s before the due time at which sleeping gives way to polling the clock (0: none).
        clock, sleep: injectable for tests (default time.perf_counter, time.sleep).
        cpu_clock: this thread's CPU time (default time.thread_time; injectable for tests). Where
            the paced thread also blocks on other processes (a dds container's waits), those waits
            count as stalls too.
    """

    def __init__(self, factor: float, tolerance: float = 1e-3, spin: float = 0.0,
                 clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], None] = time.sleep,
                 cpu_clock: Callable[[], float] = time.thread_time) -> None:
        self.factor = float(factor)
        self.tolerance = tolerance
        self.spin = max(0.0, float(spin))
        self._clock, self._sleep, self._cpu = clock, sleep, cpu_clock
        self._t0_wall: float | None = None
        self._t0_sim = 0.0
        self._mark = (0.0, 0.0)  # wall and CPU time at the last release
        self._stalled = 0.0  # s off the processor since the last step that was on time
        self.steps = 0
        self.overruns = 0
        self.worst_lag = 0.0
        self.stall_overruns = 0
        self.worst_stall = 0.0
        self.slow_steps = 0
        self.worst_step_cpu = 0.0

    @property
    def active(self) -> bool:
        return self.factor > 0

    def wait(self, sim_time: float) -> float:
        """Wait until wall time catches up with ``sim_time`` (s); returns the step's lateness (s, >= 0)."""
        now = self._clock()
        if self._t0_wall is None:
            self._t0_wall, self._t0_sim = now, sim_time
            self._mark = (now, self._cpu())
            return 0.0
        if self.factor <= 0:
            return 0.0
        due = self._t0_wall + (sim_time - self._t0_sim) / self.factor
        work = self._cpu() - self._mark[1]  # the step's computation, before the wait
        if work > self.worst_step_cpu:
            self.worst_step_cpu = work
        if work > self.tolerance:
            self.slow_steps += 1
        slept = 0.0
        if due - now > self.spin:
            slept = due - now - self.spin
            self._sleep(slept)
            now = self._clock()
        while now < due:
            now = self._clock()
        cpu = self._cpu()
        stall = max(0.0, (now - self._mark[0]) - (cpu - self._mark[1]) - slept)
        self._mark = (now, cpu)
        lag = now - due
        self.steps += 1
        if lag > self.worst_lag:
            self.worst_lag = lag
        if stall > self.worst_stall:
            self.worst_stall = stall
        if lag > self.tolerance:
            self.overruns += 1
            self._stalled += stall
            if lag - self._stalled <= self.tolerance:
                self.stall_overruns += 1
        else:
            self._stalled = stall  # an on-time step's stall still delays the next one
        return lag

    def report(self) -> dict[str, Any]:
        """What a run summary carries: overruns, worst_lag_s, stall_overruns, worst_stall_s,
        slow_steps, worst_step_cpu_s, paced_steps, tolerance_s, factor."""
        return {"overruns": self.overruns, "worst_lag_s": self.worst_lag, "stall_overruns": self.stall_overruns,
                "worst_stall_s": self.worst_stall, "slow_steps": self.slow_steps,
                "worst_step_cpu_s": self.worst_step_cpu, "paced_steps": self.steps,
                "tolerance_s": self.tolerance, "factor": self.factor}
