"""robot_sim: the simulated robot as a ROS 2 node, with a real robot's four command interfaces.

Publishes `joint_states` (name, position, velocity, effort) every step and
`robot_description` once (transient local, as robot_state_publisher does). Takes, in the
joint order of `joint_states` (the ros2_control forward_command_controller convention):
- `velocity_commands`, `position_commands`, `effort_commands` (std_msgs/Float64MultiArray);
- `pose_command` (geometry_msgs/PoseStamped in the base frame): the sim solves IK itself.
The last stream received is the active interface. Without a command for `command_timeout`
seconds (realtime mode) the watchdog stops the robot: velocity goes to zero, position and
pose hold, effort holds the pose with gravity compensation; the next valid command clears it.

Modes:
- realtime: a wall-clock timer steps the robot every dt with zero-order hold of the last
  command.
- lockstep: the sim owns time. It publishes `/clock` and the state at t_k, waits for one
  command, then steps to t_{k+1}. Until a command comes it repeats its last state every
  `lockstep_resend_period` seconds of wall time, so late subscribers still get it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import pinocchio as pin
import rclpy
from geometry_msgs.msg import PoseStamped, TransformStamped
from rclpy.qos import DurabilityPolicy, QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from control_core.inverse_kinematics import InverseKinematics
from control_core.model.dynamics import RigidBodyDynamics
from control_core.simulation.drives import CascadedDrives, DriveGains
from control_core.simulation.simulator import CommandRejected, Interface, SimulatedRobot
from robot_sim.transforms import LinkPair, link_pairs, relative_placements
from ros_adapters.messages import MessageRejected, pose_reference, set_transform, time_msg
from ros_adapters.node_support import (
    OK,
    ROBOT_PARAMETERS,
    WARN,
    ConfiguredNode,
    Diagnostics,
    ParameterSpec,
    load_robot,
    run_node,
)

PARAMETERS = (
    *ROBOT_PARAMETERS,
    ParameterSpec("mode", "realtime", "How time advances.", choices=("realtime", "lockstep"), read_only=True),
    ParameterSpec("dt", 0.01, "Integration and publishing step [s].", minimum=1e-6, maximum=1.0, read_only=True),
    ParameterSpec(
        "initial_positions", [], "Joint positions at start [rad or m]; empty: the robot's own.", read_only=True
    ),
    ParameterSpec(
        "command_timeout",
        0.1,
        "Seconds of wall time without a command before the watchdog stops the robot (realtime mode).",
        minimum=1e-3,
        maximum=3600.0,
    ),
    ParameterSpec(
        "enforce_joint_limits",
        True,
        "Keep positions, velocities and efforts within the URDF limits. False gives the notes' ideal integrator.",
        read_only=True,
    ),
    ParameterSpec(
        "substeps", 10, "Dynamics sub-steps per dt (effort interface and drives).", minimum=1, read_only=True
    ),
    ParameterSpec(
        "lower_level_control",
        False,
        "Track velocity and position commands with per-joint cascaded drives on the dynamic model "
        "(config/drives/<robot>.yaml) instead of ideally.",
        read_only=True,
    ),
    ParameterSpec(
        "end_effector_frame", "", "The frame pose_command moves; empty: the URDF's last frame.", read_only=True
    ),
    ParameterSpec(
        "ik_position_tolerance",
        1e-4,
        "Pose interface: IK position tolerance [m].",
        minimum=1e-9,
        maximum=1.0,
        read_only=True,
    ),
    ParameterSpec(
        "ik_orientation_tolerance",
        1e-3,
        "Pose interface: IK orientation tolerance [rad].",
        minimum=1e-9,
        maximum=3.2,
        read_only=True,
    ),
    ParameterSpec("ik_position_only", False, "Pose interface: solve the position alone (planar arms).", read_only=True),
    ParameterSpec(
        "publish_tf",
        True,
        "Publish /tf (moving joints) and /tf_static (fixed joints) as robot_state_publisher.",
        read_only=True,
    ),
    ParameterSpec(
        "lockstep_tf_rate",
        50.0,
        "Lockstep: at most this many /tf messages per wall second (a viewer needs no more; each costs ~0.2 ms "
        "of a step). In real time /tf goes with every state.",
        minimum=0.1,
        maximum=1e6,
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
        # Built once; each publish sets the stamps and the state (rclpy serializes on publish).
        self.clock_message = Clock()
        self.state_message = JointState(name=self.robot.joint_names)
        self.description_publisher = self.create_publisher(String, "robot_description", LATCHED)
        self.description_publisher.publish(String(data=self.robot.urdf))
        for topic, interface, setter in (
            ("velocity_commands", Interface.VELOCITY, self.sim.set_velocity_command),
            ("position_commands", Interface.POSITION, self.sim.set_position_command),
            ("effort_commands", Interface.EFFORT, self.sim.set_effort_command),
        ):
            self.create_subscription(
                Float64MultiArray, topic, lambda m, i=interface, s=setter: self.on_command(i, s, m.data), 10
            )
        self.create_subscription(PoseStamped, "pose_command", self.on_pose_command, 10)
        self.last_rejection = ""
        self.last_command_wall = -float("inf")
        self.last_publish_wall = time.monotonic()
        if not values["enforce_joint_limits"]:
            self.get_logger().warning("joint limits are NOT enforced (enforce_joint_limits is false)")
        if self.lockstep:
            self.create_timer(values["lockstep_resend_period"], self.resend_if_idle, clock=rclpy.clock.Clock())
        else:
            self.create_timer(values["dt"], self.realtime_step, clock=rclpy.clock.Clock())
        self.last_tf_wall = -float("inf")
        self.tf = self._start_tf() if values["publish_tf"] else None
        self.diagnostics = Diagnostics(self, self.report)
        self.publish_state()
        self.get_logger().info(
            f"{self.robot.name}: {self.robot.nq} joints {self.robot.joint_names}, {values['mode']} mode, "
            f"dt = {values['dt']} s, lower-level control {'on' if values['lower_level_control'] else 'ideal'}"
        )

    def configure(self, values: dict[str, Any]) -> None:
        if hasattr(self, "robot"):
            return  # the sim's parameters are read-only but for the timeouts, read when used
        self.robot = load_robot(values)
        dynamics = RigidBodyDynamics(self.robot, values["substeps"])
        frame = values["end_effector_frame"] or self.robot.default_end_effector
        try:
            inverse_kinematics = InverseKinematics(
                self.robot,
                frame,
                values["ik_position_tolerance"],
                values["ik_orientation_tolerance"],
                position_only=values["ik_position_only"],
            )
        except ValueError as error:
            raise ValueError(f"end_effector_frame: {error}") from error
        drives = None
        if values["lower_level_control"]:
            drives = CascadedDrives(
                self.robot, DriveGains.for_robot(self.robot), values["dt"] / values["substeps"], model=dynamics.model
            )
        self.base_frame = self.robot.base_frame
        self.sim = SimulatedRobot(
            self.robot,
            values["dt"],
            values["initial_positions"] or None,
            values["enforce_joint_limits"],
            dynamics=dynamics,
            inverse_kinematics=inverse_kinematics,
            drives=drives,
        )

    # Commands -------------------------------------------------------------------------
    def _refuse(self, interface: Interface, reason: str) -> None:
        self.last_rejection = f"{interface.value}: {reason}"
        self.get_logger().warning(f"{interface.value} command refused: {reason}", throttle_duration_sec=1.0)

    def on_command(self, interface: Interface, setter: Callable[[object], None], values: object) -> None:
        try:
            setter(values)
        except CommandRejected as error:
            self._refuse(interface, str(error))
            return
        self.accepted()

    def on_pose_command(self, message: PoseStamped) -> None:
        try:
            if message.header.frame_id not in ("", self.base_frame):
                raise MessageRejected(f"frame_id '{message.header.frame_id}' is not '{self.base_frame}'")
            target = pose_reference(message.pose)
        except MessageRejected as error:
            self.sim.counters[Interface.POSE].rejected += 1
            self._refuse(Interface.POSE, str(error))
            return
        try:
            self.sim.set_pose_command(target)
        except CommandRejected as error:
            self._refuse(Interface.POSE, str(error))
            return
        self.accepted()

    def accepted(self) -> None:
        self.last_command_wall = time.monotonic()
        if self.lockstep:
            self.sim.step()
            self.publish_state()

    # Time -------------------------------------------------------------------------------
    def realtime_step(self) -> None:
        stale = time.monotonic() - self.last_command_wall > self.parameter_values["command_timeout"]
        if stale and not self.sim.holding and self.sim.counters.accepted:
            self.get_logger().warning(
                f"no {self.sim.interface.value} command within command_timeout: the watchdog stops the robot"
            )
            self.sim.expire()
        self.sim.step()
        self.publish_state()

    def resend_if_idle(self) -> None:
        if time.monotonic() - self.last_publish_wall >= self.parameter_values["lockstep_resend_period"]:
            self.publish_state()

    def publish_state(self) -> None:
        if self.lockstep:
            stamp = time_msg(self.sim.time_ns)
            self.clock_message.clock = stamp
            self.clock_publisher.publish(self.clock_message)
        else:
            stamp = self.get_clock().now().to_msg()
        message = self.state_message
        message.position = self.sim.q.tolist()
        message.velocity = self.sim.velocity.tolist()
        message.effort = self.sim.effort.tolist()
        message.header.stamp = stamp
        self.state_publisher.publish(message)
        if self.tf is not None and (
            not self.lockstep or time.monotonic() - self.last_tf_wall >= 1.0 / self.parameter_values["lockstep_tf_rate"]
        ):
            self._publish_tf(stamp)
        self.last_publish_wall = time.monotonic()

    # TF ---------------------------------------------------------------------------------
    def _start_tf(self) -> Any | None:
        """Publishes /tf_static once and returns the /tf publisher; None where tf2_msgs is not installed.

        /tf's message is built once (`tf_message`, frame ids set); each publish sets its stamps and poses.
        """
        try:
            from tf2_msgs.msg import TFMessage
        except ImportError:
            self.get_logger().warning("tf2_msgs is not installed here: /tf and /tf_static are off")
            return None
        moving, fixed = link_pairs(self.robot)
        self.tf_pairs = moving
        self.tf_data = self.robot.model.createData()  # the frames' placements (pinocchio's FK alone)
        self.tf_message = TFMessage(transforms=_transforms_for(moving))
        pin.framesForwardKinematics(self.robot.model, self.tf_data, self.sim.q)
        static = TFMessage(transforms=_transforms_for(fixed))
        self._set_transforms(static.transforms, fixed, self.get_clock().now().to_msg())
        self.create_publisher(TFMessage, "/tf_static", LATCHED).publish(static)
        return self.create_publisher(TFMessage, "/tf", 100)

    def _set_transforms(self, transforms: list[TransformStamped], pairs: list[LinkPair], stamp: Any) -> None:
        """Each pair's parent^-1 child at the placements in tf_data, stamped `stamp`, into `transforms`."""
        for transform, placement in zip(transforms, relative_placements(self.tf_data.oMf, pairs), strict=True):
            transform.header.stamp = stamp
            set_transform(transform.transform, placement)

    def _publish_tf(self, stamp: Any) -> None:
        self.last_tf_wall = time.monotonic()
        pin.framesForwardKinematics(self.robot.model, self.tf_data, self.sim.q)
        self._set_transforms(self.tf_message.transforms, self.tf_pairs, stamp)
        self.tf.publish(self.tf_message)

    @property
    def watchdog_tripped(self) -> bool:
        return self.sim.holding

    def report(self) -> tuple[int, str, dict[str, Any]]:
        counters = self.sim.counters
        values: dict[str, Any] = {
            "mode": self.parameter_values["mode"],
            "active_interface": self.sim.interface.value,
            "sim_time": f"{self.sim.time:.6f}",
            "steps": self.sim.steps,
            "accepted_commands": counters.accepted,
            "rejected_commands": counters.rejected,
            "clamped_commands": counters.clamped,
            "passive_joints": ", ".join(self.robot.passive_joints),
            "passive_torque_commands": self.sim.passive_torque_commands,
            "last_rejection": self.last_rejection,
            "watchdog_tripped": self.sim.holding,
            "joint_limits_enforced": self.sim.enforce_limits,
            "lower_level_control": self.sim.drives is not None,
        }
        for interface in Interface:
            c = counters[interface]
            values[f"{interface.value}_commands"] = f"{c.accepted} accepted, {c.rejected} rejected, {c.clamped} clamped"
        if self.sim.holding:
            return WARN, f"stale input: no {self.sim.interface.value} command within command_timeout, holding", values
        if counters.rejected:
            return WARN, f"{self.sim.interface.value} interface; {counters.rejected} commands rejected", values
        return OK, f"{self.sim.interface.value} interface", values


def _transforms_for(pairs: list[LinkPair]) -> list[TransformStamped]:
    """One TransformStamped per link pair, parent -> child, its stamp and pose left to set."""
    transforms = []
    for pair in pairs:
        transform = TransformStamped(child_frame_id=pair.child)
        transform.header.frame_id = pair.parent
        transforms.append(transform)
    return transforms


def main(args: list[str] | None = None) -> int:
    return run_node(RobotSimNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
