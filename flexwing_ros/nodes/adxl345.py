"""The ADXL345 node: the accelerometer at about two-thirds span.

From each /wing/state it evaluates the exact kinematics of the constant-strain element under the
sensor (positions, rotations, velocities and accelerations from strains, strain rates and strain
accelerations), forms the specific force in the sensor frame (gravity and rotational terms
included), runs the ADXL345 model (anti-alias filter, sampling at its output data rate,
quantization, saturation, noise) and publishes /sensors/adxl345/raw (counts) and
/sensors/adxl345/imu (sensor_msgs/Imu, m/s^2) for every sample.

Cost: the kinematics come from the nodal state the message carries (the exact helix of the
element from its start node, one compiled kernel, no beam recursion) and the messages are built
from their dataclasses with the constant sub-messages made once; :meth:`Adxl345Node.use_reference`
switches back to the beam recursion and ``msgs.make`` (benchmarks/bench_rig.py).
"""

from __future__ import annotations

import numpy as np

from flexwing_ros import assembly, msgs
from flexwing_ros.config import Config
from flexwing_ros.nodes.common import (
    ADXL_IMU, ADXL_RAW, COUPLING_QOS, SENSOR_QOS, T_ADXL, T_IMU, T_STATE, WING_STATE, node_config,
)
from flexwing_ros.convert import beam_state_of
from flexwing_ros.transport.api import Context, Node


class Adxl345Node(Node):
    """Publishes /sensors/adxl345/raw and /imu from /wing/state."""

    def __init__(self, context: Context, cfg: Config | None = None) -> None:
        super().__init__("adxl345", context)
        from flexwing_ros.assembly import structural_model
        from flexwing_ros.core.rig.adxl345 import specific_force

        self._specific_force = specific_force
        self.cfg = node_config(self, cfg)
        self.beam = structural_model(self.cfg).beam
        self.sensor = assembly.adxl345(self.cfg)
        self.settings = self.sensor.settings
        self.s = np.array([self.settings.station * self.cfg.wing.span])
        self.gravity = np.asarray(self.cfg.wing.gravity, dtype=float)
        self.state = None
        self.previous: tuple[float, np.ndarray] | None = None
        from flexwing_ros.core.rig.adxl345 import StationForce

        e, sigma = self.beam.locate(self.s)
        self.station = StationForce(int(e[0]), float(sigma[0]), self.beam.sections.initial_curvature[int(e[0])],
                                    self.sensor.offset_G, self.gravity, self.sensor.C_GS)
        self.reference = False
        # constant parts of the two messages, typed as msgs.make types them, shared by every message
        self._raw_cls, self._imu_cls = msgs.msg_class(T_ADXL), msgs.msg_class(T_IMU)
        self._header, self._time = msgs.msg_class("std_msgs/msg/Header"), msgs.msg_class("builtin_interfaces/msg/Time")
        self._vec3 = msgs.msg_class("geometry_msgs/msg/Vector3")
        self._orientation = msgs.make("geometry_msgs/msg/Quaternion")
        self._angular_velocity = msgs.make("geometry_msgs/msg/Vector3")
        self._no_estimate = np.array([-1.0] + [0.0] * 8)  # no orientation estimate, no gyroscope (REP 145)
        noise = np.asarray(self.settings.noise_mg) * 9.80665e-3
        self._acc_cov = np.ascontiguousarray(np.diag(noise**2).ravel(), dtype=np.float64)
        st = self.settings
        self._range, self._full, self._odr = int(st.range_g), bool(st.full_resolution), float(st.odr_hz)
        self._scale = float(self.sensor.scale)
        # load (or compile) the kernels now, not inside the first callback; both calls are pure
        n = self.beam.n_elements
        z6, z3, z4 = np.zeros(6 * n), np.zeros(3 * (n + 1)), np.tile([0.0, 0.0, 0.0, 1.0], n + 1)
        self.station(z6, z6, z6, z3, z4, z3, z3, z3)
        self.sensor.convert(0, 0.0, np.zeros(3), np.zeros(3))
        from flexwing_ros.core.rig.adxl345 import Adxl345Stream

        # one compiled call per state (the station force and every sample of the step), when available
        self.stream = Adxl345Stream(self.sensor, self.station)
        if self.stream.available:
            Adxl345Stream(self.sensor, self.station).feed(0.0, z6, z6, z6, z3, z4, z3, z3, z3)  # loads it (a scratch copy)
            ro = [a.copy() for a in (z6, z3, z4)]
            for a in ro:
                a.flags.writeable = False  # and its variant for read-only arrays (messages decoded on dds)
            Adxl345Stream(self.sensor, self.station).feed(0.0, ro[0], ro[0], ro[0], ro[1], ro[2], ro[1], ro[1], ro[1])
        else:
            self.stream = None
        # the two messages' CDR prepared once (msgs.CdrLayout): a sample's bytes are the constant
        # pieces joined with its stamp, counts, flags and acceleration packed between them
        head = self._header(stamp=self._time(sec=0, nanosec=0), frame_id="adxl345")
        raw = msgs.CdrLayout(T_ADXL, msgs.make(
            T_ADXL, header=head, range_g=self._range, full_resolution=self._full, odr=self._odr, scale=self._scale))
        imu = msgs.CdrLayout(T_IMU, self._imu_cls(
            header=head, orientation=self._orientation, orientation_covariance=self._no_estimate,
            angular_velocity=self._angular_velocity, angular_velocity_covariance=self._no_estimate,
            linear_acceleration=self._vec3(x=0.0, y=0.0, z=0.0), linear_acceleration_covariance=self._acc_cov,
        ))
        self._raw_layout, self._imu_layout = raw, imu
        stamp = ("header.stamp.sec", "header.stamp.nanosec")
        self._raw_splice = raw.splice(stamp, ("x", "y", "z"), ("saturated",))
        self._imu_splice = imu.splice(stamp, ("linear_acceleration.x", "linear_acceleration.y", "linear_acceleration.z"))
        self.raw_pub = self.create_publisher(T_ADXL, ADXL_RAW, SENSOR_QOS)
        self.imu_pub = self.create_publisher(T_IMU, ADXL_IMU, SENSOR_QOS)
        self.create_subscription(T_STATE, WING_STATE, self.on_state, COUPLING_QOS)

    def use_reference(self) -> None:
        """Run the beam recursion, the sensor's numpy reference and ``msgs.make`` (as before the
        compiled path; for benchmarks/bench_rig.py)."""
        from flexwing_ros.core.rig.adxl345 import Adxl345

        self.sensor = Adxl345(self.settings, reference=True)
        self.reference = True
        self._leave_stream()

    def _leave_stream(self) -> None:
        """Continue on the step path from where the one-call stream is."""
        if self.stream is not None:
            held = self.stream.state()
            if held is not None:
                self.state, self.previous = held
            self.stream = None

    def on_state(self, msg: object) -> None:
        if self.reference:
            self.on_state_reference(msg)
            return
        stamp = msg.header.stamp  # type: ignore[attr-defined]
        t = (int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)) / 1e9  # msgs.stamp_seconds
        if self.stream is not None:
            got = self.stream.feed(t, msg.strains, msg.strain_rates, msg.strain_accelerations, msg.positions,  # type: ignore[attr-defined]
                                   msg.orientations, msg.angular_velocities, msg.accelerations,  # type: ignore[attr-defined]
                                   msg.angular_accelerations)  # type: ignore[attr-defined]
            if got is not None:
                n, stamps, _, counts, accel, saturated = got
                for k in range(n):
                    self._publish_sample(float(stamps[k]), counts[k].tolist(), accel[k].tolist(), saturated[k])
                return
            self._leave_stream()  # sample indices past the kernel's range: the step path
        f_S = self.station(msg.strains, msg.strain_rates, msg.strain_accelerations, msg.positions,  # type: ignore[attr-defined]
                           msg.orientations, msg.angular_velocities, msg.accelerations,  # type: ignore[attr-defined]
                           msg.angular_accelerations)  # type: ignore[attr-defined]
        self._sample(t, f_S)

    def on_state_reference(self, msg: object) -> None:
        """:meth:`on_state` through the beam recursion (the reference)."""
        st = beam_state_of(self.beam, msg)
        k = self.beam.kinematics_at(st.q, st.qd, st.qdd, self.s)
        _, f_S = self._specific_force(k.positions[0], k.rotations[0], k.accelerations[0], k.angular_velocities[0],
                                      k.angular_accelerations[0], self.sensor.offset_G, self.gravity,
                                      self.sensor.C_GS)
        self._sample(st.t, f_S)

    def _sample(self, t: float, f_S: np.ndarray) -> None:
        if self.state is None:
            self.state = self.sensor.initial_state(t, f_S)
            self.previous = (t, f_S)
        t0, f0 = self.previous
        # sample on the sensor's own ODR grid: the specific force between two structural states is
        # interpolated linearly to each output instant (the filter runs on that finer stream)
        while self.state.next_time <= t + 1e-12:
            tk = self.state.next_time
            w = 0.0 if t <= t0 else (tk - t0) / (t - t0)
            self.state, sample = self.sensor.step(self.state, tk, f0 + w * (f_S - f0))
            if sample is not None:
                self._publish(sample)
        self.state, sample = self.sensor.step(self.state, t, f_S)  # the filter up to the state time
        if sample is not None:
            self._publish(sample)
        self.previous = (t, f_S)

    def _publish(self, sample: object) -> None:
        if self.reference:
            self._publish_reference(sample)
            return
        self._publish_sample(sample.stamp, sample.counts.tolist(), sample.accel.tolist(), sample.saturated)  # type: ignore[attr-defined]

    def _publish_sample(self, stamp: float, c: list[int], a: list[float], saturated: np.ndarray) -> None:
        ns = round(stamp * 1e9)  # msgs.time_msg's rounding
        sec, nsec = ns // 1_000_000_000, ns % 1_000_000_000
        head = self._header(stamp=self._time(sec=sec, nanosec=nsec), frame_id="adxl345")
        x, y, z = c
        (p0, p1, p2, p3), (s0, s1, s2) = self._raw_splice
        sx, sy, sz = saturated.tolist()
        self.raw_pub.publish(self._raw_layout.message(
            b"".join((p0, s0(sec, nsec), p1, s1(x, y, z), p2, s2(sx, sy, sz), p3)),
            self._raw_cls(header=head, x=x, y=y, z=z, range_g=self._range, full_resolution=self._full, odr=self._odr,
                          scale=self._scale, saturated=saturated),
        ))
        ax, ay, az = a
        (p0, p1, p2), (s0, s1) = self._imu_splice
        self.imu_pub.publish(self._imu_layout.message(
            b"".join((p0, s0(sec, nsec), p1, s1(ax, ay, az), p2)),
            self._imu_cls(header=head, orientation=self._orientation, orientation_covariance=self._no_estimate,
                          angular_velocity=self._angular_velocity, angular_velocity_covariance=self._no_estimate,
                          linear_acceleration=self._vec3(x=ax, y=ay, z=az),
                          linear_acceleration_covariance=self._acc_cov),
        ))

    def _publish_reference(self, sample: object) -> None:
        head = msgs.header(sample.stamp, "adxl345")  # type: ignore[attr-defined]
        counts = np.asarray(sample.counts)  # type: ignore[attr-defined]
        self.raw_pub.publish(msgs.make(
            T_ADXL, header=head, x=int(counts[0]), y=int(counts[1]), z=int(counts[2]), range_g=sample.range_g,
            full_resolution=sample.full_resolution, odr=sample.odr_hz, scale=sample.scale, saturated=sample.saturated,
        ))
        noise = np.asarray(self.settings.noise_mg) * 9.80665e-3
        acc = sample.accel  # type: ignore[attr-defined]
        self.imu_pub.publish(msgs.make(
            T_IMU, header=head,
            orientation_covariance=np.array([-1.0] + [0.0] * 8),  # no orientation estimate (REP 145)
            angular_velocity_covariance=np.array([-1.0] + [0.0] * 8),  # no gyroscope
            linear_acceleration=msgs.make("geometry_msgs/msg/Vector3", x=acc[0], y=acc[1], z=acc[2]),
            linear_acceleration_covariance=np.diag(noise**2).ravel(),
        ))

def main() -> int:
    """``ros2 run flexwing_ros flexwing_adxl345 --ros-args -p config:=CONFIG``."""
    from flexwing_ros.nodes.common import console_main

    return console_main(Adxl345Node)
