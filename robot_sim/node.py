"""robot_sim: the simulated robot as a ROS 2 node, with a real robot's four command interfaces.

Publishes `joint_states` (name, position, velocity, effort) every step and
`robot_description` once (transient local, as robot_state_publisher does). Takes, in the
joint order of `joint_states` (the ros2_control forward_command_controller convention):
- `velocity_commands`, `position_commands`, `effort_commands` (std_msgs/Float64MultiArray);
- `pose_command` (geometry_msgs/PoseStamped in the base frame): the sim solves IK itself;
- `external_wrench` (geometry_msgs/WrenchStamped): a push on the end effector, force and torque
  in the axes of header.frame_id (empty: the base frame), applied at the end-effector frame's
  origin; held until the next one, or for `external_wrench_timeout` seconds of sim time.
With a `world`, the robot's collision geometry touches its objects (control_core.simulation.
contact): on the effort interface and with the drives the contact forces act on the dynamics; the
ideal velocity, position and pose interfaces are position-stiff. The wrist sensor publishes
`wrench` (geometry_msgs/WrenchStamped) with every joint_states, the same stamp, in its frame.
The last stream received is the active interface. Velocity and effort commands are rates and
torques held by zero-order hold; position and pose commands are setpoints, reached and held
(ros2_control's forward position controller has no timeout). Without a command for
`command_timeout` seconds (realtime mode) on an interface in `watchdog_interfaces` (default
velocity and effort) the watchdog stops the robot: velocity goes to zero, position and pose
hold where the robot is, effort holds the pose with gravity compensation; the next valid
command clears it.

Logged at info: interface switches, the watchdog's trips and clears, accepted parameter
changes; refused commands as warnings, each reason once (then every 10 s with a count); each
step at debug (`--ros-args --log-level debug`).
A command refused for its content is counted as rejected; an exception a command or a step
did not cause by its content is a bug: logged with its traceback, counted as
`internal_errors`, and the robot stops and holds (as the watchdog does) for that cycle.
joint_states, wrench, /clock and the command topics go through ros_adapters.codecs (raw bytes,
no message objects); every subscriber sees the messages rclpy would have sent. /tf is built and
sent only while something subscribes to it (with every state in real time, at most
`lockstep_tf_rate` a wall second in lockstep).


Modes:
- realtime: a wall-clock timer steps the robot every dt with zero-order hold of the last
  command.
- lockstep: the sim owns time. It publishes `/clock` and the state at t_k, waits for one
  command, then steps to t_{k+1}. Until a command comes it repeats its last state every
  `lockstep_resend_period` seconds of wall time, so late subscribers still get it, and a
  controller whose answer was lost (kinematic_controller, joint_trajectory_controller,
  lqr_controller) sends it again marked with t_k (ros_adapters.lockstep):
  such a repeated answer is taken only at t_k, so a late first answer and its repeat never
  make two steps (counted in /diagnostics: `repeated_commands_taken`, `_ignored`). Before
  repeating, it takes any command still waiting in its subscriptions (one whose new-message
  event was missed; `commands_found_waiting`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import rclpy
from geometry_msgs.msg import PoseStamped, TransformStamped, WrenchStamped
from rclpy.logging import LoggingSeverity
from rclpy.qos import DurabilityPolicy, QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from control_core.inverse_kinematics import InverseKinematics
from control_core.model.dynamics import RigidBodyDynamics
from control_core.simulation.contact import ContactModel, ExternalWrench
from control_core.simulation.drives import CascadedDrives, DriveGains
from control_core.simulation.simulator import CommandRejected, Interface, SimulatedRobot, watched_interfaces
from control_core.simulation.wrench_sensor import WrenchSensor
from control_core.world.description import WorldError, world_named
from robot_sim.parameters import PARAMETERS, SCHEMA
from robot_sim.transforms import LinkPair, link_pairs, relative_placements
from ros_adapters.codecs import CodecError, JointStateEncoder, Stamp, WrenchStampedEncoder, encode_clock
from ros_adapters.codecs.float_array import CommandArrayDecoder
from ros_adapters.lockstep import answered_state_ns
from ros_adapters.messages import (
    MessageRejected,
    pose_reference,
    set_transform,
    time_msg,
    wrench_vectors,
)
from ros_adapters.node_logging import log_parameter_changes
from ros_adapters.node_support import ERROR, OK, WARN, ConfiguredNode, Diagnostics, InternalErrors, load_robot, run_node
from ros_adapters.realtime import apply_realtime_options, check_realtime_options

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class RobotSimNode(ConfiguredNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("robot_sim", PARAMETERS, **kwargs)
        values = self.parameter_values
        self.lockstep = values["mode"] == "lockstep"
        self.state_publisher = self.create_publisher(JointState, "joint_states", 10)
        self.clock_publisher = self.create_publisher(Clock, "/clock", 10) if self.lockstep else None
        # The hot messages as CDR bytes (the names encoded once): what rclpy would send, without message objects.
        self.state_encoder = JointStateEncoder(self.robot.joint_names)
        self.command_decoder = CommandArrayDecoder(self.robot.nq)
        self.description_publisher = self.create_publisher(String, "robot_description", LATCHED)
        self.description_publisher.publish(String(data=self.robot.urdf))
        self.command_subscriptions = []
        for topic, interface, setter in (
            ("velocity_commands", Interface.VELOCITY, self.sim.set_velocity_command),
            ("position_commands", Interface.POSITION, self.sim.set_position_command),
            ("effort_commands", Interface.EFFORT, self.sim.set_effort_command),
        ):
            subscription = self.create_subscription(
                Float64MultiArray,
                topic,
                lambda data, i=interface, s=setter: self.on_command_bytes(i, s, data),
                10,
                raw=True,
            )
            self.command_subscriptions.append(subscription)
        self.create_subscription(PoseStamped, "pose_command", self.on_pose_command, 10)
        self.create_subscription(WrenchStamped, "external_wrench", self.on_external_wrench, 10)
        self.last_push_rejection = ""
        self.wrench_publisher = None
        if self.sensor_frame:
            self.wrench_publisher = self.create_publisher(WrenchStamped, "wrench", 10)
            self.wrench_encoder = WrenchStampedEncoder(self.sensor_frame)
        self.last_rejection = ""
        # The level is set at start (--ros-args --log-level); asking it per step costs ~2 us.
        self.debug_steps = self.get_logger().is_enabled_for(LoggingSeverity.DEBUG)
        self.internal_errors = InternalErrors(self)
        self.watchdog_trips = 0  # how many times the watchdog stopped the robot
        self.repeats_taken = self.repeats_ignored = 0  # lockstep: repeated answers at their state, and late
        self.commands_found_waiting = 0  # lockstep: commands taken by resend_if_idle, their event missed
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
        log_parameter_changes(self)
        apply_realtime_options(self, values)
        self.get_logger().info(
            f"{self.robot.name}: {self.robot.nq} joints {self.robot.joint_names}, {values['mode']} mode, "
            f"dt = {values['dt']} s, lower-level control {'on' if values['lower_level_control'] else 'ideal'}, "
            f"watchdog on {self._watched_names()}; world "
            f"{values['world'] or '(none)'} ({len(self.world.objects)} objects), wrench sensor at "
            f"{self.sensor_frame or '(off)'}"
        )

    def configure(self, values: dict[str, Any]) -> None:
        """Build the robot and its sim in locals; assign them only when every part is accepted.

        Once running, every parameter is read-only but watchdog_interfaces and the timeouts and
        rates, which are read where used."""
        watched = watched_interfaces(values["watchdog_interfaces"])
        if hasattr(self, "robot"):
            self.watched = watched
            return
        check_realtime_options(values)
        robot = load_robot(values)
        dynamics = RigidBodyDynamics(robot, values["substeps"])
        frame = values["end_effector_frame"] or robot.default_end_effector
        try:
            inverse_kinematics = InverseKinematics(
                robot,
                frame,
                values["ik_position_tolerance"],
                values["ik_orientation_tolerance"],
                position_only=values["ik_position_only"],
            )
        except ValueError as error:
            raise ValueError(f"end_effector_frame: {error}") from error
        try:
            world = world_named(values["world"])
        except WorldError as error:
            raise ValueError(f"world: {error}") from error
        sensor_frame = ""
        if values["wrench_sensor"]:
            sensor_frame = values["wrench_sensor_frame"] or frame
            if sensor_frame not in robot.frame_names:
                raise ValueError(f"wrench_sensor_frame: the robot has no frame '{sensor_frame}'")
        contact = ContactModel(robot, world, frame, sensor_frame or None, values["contact_slip_velocity"])
        wrench_sensor = None
        if sensor_frame:
            try:
                wrench_sensor = WrenchSensor(
                    values["dt"],
                    values["wrench_force_noise_std"],
                    values["wrench_torque_noise_std"],
                    values["wrench_bias"] or None,
                    values["wrench_filter_time_constant"],
                    values["wrench_noise_seed"],
                )
            except ValueError as error:
                raise ValueError(f"wrench sensor: {error}") from error
        drives = None
        if values["lower_level_control"]:
            drives = CascadedDrives(
                robot, DriveGains.for_robot(robot), values["dt"] / values["substeps"], model=dynamics.model
            )
        sim = SimulatedRobot(
            robot,
            values["dt"],
            values["initial_positions"] or None,
            values["enforce_joint_limits"],
            dynamics=dynamics,
            inverse_kinematics=inverse_kinematics,
            drives=drives,
            contact=contact,
            wrench_sensor=wrench_sensor,
        )
        self.robot, self.base_frame, self.sim, self.watched = robot, robot.base_frame, sim, watched
        self.world, self.sensor_frame = world, sensor_frame

    def _watched_names(self) -> str:
        return ", ".join(interface.value for interface in Interface if interface in self.watched) or "no interface"

    # Commands -------------------------------------------------------------------------
    def _refuse(self, interface: Interface, reason: str) -> None:
        self.last_rejection = f"{interface.value}: {reason}"
        self.refusal_warnings.warning(f"command refused: {self.last_rejection}")

    def on_command_bytes(self, interface: Interface, setter: Callable[[object], None], data: bytes) -> None:
        """A command as the CDR bytes of a Float64MultiArray (a raw subscription): decoded, then `on_command`."""
        try:
            values = self.command_decoder.data(data).copy()  # the sim may keep it: not a view of the bytes
        except CodecError as error:
            self.sim.counters[interface].rejected += 1
            self._refuse(interface, str(error))
            return
        if self.lockstep and not self._answers_this_state(data):
            return
        self.on_command(interface, setter, values)

    def _answers_this_state(self, data: bytes) -> bool:
        """False for a repeated answer to an earlier state (its first answer was late and taken)."""
        state_ns = answered_state_ns(data)
        if state_ns is None:
            return True
        if state_ns == self.sim.time_ns:
            self.repeats_taken += 1
            return True
        self.repeats_ignored += 1
        return False

    def on_command(self, interface: Interface, setter: Callable[[object], None], values: object) -> None:
        before = self.sim.interface, self.sim.holding
        steps = self.sim.steps
        try:
            setter(values)
            self.accepted(*before)
        except CommandRejected as error:
            self._refuse(interface, str(error))
        except Exception:
            self._stop_on_internal_error(f"the {interface.value} command", steps)

    def on_pose_command(self, message: PoseStamped) -> None:
        try:
            if message.header.frame_id not in ("", self.base_frame):
                raise MessageRejected(f"frame_id '{message.header.frame_id}' is not '{self.base_frame}'")
            target = pose_reference(message.pose)
        except MessageRejected as error:
            self.sim.counters[Interface.POSE].rejected += 1
            self._refuse(Interface.POSE, str(error))
            return
        before = self.sim.interface, self.sim.holding
        steps = self.sim.steps
        try:
            self.sim.set_pose_command(target)
            self.accepted(*before)
        except CommandRejected as error:
            self._refuse(Interface.POSE, str(error))
        except Exception:
            self._stop_on_internal_error("the pose command", steps)

    def on_external_wrench(self, message: WrenchStamped) -> None:
        """A push: checked (a known frame, finite values) and held by the sim; refused with the reason."""
        try:
            frame = message.header.frame_id or self.base_frame
            if frame not in self.robot.frame_names:
                raise MessageRejected(f"frame_id '{frame}' is not a frame of {self.robot.name}")
            force, torque = wrench_vectors(message.wrench)
            self.sim.set_external_wrench(
                ExternalWrench(self.robot.frame_id(frame), force, torque),
                self.parameter_values["external_wrench_timeout"],
            )
        except MessageRejected as error:
            self.sim.push_counters.rejected += 1
            self._refuse_push(str(error))
        except CommandRejected as error:
            self._refuse_push(str(error))
        except Exception:
            self.internal_errors.record("the external wrench")

    def _refuse_push(self, reason: str) -> None:
        self.last_push_rejection = reason
        self.refusal_warnings.warning(f"external_wrench refused: {reason}")

    def _stop_on_internal_error(self, where: str, steps: int) -> None:
        """A bug, not the input: logged and counted; the robot stops and holds (the watchdog's
        stop). In lockstep the step the command was for is still taken, so the graph goes on."""
        self.internal_errors.record(where)
        try:
            self.sim.expire()
            if self.lockstep and self.sim.steps == steps:
                self.sim.step()
                self.publish_state()
        except Exception:
            self.internal_errors.record(f"stopping after an error in {where}")

    def accepted(self, interface_before: Interface, holding_before: bool) -> None:
        """A command was taken: log the transitions it made; in lockstep, step."""
        self.last_command_wall = time.monotonic()
        interface = self.sim.interface
        if holding_before:
            self.get_logger().info(f"watchdog cleared by a {interface.value} command")
        if interface is not interface_before:
            self.get_logger().info(f"interface: {interface_before.value} -> {interface.value}")
        if self.lockstep:
            self.step()
            self.publish_state()
        self.internal_errors.cleared()

    # Time -------------------------------------------------------------------------------
    def realtime_step(self) -> None:
        steps = self.sim.steps
        try:
            if self.sim.interface in self.watched and not self.sim.holding and self.sim.counters.accepted:
                quiet = time.monotonic() - self.last_command_wall
                if quiet > self.parameter_values["command_timeout"]:
                    self.get_logger().warning(
                        f"no {self.sim.interface.value} command for {quiet:.3f} s (command_timeout "
                        f"{self.parameter_values['command_timeout']} s): the watchdog stops the robot"
                    )
                    self.watchdog_trips += 1
                    self.sim.expire()
            self.step()
            self.publish_state()
        except Exception:
            self._stop_on_internal_error("the realtime step", steps)
            return
        self.internal_errors.cleared()

    def step(self) -> None:
        """One step of the sim, logged at debug."""
        self.sim.step()
        if self.debug_steps:
            self.get_logger().debug(
                f"t = {self.sim.time:.6f} s, {self.sim.interface.value}{' (holding)' if self.sim.holding else ''}: "
                f"q = {np.array2string(self.sim.q, precision=6)}"
            )

    def resend_if_idle(self) -> None:
        if time.monotonic() - self.last_publish_wall < self.parameter_values["lockstep_resend_period"]:
            return
        steps = self.sim.steps
        self._take_waiting_commands()
        if self.sim.steps == steps:
            self.publish_state()

    def _take_waiting_commands(self) -> None:
        """Take, oldest first, the commands still waiting in the command subscriptions.

        The EventsExecutor takes as many messages as the middleware's new-message event counts;
        a command whose event is missed stays in the subscription, and in lockstep no later
        command comes to bring it out. A message whose event is merely queued is taken here
        once: the executor's take then finds nothing."""
        for subscription in self.command_subscriptions:
            while True:
                with subscription.handle:
                    taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
                if taken is None:
                    break
                self.commands_found_waiting += 1
                subscription.callback(taken[0])

    def publish_state(self) -> None:
        stamp_ns = self.sim.time_ns if self.lockstep else self.get_clock().now().nanoseconds
        stamp = Stamp.from_ns(stamp_ns)
        if self.lockstep:
            self.clock_publisher.publish(encode_clock(stamp))
        sim = self.sim
        if self.wrench_publisher is not None:  # before the state, so a controller stepping on the state has it
            self.wrench_publisher.publish(self.wrench_encoder.encode(stamp, sim.measured_wrench))
        self.state_publisher.publish(self.state_encoder.encode(stamp, sim.q, sim.velocity, sim.effort))
        now = time.monotonic()
        if self.tf is not None and self._tf_due(now):
            self._publish_tf(time_msg(stamp_ns))
        self.last_publish_wall = now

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

    def _tf_due(self, now: float) -> bool:
        """/tf goes with every state in real time, at most lockstep_tf_rate a wall second in lockstep,
        and only while someone subscribes: with no reader nothing goes on the wire, and building
        the message (FK, a transform per link, serialization) costs about as much as a step."""
        if self.lockstep:
            if now - self.last_tf_wall < 1.0 / self.parameter_values["lockstep_tf_rate"]:
                return False
            self.last_tf_wall = now  # asked again one period later, reader or not
        return self.tf.get_subscription_count() > 0

    def _publish_tf(self, stamp: Any) -> None:
        pin.framesForwardKinematics(self.robot.model, self.tf_data, self.sim.q)
        self._set_transforms(self.tf_message.transforms, self.tf_pairs, stamp)
        self.tf.publish(self.tf_message)

    @property
    def watchdog_tripped(self) -> bool:
        return self.sim.holding

    def report(self) -> tuple[int, str, dict[str, Any]]:
        counters = self.sim.counters
        interaction, pushes = self.sim.interaction, self.sim.push_counters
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
            "watchdog_trips": self.watchdog_trips,
            "repeated_commands_taken": self.repeats_taken,
            "repeated_commands_ignored": self.repeats_ignored,
            "commands_found_waiting": self.commands_found_waiting,
            "joint_limits_enforced": self.sim.enforce_limits,
            "lower_level_control": self.sim.drives is not None,
            "world": self.parameter_values["world"],
            "world_objects": len(self.world.objects),
            "contacts": len(interaction.contacts),
            "max_penetration": f"{interaction.max_penetration:.6g}",
            "contact_steps": self.sim.contact_steps,
            "wrench_sensor_frame": self.sensor_frame,
            "measured_wrench": " ".join(f"{value:.4g}" for value in self.sim.measured_wrench),
            "external_wrench_active": self.sim.push is not None,
            "external_wrenches": f"{pushes.accepted} accepted, {pushes.rejected} refused",
            "last_external_wrench_refusal": self.last_push_rejection,
            "internal_errors": self.internal_errors.count,
            "last_internal_error": self.internal_errors.last,
        }
        for interface in Interface:
            c = counters[interface]
            values[f"{interface.value}_commands"] = f"{c.accepted} accepted, {c.rejected} rejected, {c.clamped} clamped"
        if self.internal_errors.failing:
            return ERROR, f"internal error, the robot stopped and holds: {self.internal_errors.last}", values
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
    return run_node(RobotSimNode, args, SCHEMA)


if __name__ == "__main__":
    raise SystemExit(main())
