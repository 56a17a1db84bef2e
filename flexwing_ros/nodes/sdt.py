"""The SDT node: the wing's shape rebuilt from FBG strains alone.

On each /sensors/fbg scan it runs the strain-displacement transformation and publishes the shape at
the output stations (/sdt/shape) and the tip position (/sdt/tip, geometry_msgs/PointStamped in the
wing frame, for RViz and Foxglove).

Cost: with every grating present the reconstruction is one compiled kernel and the two messages
are built from their dataclasses; :meth:`SdtNode.use_reference` switches back to the vectorized
numpy path and ``msgs.make`` (benchmarks/bench_rig.py).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from flexwing_ros import assembly, msgs
from flexwing_ros.config import Config
from flexwing_ros.nodes.common import FBG, SDT_SHAPE, SDT_TIP, SENSOR_QOS, T_FBG, T_POINT, T_SHAPE, node_config
from flexwing_ros.transport.api import Context, Node


class SdtNode(Node):
    """Publishes /sdt/shape and /sdt/tip from /sensors/fbg."""

    def __init__(self, context: Context, cfg: Config | None = None) -> None:
        super().__init__("sdt", context)
        self.cfg = node_config(self, cfg)
        method = self.declare_parameter("method", self.cfg.sdt.method if self.cfg.sdt else "curvature").value
        if self.cfg.sdt is not None and method != self.cfg.sdt.method:
            self.cfg = replace(self.cfg, sdt=replace(self.cfg.sdt, method=str(method)))
        self.sensing = assembly.shape_sensing(self.cfg)
        self.reference = False
        self._shape_cls, self._point_msg = msgs.msg_class(T_SHAPE), msgs.msg_class(T_POINT)
        self._point = msgs.msg_class("geometry_msgs/msg/Point")
        self._header, self._time = msgs.msg_class("std_msgs/msg/Header"), msgs.msg_class("builtin_interfaces/msg/Time")
        self._stations = np.ascontiguousarray(self.sensing.out, dtype=np.float64)
        self._method = str(self.sensing.settings.method)
        self.sensing.reconstruct(np.zeros(self.sensing.stations.size))  # loads the kernels now (pure calls)
        z = np.zeros(self.sensing.stations.size)
        self.sensing.reconstruct_flat(z)
        z.flags.writeable = False  # and the variant for read-only arrays (messages decoded on dds)
        self.sensing.reconstruct_flat(z)
        # the two messages' CDR prepared once (msgs.CdrLayout): the kernel writes the shape into
        # a copy of the first, the stamp and tip are packed into copies of both
        head = self._header(stamp=self._time(sec=0, nanosec=0), frame_id="wing")
        k = self._stations.size
        self._shape_layout = msgs.CdrLayout(T_SHAPE, msgs.make(
            T_SHAPE, header=head, method=self._method, stations=self._stations, displacements=np.zeros(3 * k),
            slopes=np.zeros(2 * k), curvatures=np.zeros(2 * k)))
        self._tip_layout = msgs.CdrLayout(T_POINT, msgs.make(T_POINT, header=head))
        self._shape_stamp = self._shape_layout.scalars("header.stamp.sec", "header.stamp.nanosec")
        self._shape_words = tuple(self._shape_layout.words(f) for f in ("displacements", "slopes", "curvatures"))
        self._tip_splice = self._tip_layout.splice(("header.stamp.sec", "header.stamp.nanosec"),
                                                   ("point.x", "point.y", "point.z"))
        self.shape_pub = self.create_publisher(T_SHAPE, SDT_SHAPE, SENSOR_QOS)
        self.tip_pub = self.create_publisher(T_POINT, SDT_TIP, SENSOR_QOS)
        self.create_subscription(T_FBG, FBG, self.on_scan, SENSOR_QOS)

    def use_reference(self) -> None:
        """The vectorized numpy reconstruction and ``msgs.make`` (for benchmarks/bench_rig.py)."""
        self.sensing.reference = True
        self.reference = True

    def on_scan(self, msg: object) -> None:
        if self.reference:
            self.on_scan_reference(msg)
            return
        strains = msg.strains  # type: ignore[attr-defined]
        if type(strains) is not np.ndarray or strains.dtype != np.float64:
            strains = np.asarray(strains, dtype=np.float64)  # e.g. rclpy's array.array
        shape = self._shape_layout.buffer()
        words = self._shape_words
        got = self.sensing.reconstruct_flat(strains, (shape[words[0]], shape[words[1]], shape[words[2]]))  # one compiled call
        if got is None:
            self.on_scan_reference(msg)  # dropouts: the fit is rebuilt for the gratings present
            return
        disp, slopes, curv, tip = got
        stamp = msg.header.stamp  # type: ignore[attr-defined]
        sec, nsec = int(stamp.sec), int(stamp.nanosec)
        head = self._header(stamp=self._time(sec=sec, nanosec=nsec), frame_id="wing")
        at, st = self._shape_stamp
        st.pack_into(shape, at, sec, nsec)
        self.shape_pub.publish(self._shape_layout.message(shape, self._shape_cls(
            header=head, method=self._method, stations=self._stations, displacements=disp, slopes=slopes,
            curvatures=curv,
        )))
        x, y, z = tip.tolist()
        (p0, p1, p2), (s0, s1) = self._tip_splice
        point = b"".join((p0, s0(sec, nsec), p1, s1(x, y, z), p2))
        self.tip_pub.publish(self._tip_layout.message(point, self._point_msg(header=head, point=self._point(x=x, y=y, z=z))))

    def on_scan_reference(self, msg: object) -> None:
        """:meth:`on_scan` with ``msgs.make`` (and the reconstruction the sensing object runs)."""
        t = msgs.stamp_seconds(msg.header.stamp)  # type: ignore[attr-defined]
        strains = np.asarray(msg.strains, dtype=float)  # type: ignore[attr-defined]
        shape = self.sensing.reconstruct(strains)
        if not np.any(np.isfinite(strains)):
            # every grating dropped out: no shape to report, say so with NaN rather than a flat wing
            shape = replace(shape, positions=np.full_like(shape.positions, np.nan),
                            displacements=np.full_like(shape.displacements, np.nan),
                            slopes=np.full_like(shape.slopes, np.nan), curvatures=np.full_like(shape.curvatures, np.nan))
        head = msgs.header(t, "wing")
        self.shape_pub.publish(msgs.make(
            T_SHAPE, header=head, method=shape.method, stations=shape.stations,
            displacements=shape.displacements, slopes=shape.slopes, curvatures=shape.curvatures,
        ))
        tip = shape.positions[-1]
        self.tip_pub.publish(msgs.make(
            T_POINT, header=head, point=msgs.make("geometry_msgs/msg/Point", x=tip[0], y=tip[1], z=tip[2]),
        ))


def main() -> int:
    """``ros2 run flexwing_ros flexwing_sdt --ros-args -p config:=CONFIG``."""
    from flexwing_ros.nodes.common import console_main

    return console_main(SdtNode)
