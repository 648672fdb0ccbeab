"""lqr_controller: joint-level LQR at an equilibrium, on the effort interface (CMU notes 003),
optionally with Spong's swing-up (`swing_up`): energy pumping until the LQR's cost to go falls
below `switch_threshold`, then the LQR.

Takes `joint_states` (q, qd), publishes `effort_commands` tau = S_a (u* - K (x - x*)), one
command per state: at the sim's rate, and in lockstep (use_sim_time) exactly once per state, so
the graph computes what the core loop (`control_core.joint_loop.run_effort_loop`) computes. The
sim repeating a state it has answered has not taken the answer (lost, refused or late): the same
torques go again, marked with the state's time (ros_adapters.lockstep.CommandPublisher, as
kinematic_controller and joint_trajectory_controller do), which the sim takes only at that
state; /diagnostics counts them (`repeated_answers`).
K and S come from the linearization at the equilibrium (`equilibrium`, Q, R); a live change of
them is checked whole (Q, R definite, (A, B) stabilizable, the equilibrium holdable with the
actuated joints) and refused with the reason, the running regulator kept.
/diagnostics: the equilibrium, K, the cost to go (x - x*)^T S (x - x*), the mode, counters.
"""

from __future__ import annotations

import traceback
from typing import Any

import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from control_core.control.lqr import LqrRegulator
from control_core.control.swing_up import BALANCE, SpongSwingUp
from control_core.model.dynamics import RigidBodyDynamics
from joint_controllers.parameters import PARAMETERS, SCHEMA, UPRIGHT
from ros_adapters.joint_order import JointOrder
from ros_adapters.lockstep import CommandPublisher
from ros_adapters.messages import MessageRejected, time_ns
from ros_adapters.node_support import OK, WARN, ConfiguredNode, Diagnostics, load_robot, run_node


class LqrControllerNode(ConfiguredNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("lqr_controller", PARAMETERS, **kwargs)
        self.exact_sync = bool(self.get_parameter("use_sim_time").value)
        self.joint_order = JointOrder(self.robot.joint_names)
        self.cycles = 0
        self.rejected_states = 0
        self.internal_errors = 0
        self.last_rejection = ""
        self.last_cost: float | None = None
        self.command_publisher = CommandPublisher(self.create_publisher(Float64MultiArray, "effort_commands", 10))
        # In lockstep every state is one step, answered once; in wall time only the newest matters.
        self.create_subscription(JointState, "joint_states", self.on_joint_states, 10 if self.exact_sync else 1)
        self.diagnostics = Diagnostics(self, self.report)
        self.get_logger().info(f"{self.law!r}; {'lockstep (sim time)' if self.exact_sync else 'wall time'}")

    def configure(self, values: dict[str, Any]) -> None:
        if not hasattr(self, "robot"):
            self.robot = load_robot(values)
            self.dynamics = RigidBodyDynamics(self.robot)
        equilibrium = values["equilibrium"] or self._named_configuration(UPRIGHT)
        limit = values["torque_limit"] or None
        regulator = LqrRegulator(self.dynamics, np.array(equilibrium), values["Q"], values["R"], limit)
        swing_up = None
        if values["swing_up"]:
            swing_up = SpongSwingUp(
                self.dynamics,
                regulator,
                values["swing_up_k_e"],
                values["swing_up_k_p"],
                values["swing_up_k_d"],
                values["switch_threshold"],
            )
        self.regulator, self.swing_up = regulator, swing_up
        self.law = regulator if swing_up is None else swing_up

    def _named_configuration(self, name: str) -> np.ndarray:
        configurations = self.robot.model.referenceConfigurations
        if name not in configurations:
            raise ValueError(f"equilibrium is empty and robot '{self.robot.name}' has no '{name}' configuration")
        return np.array(configurations[name])

    def on_joint_states(self, message: JointState) -> None:
        try:
            q = self.joint_order.positions(message)
            qd = self.joint_order.velocities(message)
        except MessageRejected as error:
            self.rejected_states += 1
            self.last_rejection = f"joint_states: {error}"
            self.refusal_warnings.warning(f"joint_states refused: {error}")  # decided before rclpy's slow logger
            return
        stamp = time_ns(message.header.stamp)
        if self.exact_sync and self.command_publisher.answer_again(stamp):
            return
        try:
            tau = self.law.torque(q, qd)
            self.last_cost = self.regulator.cost_to_go(q, qd)
        except Exception:  # not the input's fault (it was checked): a bug, reported as one
            self.internal_errors += 1
            self.get_logger().error(f"internal error, zero torque this cycle:\n{traceback.format_exc()}")
            tau = np.zeros(self.robot.nq)
        self.command_publisher.answer(stamp, tau)
        self.cycles += 1

    def report(self) -> tuple[int, str, dict[str, Any]]:
        regulator = self.regulator
        n = self.robot.nq
        values: dict[str, Any] = {
            "robot": self.robot.name,
            "equilibrium": np.round(regulator.linearization.x_star[:n], 9).tolist(),
            "u_star": np.round(regulator.linearization.u_star, 9).tolist(),
            "K": np.round(regulator.gains.K, 6).tolist(),
            "closed_loop_poles": np.round(regulator.gains.poles, 6).tolist(),
            "torque_limit": regulator.torque_limit.tolist(),
            "cost_to_go": "none yet" if self.last_cost is None else f"{self.last_cost:.6g}",
            "mode": self.mode,
            "cycles": self.cycles,
            "repeated_answers": self.command_publisher.repeated_answers,
            "rejected_joint_states": self.rejected_states,
            "internal_errors": self.internal_errors,
            "last_rejection": self.last_rejection,
        }
        if self.internal_errors:
            return WARN, f"{self.internal_errors} internal errors (zero torque those cycles)", values
        if self.last_cost is None:
            return WARN, "waiting for joint_states", values
        if self.rejected_states:
            return WARN, f"{self.mode}; {self.rejected_states} joint_states refused", values
        return OK, self.mode, values

    @property
    def mode(self) -> str:
        """'balancing' (the LQR acts) or 'swinging up'."""
        return "swinging up" if self.swing_up is not None and self.swing_up.mode != BALANCE else "balancing"


def main(args: list[str] | None = None) -> int:
    return run_node(LqrControllerNode, args, SCHEMA)


if __name__ == "__main__":
    raise SystemExit(main())
