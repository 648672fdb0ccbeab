"""robot_sim: the simulated robot as a ROS 2 node (velocity interface).

Publishes `joint_states` every step and `robot_description` once (transient local, as
robot_state_publisher does); takes `velocity_commands` (std_msgs/Float64MultiArray in the
joint order of `joint_states`, the ros2_control forward_command_controller convention).

Modes:
- realtime: a wall-clock timer steps the robot every dt with zero-order hold of the last
  command; without a command for `command_timeout` seconds the robot stops.
- lockstep: the sim owns time. It publishes `/clock` and the state at t_k, waits for one
  command, then steps to t_{k+1}. Until a command comes it repeats its last state every
  `lockstep_resend_period` seconds of wall time, so late subscribers still get it.
"""

from __future__ import annotations

import time
from typing import Any

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from kinematic_control.messages import time_msg
from kinematic_control.node_support import (
    OK,
    ROBOT_PARAMETERS,
    WARN,
    ConfiguredNode,
    Diagnostics,
    ParameterSpec,
    load_robot,
    run_node,
)
from robot_sim.simulator import CommandRejected, SimulatedRobot

PARAMETERS = ROBOT_PARAMETERS + (
    ParameterSpec("mode", "realtime", "How time advances.", choices=("realtime", "lockstep"), read_only=True),
    ParameterSpec("dt", 0.01, "Integration and publishing step [s].", minimum=1e-6, maximum=1.0, read_only=True),
    ParameterSpec(
        "initial_positions", [], "Joint positions at start [rad or m]; empty: the robot's own.", read_only=True
    ),
    ParameterSpec(
        "command_timeout",
        0.1,
        "Seconds of wall time without a command before the robot stops (realtime mode).",
        minimum=1e-3,
        maximum=3600.0,
    ),
    ParameterSpec(
        "enforce_joint_limits",
        True,
        "Clamp velocities and positions to the URDF limits. False gives the notes' ideal integrator.",
        read_only=True,
    ),
    ParameterSpec(
        "lockstep_resend_period",
        0.25,
        "Lockstep: wall seconds between repeats of the state while no command comes.",
        minimum=0.01,
        maximum=60.0,
    ),
)

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class RobotSimNode(ConfiguredNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("robot_sim", PARAMETERS, **kwargs)
        values = self.parameter_values
        self.lockstep = values["mode"] == "lockstep"
        self.state_publisher = self.create_publisher(JointState, "joint_states", 10)
        self.clock_publisher = self.create_publisher(Clock, "/clock", 10) if self.lockstep else None
        self.description_publisher = self.create_publisher(String, "robot_description", LATCHED)
        self.description_publisher.publish(String(data=self.robot.urdf))
        self.create_subscription(Float64MultiArray, "velocity_commands", self.on_velocity_command, 10)
        self.last_rejection = ""
        self.watchdog_tripped = False
        self.last_command_wall = -float("inf")
        self.last_publish_wall = time.monotonic()
        if not values["enforce_joint_limits"]:
            self.get_logger().warning("joint limits are NOT enforced (enforce_joint_limits is false)")
        if self.lockstep:
            self.create_timer(values["lockstep_resend_period"], self.resend_if_idle, clock=rclpy.clock.Clock())
        else:
            self.create_timer(values["dt"], self.realtime_step, clock=rclpy.clock.Clock())
        self.diagnostics = Diagnostics(self, self.report)
        self.publish_state()
        self.get_logger().info(
            f"{self.robot.name}: {self.robot.nq} joints {self.robot.joint_names}, {values['mode']} mode, "
            f"dt = {values['dt']} s"
        )

    def configure(self, values: dict[str, Any]) -> None:
        if not hasattr(self, "robot"):
            self.robot = load_robot(values)
            initial = values["initial_positions"] or None
            self.sim = SimulatedRobot(self.robot, values["dt"], initial, values["enforce_joint_limits"])

    # Commands -------------------------------------------------------------------------
    def on_velocity_command(self, message: Float64MultiArray) -> None:
        try:
            self.sim.set_velocity_command(message.data)
        except CommandRejected as error:
            self.last_rejection = str(error)
            self.get_logger().warning(f"velocity command refused: {error}", throttle_duration_sec=1.0)
            return
        self.last_command_wall = time.monotonic()
        if self.watchdog_tripped:
            self.watchdog_tripped = False
            self.get_logger().info("velocity commands are back; watchdog cleared")
        if self.lockstep:
            self.sim.step()
            self.publish_state()

    # Time -------------------------------------------------------------------------------
    def realtime_step(self) -> None:
        if time.monotonic() - self.last_command_wall > self.parameter_values["command_timeout"]:
            if not self.watchdog_tripped and self.sim.counters.accepted:
                self.get_logger().warning("no velocity command within command_timeout: stopping the robot")
            self.watchdog_tripped = bool(self.sim.counters.accepted)
            self.sim.stop()
        self.sim.step()
        self.publish_state()

    def resend_if_idle(self) -> None:
        if time.monotonic() - self.last_publish_wall >= self.parameter_values["lockstep_resend_period"]:
            self.publish_state()

    def publish_state(self) -> None:
        if self.lockstep:
            stamp = time_msg(self.sim.time_ns)
            self.clock_publisher.publish(Clock(clock=stamp))
        else:
            stamp = self.get_clock().now().to_msg()
        message = JointState(
            name=self.robot.joint_names,
            position=self.sim.q.tolist(),
            velocity=self.sim.velocity.tolist(),
        )
        message.header.stamp = stamp
        self.state_publisher.publish(message)
        self.last_publish_wall = time.monotonic()

    def report(self) -> tuple[int, str, dict[str, Any]]:
        counters = self.sim.counters
        values = {
            "mode": self.parameter_values["mode"],
            "active_interface": "velocity",
            "sim_time": f"{self.sim.time:.6f}",
            "steps": self.sim.steps,
            "accepted_commands": counters.accepted,
            "rejected_commands": counters.rejected,
            "clamped_commands": counters.clamped,
            "last_rejection": self.last_rejection,
            "watchdog_tripped": self.watchdog_tripped,
            "joint_limits_enforced": self.sim.enforce_limits,
        }
        if self.watchdog_tripped:
            return WARN, "stale input: no velocity command within command_timeout, robot stopped", values
        if counters.rejected:
            return WARN, f"running; {counters.rejected} commands rejected", values
        return OK, "running", values


def main(args: list[str] | None = None) -> int:
    return run_node(RobotSimNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
