"""MoveIt Servo's inputs on kinematic_controller: `~/delta_twist_cmds` and `~/delta_joint_cmds`.

geometry_msgs/TwistStamped: the end effector's twist, its vectors in the axes of
header.frame_id (the base frame, the end-effector frame or any frame of the model; empty:
the base frame), as Servo reads it. control_msgs/JointJog: velocities for the joints named
(a subset; the others are held). Units per `command_in_type`: speed_units (m/s, rad/s) or
unitless (each component in [-1, 1], times scale.linear, scale.rotational, scale.joint).

A command is fresh for less than `incoming_command_timeout` seconds after its header.stamp
(its arrival on the node's clock when the stamp is zero): the robot is still one timeout after
the last command. While one is fresh it takes over from
the task (reference, target_pose, joint_reference): the controller's step tracks the target
the command moves (control_core.control.servo), with its damping rule, velocity limit and
supervisor. When it goes stale the robot stops (at once, or at constant deceleration over
`servo_stop_duration`) and the controller holds the pose (or q) where it stopped, until a new
task target arrives; an old target is not resumed, so the robot
never jumps back to where it was before the teleoperator moved it.

`~/status` (std_msgs/Int8) carries Servo's StatusCode each servo cycle; /diagnostics the same
in words. A command that is malformed (NaN, an unknown frame or joint, lengths that differ,
stale on arrival) is refused with its reason and counted, and changes nothing.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from control_msgs.msg import JointJog
from geometry_msgs.msg import TwistStamped
from std_msgs.msg import Int8

from control_core.control.assembly import build_output, build_servo_steps, build_supervisor
from control_core.control.controller_step import ControllerStep, CycleResult
from control_core.control.servo import (
    JogTarget,
    ServoCommand,
    ServoStatus,
    TwistTarget,
    cycle_status,
    singularity_status,
    twist_in_world,
)
from control_core.control.singularity import smallest_singular_value
from control_core.time import seconds
from ros_adapters.messages import MessageRejected, time_ns

TWIST_INPUT, JOG_INPUT = "delta_twist_cmds", "delta_joint_cmds"


class ServoInputs:
    """The servo part of KinematicControllerNode (a mixin: it uses the node's robot, kinematics,
    parameters, controller and refuse_input)."""

    def init_servo_inputs(self) -> None:
        self.servo_command: ServoCommand | None = None
        self.servo_mode = "off"  # off -> twist | jog -> holding -> off (a new task target)
        self.servo_target: TwistTarget | JogTarget | None = None
        self.servo_status = ServoStatus.NO_WARNING
        self.servo_cycles = 0
        self._servo_last_time: float | None = None
        self._stale_since_ns = 0  # when the command went stale
        self._servo_velocity: tuple[np.ndarray, ...] = ()  # the last commanded (v, w) in world axes, or (qdot,)
        self._servo_sigma_min: float | None = None
        self._servo_steps: tuple[ControllerStep, ControllerStep] | None = None
        self._servo_steps_for: object = None
        self.rejected[TWIST_INPUT] = self.rejected[JOG_INPUT] = 0
        self.status_publisher = self.create_publisher(Int8, "~/status", 10)
        self.create_subscription(TwistStamped, f"~/{TWIST_INPUT}", self.on_delta_twist_cmds, 10)
        self.create_subscription(JointJog, f"~/{JOG_INPUT}", self.on_delta_joint_cmds, 10)

    # Inputs ------------------------------------------------------------------------------
    @property
    def _timeout_ns(self) -> int:
        return round(self.parameter_values["incoming_command_timeout"] * 1e9)

    def _command_time(self, stamp: Any) -> int:
        """The command's time [ns]: its stamp, or its arrival on this node's clock; refused when stale."""
        now = self.get_clock().now().nanoseconds
        time = time_ns(stamp) or now
        if now - time > self._timeout_ns:
            raise MessageRejected(
                f"stamped {seconds(now - time):.3g} s ago, older than incoming_command_timeout "
                f"{seconds(self._timeout_ns):g} s"
            )
        if time - now > self._timeout_ns:  # it would never go stale: a wall-clock stamp on a sim-time node
            raise MessageRejected(
                f"stamped {seconds(time - now):.3g} s ahead of this node's clock (t = {seconds(now):.3f} s); "
                "stamp it with the clock the controller runs on, or 0 for its arrival"
            )
        return time

    def _units(self, values: np.ndarray, scale_name: str, what: str) -> np.ndarray:
        """speed_units as they are; unitless in [-1, 1] times the scale."""
        if not np.all(np.isfinite(values)):
            raise MessageRejected(f"{what} is not finite: {values.tolist()}")
        if self.parameter_values["command_in_type"] == "speed_units":
            return values
        if np.any(np.abs(values) > 1.0):
            raise MessageRejected(f"{what} {values.tolist()} is outside [-1, 1] (command_in_type unitless)")
        return values * self.parameter_values[scale_name]

    def on_delta_twist_cmds(self, message: TwistStamped) -> None:
        try:
            frame = message.header.frame_id
            frame_id = None
            if frame not in ("", self.base_frame):
                try:
                    frame_id = self.robot.frame_id(frame)
                except ValueError as error:
                    raise MessageRejected(f"frame_id '{frame}': {error}") from error
            twist = message.twist
            linear = self._units(np.array([twist.linear.x, twist.linear.y, twist.linear.z]), "scale.linear", "linear")
            angular = self._units(
                np.array([twist.angular.x, twist.angular.y, twist.angular.z]), "scale.rotational", "angular"
            )
            command = ServoCommand("twist", self._command_time(message.header.stamp), linear, angular, frame_id)
        except MessageRejected as error:
            self._refuse_servo(TWIST_INPUT, str(error))
            return
        self.servo_command = command
        self.try_compute()

    def on_delta_joint_cmds(self, message: JointJog) -> None:
        try:
            names = list(message.joint_names)
            if not names:
                raise MessageRejected("joint_names is empty")
            if len(set(names)) != len(names):
                raise MessageRejected(f"joint_names repeats a joint: {names}")
            unknown = [name for name in names if name not in self.robot.joint_names]
            if unknown:
                raise MessageRejected(f"unknown joint(s) {unknown}; this robot has {self.robot.joint_names}")
            if len(message.velocities) != len(names):
                raise MessageRejected(
                    f"{len(message.velocities)} velocities for {len(names)} joint_names "
                    "(velocities are read, displacements are not, as in Servo)"
                )
            given = self._units(np.array(message.velocities, dtype=float), "scale.joint", "velocities")
            velocities = np.zeros(self.robot.nq)
            velocities[[self.robot.joint_names.index(name) for name in names]] = given
            command = ServoCommand("jog", self._command_time(message.header.stamp), velocities=velocities)
        except MessageRejected as error:
            self._refuse_servo(JOG_INPUT, str(error))
            return
        self.servo_command = command
        self.try_compute()

    def _refuse_servo(self, topic: str, reason: str) -> None:
        self.refuse_input(topic, reason)
        self.status_publisher.publish(Int8(data=int(ServoStatus.INVALID)))

    def task_target_arrived(self) -> None:
        """A new reference, target_pose or joint_reference: it ends a stop or a hold (not a fresh command)."""
        if self.servo_mode in ("stopping", "holding"):
            self.get_logger().info(f"a new task target: the task takes over from the servo ({self.servo_mode})")
            self.servo_mode, self.servo_target = "off", None

    def servo_reset(self) -> None:
        """A new state stream: no servo target is built on the old one."""
        self.servo_command, self.servo_mode, self.servo_target = None, "off", None
        self._servo_last_time = self._servo_sigma_min = None

    # The servo cycle ---------------------------------------------------------------------
    def servo_fresh(self, stamp: int) -> bool:
        """A command younger than incoming_command_timeout at the state stamped `stamp` [ns]: the state
        a timeout after the last command is answered with the stop, so the robot is still by then."""
        command = self.servo_command
        return command is not None and stamp - command.time_ns < self._timeout_ns

    def servo_engaged(self, stamp: int) -> bool:
        """True when the state stamped `stamp` [ns] is the servo's: a fresh command, or the hold after one."""
        return self.servo_mode != "off" or self.servo_fresh(stamp)

    def servo_steps(self) -> tuple[ControllerStep, ControllerStep]:
        """The twist and jog steps, rebuilt when the task's step is (parameters, a new stream)."""
        if self._servo_steps is None or self._servo_steps_for is not self.controller:
            values = self.parameter_values
            if self.controller is not None:
                output, supervisor = self.controller.output, self.controller.supervisor
            else:
                output = build_output(self.robot, values, None)
                supervisor = build_supervisor(self.robot, values, self.end_effector_frame)
            self._servo_steps = build_servo_steps(self.robot, values, output, supervisor)
            self._servo_steps_for = self.controller
        return self._servo_steps

    def servo_cycle(self, stamp: int, qd: np.ndarray | None) -> tuple[CycleResult, ControllerStep]:
        """The command for the state `self.kinematics` holds, stamped `stamp`, from the servo's target.

        Modes: twist | jog (a fresh command moves the target) -> stopping (stale, with
        servo_stop_duration T > 0: the last velocity V scaled by 1 - (t - t_stale) / T) -> holding
        (the target set to the measured state and held)."""
        t = seconds(stamp)
        twist_step, jog_step = self.servo_steps()
        kinematics, command = self.kinematics, self.servo_command
        measured = kinematics.placement(self.robot.frame_id(self.end_effector_frame))
        timeout = self.parameter_values["incoming_command_timeout"]
        stop_ns = round(self.parameter_values["servo_stop_duration"] * 1e9)
        slack = self.parameter_values["convergence_tolerance"]
        fresh = self.servo_fresh(stamp)
        if fresh and command.kind != self.servo_mode:  # a new stream of commands: start where the robot is
            self._anchor(command.kind, measured)
            self._servo_last_time = None
            self.get_logger().info(f"servo {command.kind} commands take over at t = {t:.3f} s")
        elif not fresh and self.servo_mode in ("twist", "jog"):
            self.get_logger().info(f"servo command stale at t = {t:.3f} s (timeout {timeout:g} s): stopping")
            self._stale_since_ns = stamp
            self.servo_mode = "stopping"
        if self.servo_mode == "stopping" and stamp - self._stale_since_ns >= stop_ns:
            self._anchor("twist" if isinstance(self.servo_target, TwistTarget) else "jog", measured)
            self.get_logger().info(f"servo stopped at t = {t:.3f} s: holding where the robot is")
            self.servo_mode = "holding"
        dt = 0.0 if self._servo_last_time is None else max(t - self._servo_last_time, 0.0)
        target = self.servo_target
        if self.servo_mode == "holding":
            reference = target.hold()
        else:
            if self.servo_mode == "stopping":  # the last commanded velocity, scaled down
                scale = 1.0 - (stamp - self._stale_since_ns) / stop_ns
                velocity = tuple(scale * v for v in self._servo_velocity)
            else:
                if command.kind == "twist":
                    self.servo_mode = "twist"
                    axes = np.eye(3) if command.frame_id is None else kinematics.placement(command.frame_id).rotation
                    velocity = twist_in_world(axes, command.linear, command.angular)
                else:
                    self.servo_mode = "jog"
                    velocity = (command.velocities,)
                self._servo_velocity = velocity
            if isinstance(target, TwistTarget):
                reference = target.advance(*velocity, dt, measured, timeout, slack)
            else:
                reference = target.advance(*velocity, dt, kinematics.q, timeout, slack)
        step = twist_step if isinstance(target, TwistTarget) else jog_step
        result = step.compute(kinematics, reference, t, qd)
        self._servo_last_time = t
        self.servo_cycles += 1
        self._publish_servo_status(result, step, target)
        return result, step

    def _anchor(self, kind: str, measured: Any) -> None:
        """A new target of `kind` at the measured pose (twist) or q (jog)."""
        if kind == "twist":
            self.servo_target = TwistTarget(measured.translation, measured.rotation)
        else:
            self.servo_target = JogTarget(self.kinematics.q, self.robot.lower, self.robot.upper)

    def _publish_servo_status(self, result: CycleResult, step: ControllerStep, target: object) -> None:
        singularity = ServoStatus.NO_WARNING
        if isinstance(target, TwistTarget) and self.servo_mode != "holding":  # a hold moves nowhere: no warning
            measured = step.law.singularity  # the singularity-robust law's own sigma_min and eps
            if measured is not None:
                sigma_min, damping = measured.sigma_min, measured.damping
            else:
                frame = self.robot.frame_id(self.end_effector_frame)
                sigma_min, damping = smallest_singular_value(self.kinematics.jacobian(frame)), step.law.damping
            singularity = singularity_status(
                sigma_min, damping, self.parameter_values["damping_threshold"], self._servo_sigma_min
            )
            self._servo_sigma_min = sigma_min
        verdict = result.verdict
        self.servo_status = cycle_status(
            None if verdict is None else verdict.allowed,
            "" if verdict is None else verdict.reason,
            result.velocity_scale,
            isinstance(target, JogTarget) and target.at_bound,
            singularity,
        )
        self.status_publisher.publish(Int8(data=int(self.servo_status)))

    def servo_diagnostics(self, values: dict[str, Any]) -> list[str]:
        """Adds the servo's values to /diagnostics; its warning, if any."""
        values["servo_input"] = self.servo_mode
        values["servo_status"] = f"{int(self.servo_status)} {self.servo_status.name}: {self.servo_status.words}"
        values["servo_cycles"] = self.servo_cycles
        values["rejected_twist_commands"] = self.rejected[TWIST_INPUT]
        values["rejected_joint_jogs"] = self.rejected[JOG_INPUT]
        if self.servo_mode != "off" and self.servo_status not in (ServoStatus.NO_WARNING, ServoStatus.INVALID):
            return [f"servo: {self.servo_status.words}"]
        return []
