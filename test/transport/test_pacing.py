"""RealtimePacer against a fake clock, and partial factories on dds."""

from __future__ import annotations

import functools

import pytest

from flexwing_ros.transport import run_graph
from flexwing_ros.transport.pacing import RealtimePacer
from flexwing_ros.transport.toy import ToyClock, ToyFusion, ToySensor, ToySolver


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0
        self.slept: list[float] = []

    def __call__(self) -> float:
        return self.t

    def sleep(self, dt: float) -> None:
        self.slept.append(dt)
        self.t += dt


def test_pacer_holds_the_factor_and_counts_overruns() -> None:
    clock = FakeClock()
    pacer = RealtimePacer(2.0, tolerance=1e-3, clock=clock, sleep=clock.sleep)
    assert pacer.wait(0.0) == 0.0                  # first call: the reference
    clock.t += 0.1                                  # 0.1 s of work
    assert pacer.wait(1.0) == 0.0                   # 1 s sim at 2x is due 0.5 s after start
    assert clock.slept == [pytest.approx(0.4)]
    clock.t += 0.9                                  # work longer than the 0.5 s the step allows
    lag = pacer.wait(2.0)                           # due at 1.0 s, now 1.4 s
    assert lag == pytest.approx(0.4) and pacer.overruns == 1
    assert pacer.worst_lag == pytest.approx(0.4)
    fast = RealtimePacer(0.0, clock=clock, sleep=clock.sleep)
    fast.wait(0.0)
    assert fast.wait(1e6) == 0.0 and len(clock.slept) == 1


def test_pacer_measures_every_steps_lateness() -> None:
    """Each paced step's lateness is measured when wait returns: a sleep that overshoots counts
    as much as a step that arrived late; worst_lag is the largest of any step, overruns those
    past the tolerance."""
    clock = FakeClock()
    overshoot = [3e-4, 0.0, 2.5e-3]

    def late_sleep(dt: float) -> None:  # a sleep that wakes up late by the next overshoot
        clock.sleep(dt + overshoot.pop(0))

    pacer = RealtimePacer(1.0, tolerance=2e-3, clock=clock, sleep=late_sleep)
    pacer.wait(0.0)
    assert pacer.wait(0.002) == pytest.approx(3e-4)   # slept 2 ms, woke 0.3 ms late
    assert pacer.wait(0.004) == pytest.approx(0.0, abs=1e-12)
    clock.t += 0.0035                                 # the step itself took 3.5 ms
    assert pacer.wait(0.006) == pytest.approx(1.5e-3)  # late on arrival: no sleep, not an overrun
    assert pacer.wait(0.010) == pytest.approx(2.5e-3)  # an overshoot past the tolerance: an overrun
    assert pacer.steps == 4 and pacer.overruns == 1
    assert pacer.worst_lag == pytest.approx(2.5e-3)
    report = pacer.report()
    assert {k: report[k] for k in ("overruns", "worst_lag_s", "paced_steps", "tolerance_s", "factor")} == {
        "overruns": 1, "worst_lag_s": pacer.worst_lag, "paced_steps": 4, "tolerance_s": 2e-3, "factor": 1.0}


def test_pacer_polls_the_last_stretch_instead_of_sleeping() -> None:
    clock = FakeClock()
    polls = []

    def ticking() -> float:  # every read of the clock moves it 50 us on
        polls.append(clock.t)
        clock.t += 5e-5
        return clock.t

    pacer = RealtimePacer(1.0, tolerance=2e-3, spin=2e-4, clock=ticking, sleep=clock.sleep)
    pacer.wait(0.0)
    lag = pacer.wait(0.002)
    assert clock.slept == [pytest.approx(2e-3 - 5e-5 - 2e-4)]  # slept to 0.2 ms short of the due time
    assert 0.0 <= lag < 5e-5 + 1e-12 and len(polls) >= 5      # then polled up to it


def test_pacer_tells_stalls_from_steps_that_computed_too_long() -> None:
    """A late step is a stall overrun when the wall time the thread spent off the processor
    (neither computing nor sleeping as asked) since the last on-time step accounts for its
    lateness: the steps that catch up after a stall count too. A step that computed for longer
    than its period is an overrun but no stall, and the one slow step (its CPU time before the
    wait past the period)."""
    clock = FakeClock()
    cpu = [0.0]

    def compute(s: float) -> None:  # the thread runs for s
        clock.t += s
        cpu[0] += s

    pacer = RealtimePacer(1.0, tolerance=2e-3, spin=0.0, clock=clock, sleep=clock.sleep, cpu_clock=lambda: cpu[0])
    pacer.wait(0.0)
    compute(5e-4)
    assert pacer.wait(0.002) == pytest.approx(0.0)    # on time (slept to the due time)
    compute(5e-4)
    clock.t += 5e-3                                    # off the processor for 5 ms (preempted, steal)
    assert pacer.wait(0.004) == pytest.approx(3.5e-3)  # late by the stall
    compute(5e-4)
    assert pacer.wait(0.006) == pytest.approx(2.0e-3)  # catching up: 2 ms late, not past the tolerance
    compute(5e-4)
    assert pacer.wait(0.008) == pytest.approx(5e-4)
    compute(5e-3)                                      # a step that computes for 5 ms
    assert pacer.wait(0.010) == pytest.approx(3.5e-3)
    assert (pacer.overruns, pacer.stall_overruns) == (2, 1)
    assert pacer.worst_stall == pytest.approx(5e-3) and pacer.worst_lag == pytest.approx(3.5e-3)
    assert pacer.slow_steps == 1 and pacer.worst_step_cpu == pytest.approx(5e-3)
    report = pacer.report()
    assert (report["stall_overruns"], report["worst_stall_s"]) == (1, pacer.worst_stall)
    assert (report["slow_steps"], report["worst_step_cpu_s"]) == (1, pacer.worst_step_cpu)


def test_pacer_counts_catch_up_steps_after_a_stall_as_stalls() -> None:
    clock = FakeClock()
    cpu = [0.0]
    pacer = RealtimePacer(1.0, tolerance=2e-3, spin=0.0, clock=clock, sleep=clock.sleep, cpu_clock=lambda: cpu[0])
    pacer.wait(0.0)
    clock.t += 9e-3                                    # a 9 ms stall
    lags = []
    for n in range(1, 6):
        clock.t += 1e-3                                # 1 ms of work per step: 1 ms caught up per step
        cpu[0] += 1e-3
        lags.append(pacer.wait(0.002 * n))
    assert lags == pytest.approx([8e-3, 7e-3, 6e-3, 5e-3, 4e-3])
    assert pacer.overruns == pacer.stall_overruns == 5


def test_a_sleep_asked_for_is_no_stall_but_its_overshoot_is() -> None:
    clock = FakeClock()
    pacer = RealtimePacer(1.0, tolerance=2e-3, spin=0.0, clock=clock, cpu_clock=lambda: 0.0,
                          sleep=lambda dt: clock.sleep(dt + 3e-3))  # every sleep wakes 3 ms late
    pacer.wait(0.0)
    assert pacer.wait(0.002) == pytest.approx(3e-3)
    assert (pacer.overruns, pacer.stall_overruns) == (1, 1) and pacer.worst_stall == pytest.approx(3e-3)


@pytest.mark.slow
def test_partial_factories_cross_into_dds_processes() -> None:
    """functools.partial(NodeClass, config...) is how graphs pass configs; it must pickle."""
    graph = [functools.partial(ToyClock, steps=7), ToySolver, ToySensor, ToyFusion]
    inproc = run_graph(graph, "inproc")
    dds = run_graph(graph, "dds")
    assert inproc.published["/clock"] == dds.published["/clock"] == 8
