"""The aero node: the UVLM on the deforming wing, in the gust.

It pairs /wing/state and /gust/field of the same stamp (an exact-time synchronizer), maps the beam
to the lattice (Eq. 56), makes one unsteady vortex-lattice step with the fixed wake and publishes
the loads transferred to the beam nodes (Eqs. 57-58) on /aero/loads with that stamp. The first
state starts the wake from the steady solution on the initial (equilibrium) shape. A change of
tunnel speed restarts the wake from the steady solution at the new speed.
"""

from __future__ import annotations

from flexwing_ros import msgs
from flexwing_ros.config import Config, tunnel_speed
from flexwing_ros.nodes.common import (
    AERO_LOADS, COUPLING_QOS, GUST_FIELD, T_FIELD, T_LOADS, T_STATE, WING_STATE, node_config,
)
from flexwing_ros.convert import ProfileGust, aero_loads_msg, wing_kinematics_of
from flexwing_ros.transport.api import Context, Node
from flexwing_ros.transport.sync import ExactTimeSynchronizer


class AeroNode(Node):
    """Publishes /aero/loads from (/wing/state, /gust/field) pairs."""

    def __init__(self, context: Context, cfg: Config | None = None) -> None:
        super().__init__("aero", context)
        from flexwing_ros.assembly import build_model
        self.cfg = node_config(self, cfg)
        self.dt = self.cfg.run.dt
        self.model = build_model(self.cfg)
        self.speed: float | None = None
        self.part = None
        self.aero_state = None
        self.pub = self.create_publisher(T_LOADS, AERO_LOADS, COUPLING_QOS)
        self.sync = ExactTimeSynchronizer(self, [(T_STATE, WING_STATE), (T_FIELD, GUST_FIELD)], self.on_pair,
                                          qos=COUPLING_QOS)

    def on_pair(self, state_msg: object, field_msg: object) -> None:
        t = msgs.stamp_seconds(state_msg.header.stamp)  # type: ignore[attr-defined]
        kin = wing_kinematics_of(state_msg)  # the structure's own nodal kinematics of the state
        speed = tunnel_speed(self.cfg.tunnel, t)
        gust = ProfileGust(field_msg)
        if self.part is None or speed != self.speed:
            self.speed = speed
            self.part = self.model.aero_part(speed)
            self.aero_state, _ = self.part.initialize(kin, self.dt)
            loads = self.part.steady_loads(kin, moving=True)  # the motion's downwash counts from the start
        else:
            self.aero_state, loads = self.part.solve(self.aero_state, kin, gust if gust.active else None)
        self.pub.publish(aero_loads_msg(loads, int(state_msg.step), float(field_msg.w_ref)))  # type: ignore[attr-defined]


def main() -> int:
    """``ros2 run flexwing_ros flexwing_aero --ros-args -p config:=CONFIG``."""
    from flexwing_ros.nodes.common import console_main

    return console_main(AeroNode)
