"""The gust generator node: the servo-driven NACA0015 blades and the gust they send to the wing.

On every /clock tick it advances the servo to that time and publishes the blade state
(/gust/servo) and the gust field reaching the wing (/gust/field): the velocity at the wing's
leading edge and, because the field is frozen and convects with the stream, its profile over the
chord at that instant (w(y, t) = w_ref(t - (y - y_LE) / U)), so the aero node needs nothing else.
Both go out one step ahead: /clock t_n brings the messages of t_(n+1) (and those of t_0 first
on the first tick), since they depend on sim time alone; see :meth:`GustGeneratorNode.on_tick`.

Cost: the servo's sub-steps are one compiled kernel, the gust transfer is kept per speed and the
two messages are built from their dataclasses; :meth:`GustGeneratorNode.use_reference` switches
back to the numpy servo loop and ``msgs.make`` (benchmarks/bench_rig.py).
"""

from __future__ import annotations

import numpy as np

from flexwing_ros import assembly, msgs
from flexwing_ros.config import Config, tunnel_speed
from flexwing_ros.nodes.common import (
    CLOCK, COUPLING_QOS, GUST_FIELD, GUST_SERVO, T_CLOCK, T_FIELD, T_SERVO, node_config,
)
from flexwing_ros.transport.api import Context, Node

#: Chordwise samples of the published profile, spread over a chord with a quarter chord margin
#: either side (the deformed wing's collocation points move a little in y).
PROFILE_POINTS = 13


def gust_profile_y(cfg: Config) -> np.ndarray:
    """Stream-wise positions (y in B) where /gust/field samples the gust."""
    y_le = assembly.leading_edge_y(cfg)
    c = cfg.wing.chord
    return np.linspace(y_le - 0.25 * c, y_le + 1.25 * c, PROFILE_POINTS)


class GustGeneratorNode(Node):
    """Publishes /gust/servo and /gust/field at every /clock."""

    def __init__(self, context: Context, cfg: Config | None = None) -> None:
        super().__init__("gust_generator", context)
        self.cfg = node_config(self, cfg)
        self.generator = assembly.gust_generator(self.cfg)
        self.state = self.generator.initial_state(0.0)
        self.profile_y = gust_profile_y(self.cfg)
        self.reference = False
        self._servo_cls, self._field_cls = msgs.msg_class(T_SERVO), msgs.msg_class(T_FIELD)
        self._clock_cls = msgs.msg_class(T_CLOCK)
        self._header, self._time = msgs.msg_class("std_msgs/msg/Header"), msgs.msg_class("builtin_interfaces/msg/Time")
        self._profile_y = np.ascontiguousarray(self.profile_y, dtype=np.float64)
        self._directions: dict[tuple[float, ...], np.ndarray] = {}
        self.generator.step(self.state, self.cfg.run.dt)  # loads the servo kernel now (pure: the state is kept)
        from flexwing_ros.core.rig.gust_generator import GustStream

        # the sinusoidal built-in command in one compiled call per clock (None: the step path)
        self.stream: GustStream | None = GustStream(self.generator, self.state, self._profile_y)
        if self.stream.available:
            u0 = max(tunnel_speed(self.cfg.tunnel, 0.0) if self.cfg.tunnel is not None else 0.0, 1e-6)
            GustStream(self.generator, self.state, self._profile_y).advance(self.cfg.run.dt, u0)  # loads it (a copy)
        else:
            self.stream = None
        from flexwing_ros.core.rig.gust_generator import GustSample

        self._stream_direction = np.array(GustSample.__dataclass_fields__["direction"].default, dtype=np.float64)
        st = self.generator.settings
        self._two_pi_f, self._start, self._ref_y = 2.0 * np.pi * st.frequency_hz, st.start_time, float(st.reference_y)
        self._prepare_stream()
        self.servo_pub = self.create_publisher(T_SERVO, GUST_SERVO, COUPLING_QOS)
        self.field_pub = self.create_publisher(T_FIELD, GUST_FIELD, COUPLING_QOS)
        # The gust depends on sim time alone, so the field of step n+1 goes out with /clock t_n:
        # it is waiting at the aero node when /wing/state n+1 arrives, and the lock step's critical
        # path is structure -> aero -> structure, with the tunnel and this node beside it.
        self._dt_ns = round(self.cfg.run.dt * 1e9)
        self._steps = int(round(self.cfg.run.duration / self.cfg.run.dt))  # the tunnel's last /clock is step steps-1
        self._sent_ns = -1  # the newest stamp published
        self.create_subscription(T_CLOCK, CLOCK, self.on_tick, COUPLING_QOS)

    def _prepare_stream(self) -> None:
        """The CDR layouts of the stream's two messages (msgs.CdrLayout): each step is a copy of
        them with the changing scalars packed in and the profile written by the kernel."""
        head = self._header(stamp=self._time(sec=0, nanosec=0), frame_id="wing")
        servo = msgs.CdrLayout(T_SERVO, msgs.make(T_SERVO, header=head))
        field = msgs.CdrLayout(T_FIELD, msgs.make(T_FIELD,
            header=head, kind="sinusoidal", direction=self._stream_direction, profile_y=self._profile_y,
            profile_w=np.zeros(self._profile_y.size),
        ))
        self._servo_layout, self._field_layout = servo, field
        self._servo_splice = servo.splice(("header.stamp.sec", "header.stamp.nanosec"), (
            "commanded_angle", "blade_angle", "blade_rate", "position_limited", "rate_limited"))
        self._field_stamp = field.scalars("header.stamp.sec", "header.stamp.nanosec")
        self._field_ref = field.scalars("w_ref", "reference_y", "convection_speed")
        self._field_wave = field.scalars("frequency", "amplitude", "phase")
        self._profile_words = field.words("profile_w")

    def use_reference(self) -> None:
        """The generator's numpy reference and ``msgs.make`` (for benchmarks/bench_rig.py)."""
        from flexwing_ros.core.rig.gust_generator import GustGenerator

        g = self.generator
        self.generator = GustGenerator(g.settings, g.speed, reference=True)
        self.reference = True
        self._leave_stream()

    def _leave_stream(self) -> None:
        if self.stream is not None:
            self.state = self.stream.state()
            self.stream = None

    def on_tick(self, msg: object) -> None:
        """/clock t_n: publish t_n unless it went out ahead, then t_(n+1) ahead while the tunnel
        will send /clock t_(n+1) (the same step grid and end as the tunnel's)."""
        clock = msg.clock  # type: ignore[attr-defined]
        ns = int(clock.sec) * 1_000_000_000 + int(clock.nanosec)
        if ns > self._sent_ns:
            self.on_clock(msg)
            self._sent_ns = ns
        n = round(ns / self._dt_ns)
        ahead = round((n + 1) * self.cfg.run.dt * 1e9)  # TunnelNode's stamp of step n+1
        if round(n * self.cfg.run.dt * 1e9) == ns and n + 1 < self._steps and ahead > self._sent_ns:
            self.on_clock(self._clock_msg(ahead))
            self._sent_ns = ahead

    def _clock_msg(self, ns: int) -> object:
        return self._clock_cls(clock=self._time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000))

    def on_clock(self, msg: object) -> None:
        if self.reference:
            self.on_clock_reference(msg)
            return
        clock = msg.clock  # type: ignore[attr-defined]
        t = (int(clock.sec) * 1_000_000_000 + int(clock.nanosec)) * 1e-9  # msgs.time_to_ns(...) * 1e-9
        speed = max(tunnel_speed(self.cfg.tunnel, t) if self.cfg.tunnel is not None else 0.0, 1e-6)
        if self.stream is not None:
            field = self._field_layout.buffer()
            got = self.stream.advance(t, speed, field[self._profile_words])
            if got is not None:
                self._publish_stream(t, speed, field, *got)
                return
            self.state = self.stream.state()  # a clock not after the last: the step path, then back
        self.state, sample = self.generator.step(self.state, t, speed=speed)
        profile = self.generator.field_at(self.state, self.profile_y, speed)
        if self.stream is not None:
            self.stream.load(self.state)
        ns = round(t * 1e9)  # msgs.header(t)'s stamp
        head = self._header(stamp=self._time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id="wing")
        self.servo_pub.publish(self._servo_cls(
            header=head, commanded_angle=float(sample.commanded_angle), blade_angle=float(sample.blade_angle),
            blade_rate=float(sample.blade_rate), position_limited=bool(sample.position_limited),
            rate_limited=bool(sample.rate_limited),
        ))
        direction = self._directions.get(sample.direction)
        if direction is None:
            direction = self._directions[sample.direction] = np.array(sample.direction, dtype=np.float64)
        self.field_pub.publish(self._field_cls(
            header=head, kind=str(sample.kind), w_ref=float(sample.w_ref), reference_y=float(sample.reference_y),
            convection_speed=float(speed), direction=direction, frequency=float(sample.frequency),
            amplitude=float(sample.amplitude), phase=float(sample.phase), profile_y=self._profile_y,
            profile_w=np.ascontiguousarray(profile, dtype=np.float64),
        ))

    def _publish_stream(self, t: float, speed: float, field: np.ndarray, blade: float, pos_lim: bool, rate_lim: bool,
                        blade_rate: float, w_ref: float, delay: float, profile: np.ndarray) -> None:
        """The two messages of one GustStream step, with the sample fields GustGenerator.step computes:
        prepared messages (``field`` the /gust/field buffer the kernel wrote ``profile`` into)."""
        g = self.generator
        gain, _ = g.transfer(speed)
        ns = round(t * 1e9)  # msgs.header(t)'s stamp
        sec, nsec = ns // 1_000_000_000, ns % 1_000_000_000
        head = self._header(stamp=self._time(sec=sec, nanosec=nsec), frame_id="wing")
        commanded, speed = float(g.command(t)), float(speed)
        frequency, amplitude = float(g.settings.frequency_hz), float(gain * g._amp_rad)
        phase = float(self._two_pi_f * (t - delay - self._start))
        (p0, p1, p2), (s0, s1) = self._servo_splice
        servo = b"".join((p0, s0(sec, nsec), p1, s1(commanded, blade, blade_rate, pos_lim, rate_lim), p2))
        self.servo_pub.publish(self._servo_layout.message(servo, self._servo_cls(
            header=head, commanded_angle=commanded, blade_angle=blade, blade_rate=blade_rate,
            position_limited=pos_lim, rate_limited=rate_lim,
        )))
        at, st = self._field_stamp
        st.pack_into(field, at, sec, nsec)
        at, st = self._field_ref
        st.pack_into(field, at, w_ref, self._ref_y, speed)
        at, st = self._field_wave
        st.pack_into(field, at, frequency, amplitude, phase)
        self.field_pub.publish(self._field_layout.message(field, self._field_cls(
            header=head, kind="sinusoidal", w_ref=w_ref, reference_y=self._ref_y, convection_speed=speed,
            direction=self._stream_direction, frequency=frequency, amplitude=amplitude, phase=phase,
            profile_y=self._profile_y, profile_w=profile,
        )))

    def on_clock_reference(self, msg: object) -> None:
        """:meth:`on_clock` with ``msgs.make``."""
        t = msgs.time_to_ns(msg.clock) * 1e-9  # type: ignore[attr-defined]
        speed = max(tunnel_speed(self.cfg.tunnel, t) if self.cfg.tunnel is not None else 0.0, 1e-6)
        self.state, sample = self.generator.step(self.state, t, speed=speed)
        # the frozen field over the chord now: w(y, t) = w_ref(t - (y - y_LE) / U)
        profile = self.generator.field_at(self.state, self.profile_y, speed)
        head = msgs.header(t, "wing")
        self.servo_pub.publish(msgs.make(
            T_SERVO, header=head, commanded_angle=sample.commanded_angle, blade_angle=sample.blade_angle,
            blade_rate=sample.blade_rate, position_limited=sample.position_limited, rate_limited=sample.rate_limited,
        ))
        self.field_pub.publish(msgs.make(
            T_FIELD, header=head, kind=sample.kind, w_ref=sample.w_ref, reference_y=sample.reference_y,
            convection_speed=speed, direction=list(sample.direction), frequency=sample.frequency,
            amplitude=float(sample.amplitude), phase=sample.phase, profile_y=self.profile_y, profile_w=profile,
        ))


def main() -> int:
    """``ros2 run flexwing_ros flexwing_gust_generator --ros-args -p config:=CONFIG``."""
    from flexwing_ros.nodes.common import console_main

    return console_main(GustGeneratorNode)
