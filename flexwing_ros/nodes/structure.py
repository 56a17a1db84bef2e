"""The structure node: the strain-based beam, stepped by Newmark under the aerodynamic loads.

At start it computes the initial condition (the static aeroelastic equilibrium at the starting
speed, or the static deflection under gravity for a structural-only case; with
``run.initial_state: undeformed`` the undeformed wing at rest) and publishes it as /wing/state
step 0. Each /aero/loads of step n then advances the beam to t_(n+1) (the paper's
loosely coupled scheme: loads held over the step) and publishes /wing/state step n+1, the truth
every sensor samples. A structural-only config (no ``aero``) steps on /clock with no air load;
a rigid wing (``wing.rigid: true``, an aerodynamics-only case) stays undeformed and only its time
advances.
"""

from __future__ import annotations

import time

from flexwing_ros import msgs
from flexwing_ros.config import Config
from flexwing_ros.errors import ConvergenceError
from flexwing_ros.nodes.common import (
    AERO_LOADS, CLOCK, COUPLING_QOS, T_CLOCK, T_LOADS, T_STATE, WING_STATE, node_config,
)
from flexwing_ros.convert import aero_loads_of, beam_state_msg
from flexwing_ros.transport.api import Context, Node


class StructureNode(Node):
    """Publishes /wing/state; advances on /aero/loads (or /clock without aerodynamics)."""

    def __init__(self, context: Context, cfg: Config | None = None) -> None:
        super().__init__("structure", context)
        from flexwing_ros.assembly import initial_condition, structural_model

        self.cfg = node_config(self, cfg)
        self.dt = self.cfg.run.dt
        self.model = structural_model(self.cfg)
        self.beam = self.model.beam
        self.part = self.model.structure_part()
        self.state = initial_condition(self.cfg, self.model)
        self.step_index = 0
        self.start_delay = float(self.declare_parameter("start_delay", 0.0).value)  # s, wall time
        self.pub = self.create_publisher(T_STATE, WING_STATE, COUPLING_QOS)
        if self.cfg.aero is not None:
            self.create_subscription(T_LOADS, AERO_LOADS, self.on_loads, COUPLING_QOS)
        else:
            self.create_subscription(T_CLOCK, CLOCK, self.on_clock, COUPLING_QOS)
        self._rotations = self.beam.kinematics(self.state.q).rotations
        if not self.cfg.wing.rigid:
            from flexwing_ros.core.aeroelastic.coupling import load_step_kernels

            load_step_kernels(aero=False)  # now, not in the first steps (a paced run would fall behind)

    def start(self) -> None:
        if self.start_delay > 0:
            # one process per node (ros2 launch): give the subscribers time to match before the
            # single step-0 state goes out; our dds launcher starts nodes only once all are matched
            time.sleep(self.start_delay)
        self.pub.publish(beam_state_msg(self.beam, self.state, 0))

    def _advance(self, loads: object) -> None:
        if self.cfg.wing.rigid:
            from flexwing_ros.core.beam import BeamState

            self.step_index += 1
            self.state = BeamState.at_rest(self.state.q, self.step_index * self.dt)
            self.pub.publish(beam_state_msg(self.beam, self.state, self.step_index))
            return
        result = self.part.step(self.state, loads, self.dt)
        if not result.converged:
            raise ConvergenceError("Newton-Raphson did not converge in the structural step",
                                   step=self.step_index, iterations=result.iterations, residual=result.residual)
        self.state = result.state
        self.step_index += 1
        # the step's last evaluation is at the converged state: its nodal kinematics are the state's
        kin = result.kinematics
        if kin is None:
            kin = self.beam.kinematics(self.state.q, self.state.qd, self.state.qdd)
        self._rotations = kin.rotations  # the follower loads of the next step turn with these
        self.pub.publish(beam_state_msg(self.beam, self.state, self.step_index, iterations=result.iterations,
                                        residual=result.residual, kinematics=kin, strains=result.strains,
                                        energies=result.energies))

    def on_loads(self, msg: object) -> None:
        if int(msg.step) != self.step_index:  # type: ignore[attr-defined]
            raise RuntimeError(f"loads of step {msg.step} arrived while the beam is at step {self.step_index}")  # type: ignore[attr-defined]
        self._advance(aero_loads_of(msg, self._rotations))

    def on_clock(self, msg: object) -> None:
        from flexwing_ros.core.aeroelastic.coupling import AeroLoads

        t = msgs.time_to_ns(msg.clock) * 1e-9  # type: ignore[attr-defined]
        if round(t / self.dt) != self.step_index:
            return
        self._advance(AeroLoads.zero(self.beam.n_elements + 1, t))


def main() -> int:
    """``ros2 run flexwing_ros flexwing_structure --ros-args -p config:=CONFIG``."""
    from flexwing_ros.nodes.common import console_main

    return console_main(StructureNode)
