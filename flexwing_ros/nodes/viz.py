"""The viz node: the wing in 3-D for Foxglove and RViz (/tf_static, /tf, /wing/markers).

Every output is drawn from one input message and carries that message's stamp, so a bag holds
the same /wing/markers messages at the same stamps on every transport. Three inputs feed the one
topic, so on dds the order of its messages is the order those inputs reach the node (a state's and
a lattice's markers share a stamp; bag readers order by stamp):

- at start, /tf_static: ``tunnel`` (the viewer's frame: Z up against gravity, the stream along
  +X) -> ``wing`` (frame B, the frame of every message) -> ``wing_root`` (the root section, pitched
  by the root angle of attack);
- on every ``viz_interval``-th /wing/state: /tf ``wing_root`` -> ``wing_tip`` (the tip section),
  ``wing`` -> ``adxl345`` (the sensor's axes: its section's frame turned by its mounting rotation)
  and ``wing`` -> ``fbg_<i>`` (grating i of /sensors/fbg's ``grating_ids``, on its spar face); /wing/markers: the spar
  (LINE_STRIP, ns ``spar``) and a text (ns ``text``) with speed, sim time and tip deflection;
- on each /aero/lattice (the aero node publishes it on the same steps): the deformed lifting
  surface (TRIANGLE_LIST coloured by delta-p, blue - white - red saturating at +-2 q, ns
  ``surface``) and the gust at the leading edge (one ARROW per lattice point, ns ``gust``);
- on the first /sdt/shape of each frame period (on its own stamps): the SDT's reconstructed spar
  (LINE_STRIP in orange, ns ``sdt``).

The geometry is ``flexwing_ros.core.scene``; this node only makes messages of it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from flexwing_ros import msgs
from flexwing_ros.config import Config, tunnel_speed, viz_interval
from flexwing_ros.convert import rotation_matrices
from flexwing_ros.core import scene
from flexwing_ros.nodes.common import (
    AERO_LATTICE, COUPLING_QOS, MARKERS, SDT_SHAPE, SENSOR_QOS, T_LATTICE, T_MARKERS, T_SHAPE, T_STATE, T_TF, TF,
    TF_STATIC, TF_STATIC_QOS, WING_STATE, node_config,
)
from flexwing_ros.transport.api import Context, Node

# visualization_msgs/Marker types and action
ARROW, LINE_STRIP, TEXT_VIEW_FACING, TRIANGLE_LIST, ADD = 0, 4, 9, 11, 0
#: m of arrow per m/s of gust
GUST_ARROW_SCALE = 0.1
#: m, the arrows' shaft diameter, head diameter and head length
GUST_ARROW_SIZE = (0.002, 0.005, 0.006)
#: |delta p| / q at which the surface colour saturates
DELTA_P_SATURATION = 2.0
SPAR_COLOR = (0.15, 0.15, 0.15, 1.0)
SDT_COLOR = (1.0, 0.55, 0.0, 1.0)
GUST_COLOR = (0.1, 0.6, 0.1, 1.0)
TEXT_COLOR = (1.0, 1.0, 1.0, 1.0)

_COLOR = msgs.msg_class("std_msgs/msg/ColorRGBA")
_MARKER = msgs.builder("visualization_msgs/msg/Marker")


# Points and colours go into the markers as msgs.RecordArray: a sequence of the messages held as
# one array, which the serializer writes in one go (a frame's few hundred vertices as Point
# objects cost more than the rest of the frame; the bytes are the same).
def points(xyz: np.ndarray) -> msgs.RecordArray:
    """geometry_msgs/Point of every row of an (n, 3) array."""
    return msgs.RecordArray("geometry_msgs/msg/Point", xyz)


def colors(rgba: np.ndarray) -> msgs.RecordArray:
    """std_msgs/ColorRGBA of every row of an (n, 4) array."""
    return msgs.RecordArray("std_msgs/msg/ColorRGBA", rgba)


#: levels of the delta-p colour scale: a frame's colours are taken from a prebuilt table,
#: 1/128 of the scale apart (float32, as ColorRGBA carries them)
COLOR_LEVELS = 257
_PALETTE = scene.diverging_colors(np.linspace(-1.0, 1.0, COLOR_LEVELS), 1.0).astype(np.float32)


def palette_colors(values: np.ndarray, limit: float, repeat: int = 1) -> msgs.RecordArray:
    """ColorRGBA of ``values`` on the diverging scale (:func:`scene.diverging_colors`, rounded to
    one of COLOR_LEVELS), each repeated ``repeat`` times."""
    x = np.asarray(values, dtype=float).ravel() / limit if limit > 0.0 else np.zeros(np.size(values))
    index = np.rint((np.clip(x, -1.0, 1.0) + 1.0) * (0.5 * (COLOR_LEVELS - 1))).astype(np.intp)
    return colors(_PALETTE[np.repeat(index, repeat)])


def _pose(position: Any = (0.0, 0.0, 0.0), q: Any = (0.0, 0.0, 0.0, 1.0)) -> Any:
    return msgs.make("geometry_msgs/msg/Pose", position=msgs.make("geometry_msgs/msg/Point", x=position[0],
                                                                      y=position[1], z=position[2]),
                     orientation=msgs.make("geometry_msgs/msg/Quaternion", x=q[0], y=q[1], z=q[2], w=q[3]))


def _vector(v: Any) -> Any:
    return msgs.make("geometry_msgs/msg/Vector3", x=v[0], y=v[1], z=v[2])


# The parts every marker shares, built once (messages are read-only once built): building a
# Marker's empty texture, mesh and lifetime anew for each of a frame's markers costs more than
# its points.
_SHARED = {name: msgs.make(t) for name, t in (("lifetime", "builtin_interfaces/msg/Duration"),
                                               ("texture", "sensor_msgs/msg/CompressedImage"),
                                               ("mesh_file", "visualization_msgs/msg/MeshFile"))}
_ORIGIN = _pose()


def marker(head: Any, ns: str, kind: int, *, mid: int = 0, scale: Any = (1.0, 1.0, 1.0),
           color: Any = (1.0, 1.0, 1.0, 1.0), pts: list[Any] | None = None, cols: list[Any] | None = None,
           text: str = "", pose: Any = None) -> Any:
    """A visualization_msgs/Marker (ADD) with the header ``head`` of the state it draws
    (``scale`` and ``color``: tuples, or prebuilt Vector3 and ColorRGBA to share)."""
    return _MARKER(
        header=head, ns=ns, id=mid, type=kind, action=ADD, pose=pose if pose is not None else _ORIGIN,
        scale=_vector(scale) if isinstance(scale, tuple) else scale,
        color=_COLOR(*color) if isinstance(color, tuple) else color,
        points=pts if pts is not None else [], colors=cols if cols is not None else [],
        text=text, uv_coordinates=[], **_SHARED,
    )


_VEC3 = msgs.msg_class("geometry_msgs/msg/Vector3")
_QUAT = msgs.msg_class("geometry_msgs/msg/Quaternion")
_TF = msgs.msg_class("geometry_msgs/msg/Transform")
_TF_STAMPED = msgs.msg_class("geometry_msgs/msg/TransformStamped")
_HEADER = msgs.msg_class("std_msgs/msg/Header")


def transform(head: Any, child: str, p: np.ndarray, C: np.ndarray) -> Any:
    """geometry_msgs/TransformStamped: ``child`` at position ``p`` with axes ``C`` in the header's frame."""
    return transform_q(head, child, p, scene.quaternion(C))


def transform_q(head: Any, child: str, p: Any, q: Any) -> Any:
    """:func:`transform` with the axes given as a unit quaternion [x, y, z, w]."""
    x, y, z, w = np.asarray(q, dtype=float).tolist()
    px, py, pz = np.asarray(p, dtype=float).tolist()
    return _TF_STAMPED(head, child, _TF(_VEC3(px, py, pz), _QUAT(x, y, z, w)))


def _head(stamp: Any, frame: str) -> Any:
    return _HEADER(stamp, frame)


class VizNode(Node):
    """Publishes /tf_static, /tf and /wing/markers from /wing/state, /aero/lattice and /sdt/shape."""

    def __init__(self, context: Context, cfg: Config | None = None) -> None:
        super().__init__("viz", context)
        from flexwing_ros import assembly
        from flexwing_ros.assembly.structure import root_rotation

        self.cfg = cfg = node_config(self, cfg)
        self.enabled = cfg.viz.enabled  # false: a node started anyway (ros2 launch) publishes nothing
        self.every = viz_interval(cfg.viz, cfg.run.dt)
        self.period_ns = round(self.every * cfg.run.dt * 1e9)
        self.C_root = root_rotation(cfg.wing.root_alpha_deg)
        beam = assembly.build_structure(cfg.wing).beam
        rest = beam.kinematics(np.zeros(beam.n_dof))
        self.rest = np.asarray(rest.positions, dtype=float)  # the undeformed elastic axis, for the SDT
        self.fractions = np.linspace(0.0, 1.0, beam.n_elements + 1)  # the beam's elements are equal
        adxl = assembly.adxl345(cfg) if cfg.sensors is not None and cfg.sensors.adxl345 is not None else None
        fbg = assembly.fbg_interrogator(cfg) if cfg.sensors is not None and cfg.sensors.fbg is not None else None
        # the instrument frames of /tf: their stations, offsets and mounting, fixed for the run,
        # so that a frame computes them all in a few array operations
        names, stations, offsets, mounts = [], [], [], []
        if adxl is not None:
            names.append("adxl345")
            stations.append(adxl.settings.station)
            offsets.append(adxl.offset_G)
            mounts.append(scene.quaternion(adxl.C_GS))
        if fbg is not None:
            lay = fbg.layout
            for i, (st, y, z) in enumerate(zip(lay.stations, lay.y_face, lay.z_face)):
                names.append(f"fbg_{i}")
                stations.append(float(st))
                offsets.append((0.0, y, z))
                mounts.append((0.0, 0.0, 0.0, 1.0))
        self.frame_names = names
        self.frame_k, self.frame_tau = scene.station_weights(self.fractions, np.asarray(stations, dtype=float))
        self.frame_offsets = np.asarray(offsets, dtype=float).reshape(-1, 3)
        self.frame_mounts = np.array([scene.quaternion_right(m) for m in mounts]).reshape(-1, 4, 4)  # q -> q m
        self.root_inv = scene.quaternion_left(scene.quaternion(self.C_root.T))  # q -> C_root^T q
        self._sdt_frame = -1
        if not self.enabled:
            return
        self.tf_pub = self.create_publisher(T_TF, TF, COUPLING_QOS)
        self.static_pub = self.create_publisher(T_TF, TF_STATIC, TF_STATIC_QOS)
        self.markers_pub = self.create_publisher(T_MARKERS, MARKERS, COUPLING_QOS)
        self.create_subscription(T_STATE, WING_STATE, self.on_state, COUPLING_QOS)
        if cfg.aero is not None:
            self.create_subscription(T_LATTICE, AERO_LATTICE, self.on_lattice, COUPLING_QOS)
        if fbg is not None:
            self.create_subscription(T_SHAPE, SDT_SHAPE, self.on_shape, SENSOR_QOS)

    def start(self) -> None:
        if not self.enabled:
            return
        zero = msgs.time_msg(0.0)
        C_TB = scene.view_rotation(np.asarray(self.cfg.wing.gravity, dtype=float))
        self.static_pub.publish(msgs.make(T_TF, transforms=[
            transform(_head(zero, "tunnel"), "wing", np.zeros(3), C_TB),
            transform(_head(zero, "wing"), "wing_root", np.zeros(3), self.C_root),
        ]))

    def on_state(self, msg: Any) -> None:
        if int(msg.step) % self.every:
            return
        stamp = msg.header.stamp
        pos = np.asarray(msg.positions, dtype=float).reshape(-1, 3)
        quat = np.asarray(msg.orientations, dtype=float).reshape(-1, 4)  # each node's C_BG
        wing = _head(stamp, "wing")
        tip = scene.unit_quaternions(self.root_inv @ quat[-1])
        tfs = [transform_q(_head(stamp, "wing_root"), "wing_tip", self.C_root.T @ pos[-1], tip)]
        if self.frame_names:
            p, q = scene.station_quaternions(pos, quat, self.frame_k, self.frame_tau)
            C = rotation_matrices(q)
            at = p + np.einsum("nij,nj->ni", C, self.frame_offsets)
            axes = scene.unit_quaternions(np.einsum("nij,nj->ni", self.frame_mounts, q))  # C_BG C_GS
            tfs += [transform_q(wing, name, at[i], axes[i]) for i, name in enumerate(self.frame_names)]
        self.tf_pub.publish(msgs.make(T_TF, transforms=tfs))
        t = msgs.stamp_seconds(stamp)
        speed = tunnel_speed(self.cfg.tunnel, t) if self.cfg.tunnel is not None else 0.0
        tip = pos[-1] - self.rest[-1]
        text = f"{speed:.1f} m/s   t = {t:.3f} s   tip Uz = {tip[2] * 1e3:+.1f} mm"
        chord = self.cfg.wing.chord
        self.markers_pub.publish(msgs.make(T_MARKERS, markers=[
            marker(wing, "spar", LINE_STRIP, scale=(0.004, 0.0, 0.0), color=SPAR_COLOR, pts=points(pos)),
            marker(_head(stamp, "wing_tip"), "text", TEXT_VIEW_FACING, scale=(0.0, 0.0, 0.3 * chord),
                   color=TEXT_COLOR, text=text, pose=_pose((0.0, 0.0, 0.5 * chord))),
        ]))

    def on_lattice(self, msg: Any) -> None:
        m, s = int(msg.chordwise_panels), int(msg.spanwise_panels)
        grid = np.asarray(msg.grid, dtype=float).reshape(m + 1, s + 1, 3)
        limit = DELTA_P_SATURATION * float(msg.dynamic_pressure)
        wing = _head(msg.header.stamp, "wing")
        # each panel's two triangles in its colour (scene.surface_colors, from a palette)
        surface = marker(wing, "surface", TRIANGLE_LIST, pts=points(scene.surface_triangles(grid)),
                         cols=palette_colors(np.asarray(msg.delta_p, dtype=float), limit, repeat=6))
        direction = np.asarray(msg.gust_direction, dtype=float)
        lead = grid[0]
        ends = points(np.stack((lead, lead + GUST_ARROW_SCALE * np.outer(np.asarray(msg.gust_w, dtype=float),
                                                                        direction)), axis=1))
        scale, color = _vector(GUST_ARROW_SIZE), _COLOR(*GUST_COLOR)
        arrows = [marker(wing, "gust", ARROW, mid=j, scale=scale, color=color, pts=ends[2 * j:2 * j + 2])
                  for j in range(lead.shape[0])]  # slices of a RecordArray: views, no objects
        self.markers_pub.publish(msgs.make(T_MARKERS, markers=[surface, *arrows]))

    def on_shape(self, msg: Any) -> None:
        frame = msgs.time_to_ns(msg.header.stamp) // self.period_ns
        if frame <= self._sdt_frame:  # one reconstruction per frame period, chosen by its stamp
            return
        self._sdt_frame = frame
        stations = np.asarray(msg.stations, dtype=float)
        rest = np.column_stack([np.interp(stations, self.fractions, self.rest[:, i]) for i in range(3)])
        shape = rest + np.asarray(msg.displacements, dtype=float).reshape(-1, 3)
        self.markers_pub.publish(msgs.make(T_MARKERS, markers=[
            marker(_head(msg.header.stamp, "wing"), "sdt", LINE_STRIP, scale=(0.004, 0.0, 0.0), color=SDT_COLOR,
                   pts=points(shape)),
        ]))


def main() -> int:
    """``ros2 run flexwing_ros flexwing_viz --ros-args -p config:=CONFIG``."""
    from flexwing_ros.nodes.common import console_main

    return console_main(VizNode)
