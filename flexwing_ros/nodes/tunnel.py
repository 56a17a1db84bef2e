"""The tunnel node: the simulated clock, the test schedule, the tunnel condition.

It drives the lock-step loop: /clock t_n goes out once /wing/state of step n has arrived (the
structure publishes step 0, the initial state, when the graph starts). It publishes
/tunnel/condition (latched) at the start and whenever the speed or the test phase changes, and
stops the clock after ``run.duration``. With ``run.realtime_factor`` > 0 it paces the clock to
that many simulated seconds per wall second from step 1 on (step 0 starts the wake, from the steady
solution by default: set-up, not a step) and counts the steps that fell behind (overruns).
"""

from __future__ import annotations

import math

from flexwing_ros import msgs
from flexwing_ros.config import Config, tunnel_speed
from flexwing_ros.nodes.common import (
    CLOCK, CONDITION, CONDITION_QOS, COUPLING_QOS, T_CLOCK, T_CONDITION, T_STATE, WING_STATE, node_config,
)
from flexwing_ros.transport.api import Context, Node
from flexwing_ros.transport.pacing import RealtimePacer

#: s before a paced step's due time at which the tunnel stops sleeping and polls the clock
#: (run.pacing: sleep; "spin" polls the whole wait)
PACING_SPIN = 2e-4


def schedule_index(cfg: Config, t: float) -> int:
    """Index of the schedule row in force at ``t`` (0 for a constant speed)."""
    if cfg.tunnel is None or cfg.tunnel.schedule is None:
        return 0
    return max(i for i, row in enumerate(cfg.tunnel.schedule) if row.t <= t + 1e-12)


def run_phase(cfg: Config, t: float) -> str:
    """"settling" before the gust generator starts, then "test"."""
    settle = cfg.tunnel.settle_time if cfg.tunnel is not None else 0.0
    return "settling" if t < settle - 1e-12 else "test"


class TunnelNode(Node):
    """Publishes /clock and /tunnel/condition; advances on /wing/state."""

    def __init__(self, context: Context, cfg: Config | None = None) -> None:
        super().__init__("tunnel", context)
        self.cfg = node_config(self, cfg)
        self.dt = self.cfg.run.dt
        self.steps = int(round(self.cfg.run.duration / self.dt))
        self.rtf = float(self.declare_parameter("realtime_factor", self.cfg.run.realtime_factor).value)
        self.clock_pub = self.create_publisher(T_CLOCK, CLOCK, COUPLING_QOS)
        self.condition_pub = self.create_publisher(T_CONDITION, CONDITION, CONDITION_QOS)
        self.create_subscription(T_STATE, WING_STATE, self.on_state, COUPLING_QOS)
        self._condition: tuple[float, int, str] | None = None
        # a step later than one step's wall period is an overrun. run.pacing "spin" polls the clock
        # all the way to the due time: a processor that sleeps between steps (and, on a virtual
        # machine, a vCPU the host gives away) comes back with cold caches and runs the next step
        # up to 2x slower, which a step that also draws a 3-D frame cannot afford. "sleep" polls
        # only the last 0.2 ms (time.sleep overshoots) and frees the core.
        pacing = str(self.declare_parameter("pacing", self.cfg.run.pacing).value)
        spin = math.inf if pacing == "spin" else PACING_SPIN
        self.pacer = RealtimePacer(self.rtf, tolerance=self.dt / max(self.rtf, 1e-9), spin=spin)
        self.reference = False
        self._clock_cls, self._time = msgs.msg_class(T_CLOCK), msgs.msg_class("builtin_interfaces/msg/Time")

    def use_reference(self) -> None:
        """Build /clock with ``msgs.make`` (for benchmarks/bench_rig.py)."""
        self.reference = True

    def _publish_condition(self, t: float, phase: str | None = None) -> None:
        speed = tunnel_speed(self.cfg.tunnel, t) if self.cfg.tunnel is not None else 0.0
        key = (speed, schedule_index(self.cfg, t), phase or run_phase(self.cfg, t))
        if key == self._condition:
            return
        self._condition = key
        density = self.cfg.aero.density if self.cfg.aero is not None else 0.0
        self.condition_pub.publish(msgs.make(
            T_CONDITION, header=msgs.header(t, "tunnel"), airspeed=speed, density=density,
            root_alpha=math.radians(self.cfg.wing.root_alpha_deg), dynamic_pressure=0.5 * density * speed**2,
            schedule_index=key[1], phase=key[2],
        ))

    def on_state(self, msg: object) -> None:
        n = int(msg.step)  # type: ignore[attr-defined]
        t = n * self.dt
        if n >= self.steps:  # the state at t = duration has arrived: the test is over
            self._publish_condition(t, "done")
            if self.pacer.overruns:
                self.get_logger().warning(f"{self.pacer.overruns} steps fell behind the real-time factor {self.rtf} "
                                          f"by more than {self.pacer.tolerance * 1e3:g} ms "
                                          f"(worst lag {self.pacer.worst_lag * 1e3:.2f} ms)")
            return
        self._publish_condition(t)
        if n >= 1:
            # the paced clock starts at step 1: step 0 carries the one-time start of the wake from
            # the steady solution (a few ms), set-up rather than a step; later steps are measured
            self.pacer.wait(t)  # the step's lateness (the run summary's overruns / worst_lag_s)
        if self.reference:
            self.clock_pub.publish(msgs.make(T_CLOCK, clock=msgs.time_msg(t)))
            return
        ns = round(t * 1e9)  # msgs.time_msg's rounding
        self.clock_pub.publish(self._clock_cls(clock=self._time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)))


def main() -> int:
    """``ros2 run flexwing_ros flexwing_tunnel --ros-args -p config:=CONFIG``."""
    from flexwing_ros.nodes.common import console_main

    return console_main(TunnelNode)
