"""The aero node: the UVLM on the deforming wing, in the gust.

It pairs /wing/state and /gust/field of the same stamp (an exact-time synchronizer), maps the beam
to the lattice (Eq. 56), makes one unsteady vortex-lattice step with the fixed wake and publishes
the loads transferred to the beam nodes (Eqs. 57-58) on /aero/loads with that stamp. The first
state starts the wake from the steady solution on the initial (equilibrium) shape; with
``run.initial_state: undeformed`` it starts the UVLM from rest instead (an empty wake, no
circulation: zero loads at t = 0, and the next state's solve is the UVLM's first step of an
impulsive start). A change of tunnel speed restarts the wake from the steady solution at the new
speed.

With ``viz.enabled`` it also publishes, every ``viz_interval`` steps, the lattice it solved on with
its pressure jumps and the gust at the leading edge (/aero/lattice), which the viz node draws.
"""

from __future__ import annotations

import numpy as np

from flexwing_ros import msgs
from flexwing_ros.config import Config, tunnel_speed, viz_interval
from flexwing_ros.nodes.common import (
    AERO_LATTICE, AERO_LOADS, COUPLING_QOS, GUST_FIELD, T_FIELD, T_LATTICE, T_LOADS, T_STATE, WING_STATE,
    node_config,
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
        viz = self.cfg.viz
        self.viz_every = viz_interval(viz, self.dt) if viz.enabled else 0
        self.lattice_pub = self.create_publisher(T_LATTICE, AERO_LATTICE, COUPLING_QOS) if viz.enabled else None
        self.sync = ExactTimeSynchronizer(self, [(T_STATE, WING_STATE), (T_FIELD, GUST_FIELD)], self.on_pair,
                                          qos=COUPLING_QOS)
        from flexwing_ros.core.aeroelastic.coupling import load_step_kernels

        load_step_kernels(structure=False)  # now, not in the first steps (a paced run would fall behind)

    def on_pair(self, state_msg: object, field_msg: object) -> None:
        t = msgs.stamp_seconds(state_msg.header.stamp)  # type: ignore[attr-defined]
        kin = wing_kinematics_of(state_msg)  # the structure's own nodal kinematics of the state
        speed = tunnel_speed(self.cfg.tunnel, t)
        gust = ProfileGust(field_msg)
        if self.part is None or speed != self.speed:
            impulsive = self.part is None and self.cfg.run.initial_state == "undeformed"
            self.speed = speed
            self.part = self.model.aero_part(speed)
            if impulsive:  # the wing at rest in an empty wake: the flow starts now; no load at t_0
                self.aero_state, loads = self.part.initialize(kin, self.dt, steady=False)
            else:
                self.aero_state, _ = self.part.initialize(kin, self.dt)
                loads = self.part.steady_loads(kin, moving=True)  # the motion's downwash counts from the start
        else:
            self.aero_state, loads = self.part.solve(self.aero_state, kin, gust if gust.active else None)
        step = int(state_msg.step)  # type: ignore[attr-defined]
        self.pub.publish(aero_loads_msg(loads, step, float(field_msg.w_ref)))  # type: ignore[attr-defined]
        if self.lattice_pub is not None and step % self.viz_every == 0 and loads.result is not None:
            self._publish_lattice(state_msg, kin, gust, loads.result, step, speed)

    def _publish_lattice(self, state_msg: object, kin: object, gust: ProfileGust, result: object, step: int,
                         speed: float) -> None:
        grid = self.part.grid(kin)[0]  # type: ignore[union-attr]  # the lattice of this solve (Eq. 56)
        w = np.interp(grid[0, :, 1], gust.y, gust.w) if gust.y.size else np.zeros(grid.shape[1])
        m, s = result.delta_p.shape  # type: ignore[attr-defined]
        self.lattice_pub.publish(msgs.make(  # type: ignore[union-attr]
            T_LATTICE, header=state_msg.header, step=step, chordwise_panels=m, spanwise_panels=s,  # type: ignore[attr-defined]
            grid=grid, delta_p=result.delta_p, dynamic_pressure=0.5 * self.cfg.aero.density * speed**2,  # type: ignore[attr-defined, union-attr]
            gust_direction=gust.direction, gust_w=w,
        ))


def main() -> int:
    """``ros2 run flexwing_ros flexwing_aero --ros-args -p config:=CONFIG``."""
    from flexwing_ros.nodes.common import console_main

    return console_main(AeroNode)
