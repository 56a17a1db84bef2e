"""The FBG interrogator node: Bragg wavelengths and strains of the gratings on the spar.

It samples /wing/state (sample-and-hold of the structural state at each scan time) at the
interrogator's rate and publishes /sensors/fbg. Noise is seeded per scan, so a run is reproducible
bit for bit whatever the transport.
"""

from __future__ import annotations

import numpy as np

from flexwing_ros import assembly, msgs
from flexwing_ros.config import Config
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
        self.previous: tuple[float, np.ndarray] | None = None
        self.pub = self.create_publisher(T_FBG, FBG, SENSOR_QOS)
        self.create_subscription(T_STATE, WING_STATE, self.on_state, COUPLING_QOS)

    def on_state(self, msg: object) -> None:
        t = msgs.stamp_seconds(msg.header.stamp)  # type: ignore[attr-defined]
        strains = np.asarray(msg.strains, dtype=float).reshape(-1, 6)  # type: ignore[attr-defined]
        t0, e0 = self.previous if self.previous is not None else (t, strains)
        # scan on the interrogator's own clock: strains between two structural states are
        # interpolated linearly to each scan instant (at 500 Hz and dt = 2 ms they coincide)
        while self.state.next_time <= t + 1e-12:
            tk = self.state.next_time
            w = 0.0 if t <= t0 else (tk - t0) / (t - t0)
            self.state, sample = self.interrogator.step(self.state, tk, e0 + w * (strains - e0), self.s_edges)
            if sample is None:
                break
            self._publish(sample)
        self.previous = (t, strains)

    def _publish(self, sample: object) -> None:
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
