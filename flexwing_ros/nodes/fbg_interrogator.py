"""The FBG interrogator node: Bragg wavelengths and strains of the gratings on the spar.

It samples /wing/state (sample-and-hold of the structural state at each scan time) at the
interrogator's rate and publishes /sensors/fbg. Noise is seeded per scan, so a run is reproducible
bit for bit whatever the transport.

Cost: the scan is built from the FbgScan dataclass directly, with its constant fields (ids,
stations, faces, nominal wavelengths) made once; :meth:`FbgInterrogatorNode.use_reference` switches
back to the generic ``msgs.make`` and the interrogator's numpy reference (benchmarks/bench_rig.py).
"""

from __future__ import annotations

import numpy as np

from flexwing_ros import assembly, msgs
from flexwing_ros.config import Config
from flexwing_ros.core.rig.fbg import FbgState
from flexwing_ros.nodes.common import COUPLING_QOS, FBG, SENSOR_QOS, T_FBG, T_STATE, WING_STATE, node_config
from flexwing_ros.transport.api import Context, Node


class FbgInterrogatorNode(Node):
    """Publishes /sensors/fbg from /wing/state."""

    def __init__(self, context: Context, cfg: Config | None = None) -> None:
        super().__init__("fbg_interrogator", context)
        self.cfg = node_config(self, cfg)
        self.interrogator = assembly.fbg_interrogator(self.cfg)
        self.state = self.interrogator.initial_state(0.0)
        from flexwing_ros.assembly import structural_model

        self.s_edges = structural_model(self.cfg).beam.sections.node_arc_lengths
        # build the strain map and load the kernels now, not inside the first callback (pure calls)
        self.interrogator.measure(0, 0.0, self.interrogator.surface_strains(np.zeros((self.s_edges.size - 1, 6)), self.s_edges))
        self.previous: tuple[float, np.ndarray] | None = None
        self.reference = False
        lay = self.interrogator.layout
        # the scan's constant fields, typed as msgs.make would type them, shared by every message
        self._cls = msgs.msg_class(T_FBG)
        self._header = msgs.msg_class("std_msgs/msg/Header")
        self._time = msgs.msg_class("builtin_interfaces/msg/Time")
        self._ids = list(lay.ids)
        self._faces = list(lay.faces)
        self._stations = np.ascontiguousarray(lay.stations, dtype=np.float64)
        self._lam0 = np.ascontiguousarray(lay.nominal_wavelengths, dtype=np.float64)
        self._temperature = float(self.interrogator.settings.reference_temperature_c)
        # the one-call scan's strain map (None: the step path), for flat float64 strains of 6N
        self._W = self.interrogator.strain_map(self.s_edges) if self.interrogator._tables is not None else None
        if self._W is not None:  # loads the kernel now (pure: the draws are reseeded per scan)
            z = np.zeros(self._W.shape[1])
            self.interrogator.scan_between(0, z, z, 0.0, self._W)
            z.flags.writeable = False  # and its variant for read-only arrays (messages decoded on dds)
            self.interrogator.scan_between(0, z, z, 0.0, self._W)
        # the scan's CDR prepared once (its strings and lengths are the layout's): each scan is a
        # copy of it with the stamp and counter packed in and the readings written by the kernel
        self._layout = msgs.CdrLayout(T_FBG, self._cls(
            header=self._header(stamp=self._time(sec=0, nanosec=0), frame_id="wing"), scan=0, grating_ids=self._ids,
            stations=self._stations, faces=self._faces, nominal_wavelengths=self._lam0,
            wavelengths=np.zeros(self._lam0.size), strains=np.zeros(self._lam0.size),
            valid=np.zeros(self._lam0.size, dtype=np.bool_), temperature=self._temperature,
        ))
        lay = self._layout
        self._stamp_at, self._stamp = lay.scalars("header.stamp.sec", "header.stamp.nanosec")
        self._scan_at, self._scan = lay.scalars("scan")
        self._lam_words, self._eps_words = lay.words("wavelengths"), lay.words("strains")
        slot = lay.slots["valid"]
        self._valid_bytes = slice(slot.offset, slot.offset + (slot.count or 0))
        self.pub = self.create_publisher(T_FBG, FBG, SENSOR_QOS)
        self.create_subscription(T_STATE, WING_STATE, self.on_state, COUPLING_QOS)

    def on_state(self, msg: object) -> None:
        if self._W is None:
            self.on_state_steps(msg)
            return
        stamp = msg.header.stamp  # type: ignore[attr-defined]
        t = (int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)) / 1e9  # msgs.stamp_seconds
        strains = msg.strains  # type: ignore[attr-defined]
        if type(strains) is not np.ndarray or strains.dtype != np.float64:
            strains = np.ascontiguousarray(strains, dtype=np.float64)  # e.g. rclpy's array.array
        if strains.shape != (self._W.shape[1],):
            self.on_state_steps(msg)  # not this beam's strains: the step path says what is wrong
            return
        t0, e0 = self.previous if self.previous is not None else (t, strains)
        state, period = self.state, self.interrogator.period
        # on_state_steps's scans, each one compiled call (interpolation, map, draws, conversion)
        while state.next_time <= t + 1e-12:
            tk = state.next_time
            w = 0.0 if t <= t0 else (tk - t0) / (t - t0)
            buf = self._layout.buffer()
            out = (buf[self._lam_words], buf[self._eps_words], buf.view(np.uint8)[self._valid_bytes].view(np.bool_))
            got = self.interrogator.scan_between(state.scan, e0, strains, w, self._W, out)
            if got is None:  # a scan index the kernel does not draw for: the step path
                self.state = state
                self.on_state_steps(msg)
                return
            self._publish_prepared(buf, state.scan, tk, *got)
            state = FbgState(scan=state.scan + 1, next_time=state.next_time + period)  # step's k = 1 at tk
        self.state = state
        self.previous = (t, strains)

    def on_state_steps(self, msg: object) -> None:
        """:meth:`on_state` through ``interrogator.step`` (the reference, and any scan the
        one-call kernel does not take)."""
        t = msgs.stamp_seconds(msg.header.stamp)  # type: ignore[attr-defined]
        strains = np.asarray(msg.strains, dtype=float).reshape(-1, 6)  # type: ignore[attr-defined]
        t0, e0 = self.previous if self.previous is not None else (t, strains)
        e0 = e0.reshape(-1, 6)  # previous holds the flat strains of either path
        # scan on the interrogator's own clock: strains between two structural states are
        # interpolated linearly to each scan instant (at 500 Hz and dt = 2 ms they coincide)
        while self.state.next_time <= t + 1e-12:
            tk = self.state.next_time
            w = 0.0 if t <= t0 else (tk - t0) / (t - t0)
            self.state, sample = self.interrogator.step(self.state, tk, e0 + w * (strains - e0), self.s_edges)
            if sample is None:
                break
            self._publish(sample)
        self.previous = (t, strains.ravel())

    def use_reference(self) -> None:
        """Run the numpy reference of the interrogator and build messages with ``msgs.make``."""
        from flexwing_ros.core.rig.fbg import FbgInterrogator

        it = self.interrogator
        self.interrogator = FbgInterrogator(it.settings, it.span, reference=True)
        self.state = self.interrogator.initial_state(self.state.next_time) if self.state.scan == 0 else self.state
        self.reference = True
        self._W = None

    def _publish_prepared(self, buf: np.ndarray, scan: int, stamp: float, lam: np.ndarray, eps: np.ndarray,
                          valid: np.ndarray) -> None:
        """The scan whose readings the kernel wrote into the prepared buffer ``buf`` (the message's
        arrays are its views, its bytes the buffer's)."""
        ns = round(stamp * 1e9)  # msgs.time_msg's rounding
        sec, nsec = ns // 1_000_000_000, ns % 1_000_000_000
        self._stamp.pack_into(buf, self._stamp_at, sec, nsec)
        self._scan.pack_into(buf, self._scan_at, scan)
        self.pub.publish(self._layout.message(buf, self._cls(
            header=self._header(stamp=self._time(sec=sec, nanosec=nsec), frame_id="wing"),
            scan=scan, grating_ids=self._ids, stations=self._stations, faces=self._faces,
            nominal_wavelengths=self._lam0, wavelengths=lam, strains=eps, valid=valid, temperature=self._temperature,
        )))

    def _publish(self, sample: object) -> None:
        if self.reference:
            self._publish_reference(sample)
            return
        ns = round(sample.stamp * 1e9)  # type: ignore[attr-defined]  # msgs.time_msg's rounding
        self.pub.publish(self._cls(
            header=self._header(stamp=self._time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id="wing"),
            scan=int(sample.scan), grating_ids=self._ids, stations=self._stations,  # type: ignore[attr-defined]
            faces=self._faces, nominal_wavelengths=self._lam0, wavelengths=sample.wavelengths,  # type: ignore[attr-defined]
            strains=sample.strains, valid=sample.valid, temperature=self._temperature,  # type: ignore[attr-defined]
        ))

    def _publish_reference(self, sample: object) -> None:
        self.pub.publish(msgs.make(
            T_FBG, header=msgs.header(sample.stamp, "wing"), scan=sample.scan, grating_ids=list(sample.grating_ids),
            stations=sample.stations, faces=list(sample.faces), nominal_wavelengths=sample.nominal_wavelengths,
            wavelengths=sample.wavelengths, strains=sample.strains, valid=sample.valid,
            temperature=float(sample.temperature),
        ))


def main() -> int:
    """``ros2 run flexwing_ros flexwing_fbg_interrogator --ros-args -p config:=CONFIG``."""
    from flexwing_ros.nodes.common import console_main

    return console_main(FbgInterrogatorNode)
