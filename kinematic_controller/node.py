"""kinematic_controller: the notes' kinematic control law as a ROS 2 node.

Takes `joint_states`, and a target from `reference` (trajectory_msgs/MultiDOFJointTrajectory:
pose, twist and acceleration samples, stamped) or `target_pose` (geometry_msgs/PoseStamped,
constant, zero feedforward); the last of the two to arrive is followed. For each new state
it computes u = J_r^{+(eps)} (F(r) - dr/dt) and publishes `velocity_commands` and
`task_error` (r).

With `force_control` (notes 001) it also takes `wrench` (the wrist sensor) and
`wrench_reference` (f_ref), and runs admittance or hybrid force/position on the pose
reference, or impedance on the effort output (control_core.control.force_step). `wrench`
comes at the state rate, on a raw subscription: with force control on, each message is
decoded, checked and refused or kept as it comes; with force_control none only its bytes are
kept, and the newest is read (checked, refused and counted as then) when force control is
turned on, so a bad sensor message is counted only while force control uses the sensor.

With use_sim_time (the sim in lockstep) it answers each state once, with the reference
sample stamped at the state's own time, waiting for that sample if it has not come yet;
the graph then computes exactly what the core loop computes. The sim repeating a state it
has answered has not taken the answer (lost, refused or late): the same command goes again,
marked with the state's time (ros_adapters.lockstep.CommandPublisher, as joint_trajectory_controller
and lqr_controller do), which the sim takes only at that state; /diagnostics counts them
(`repeated_answers`).
In wall time it uses the newest sample not later than the state.

The cycle itself (law, recovery, velocity limit, supervisor, output) is the core's
ControllerStep, built by `build_controller` from the parameters; this node converts
messages, picks the reference sample, calls the step and publishes. A state the step cannot
take is refused input; any other exception in a cycle is a bug: logged with its traceback,
counted as `internal_errors` in /diagnostics (ERROR while the last cycle failed), and the
robot is sent the step's stop command for that cycle (Output.stop: zero velocity, the
measured q held, or the braking gravity-holding torque).

MoveIt Servo's inputs, `~/delta_twist_cmds` and `~/delta_joint_cmds`, take over from the task
while fresh and hold the robot where it stopped after (kinematic_controller/servo_inputs.py).

The topics of every cycle go through ros_adapters.codecs, with no message objects:
joint_states, reference and joint_reference come in on raw subscriptions, decoded from their
CDR bytes (bytes that do not decode are refused input), and the commands and task_error go
out as the bytes rclpy would send. A message object handed to one of these callbacks is
serialized first, so it takes the same path.
"""

from __future__ import annotations

from time import monotonic
from typing import Any

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.logging import LoggingSeverity
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

from control_core.control.assembly import build_controller, task_settings
from control_core.control.control_law import KinematicControlLaw
from control_core.control.controller_step import ControllerStep, CycleResult
from control_core.control.failure_detection import RecoveringLaw
from control_core.control.force_control import ForceSample, Impedance, ReferenceShaping
from control_core.control.force_step import ForceControlledStep, FrameWrench, build_force_part
from control_core.control.supervision import Supervisor
from control_core.metrics import largest_magnitude
from control_core.model.manipulability import frame_manipulability
from control_core.model.robot_model import Kinematics
from control_core.references.pose_reference import PoseReference
from control_core.references.reference_buffer import ReferenceBuffer
from control_core.time import seconds
from kinematic_controller.force_parameters import FORCE_PARAMETERS
from kinematic_controller.parameters import PARAMETERS, SCHEMA, task_parameters
from kinematic_controller.servo_inputs import ServoInputs
from ros_adapters.codecs import (
    JOINT,
    MULTI_DOF,
    CodecError,
    Float64MultiArrayPublisher,
    JointStateDecoder,
    TrajectoryDecoder,
    decode_wrench_stamped,
)
from ros_adapters.joint_order import JointOrder
from ros_adapters.lockstep import CommandPublisher
from ros_adapters.messages import MessageRejected, float_array, joint_samples, pose_reference, pose_samples
from ros_adapters.node_support import (
    ERROR,
    OK,
    WARN,
    ConfiguredNode,
    Diagnostics,
    InternalErrors,
    ParameterSpec,
    load_robot,
    run_node,
    wire_bytes,
)
from ros_adapters.realtime import apply_realtime_options, check_realtime_options
from ros_adapters.wrench import checked_wrench, wrench_vector

TARGET_POSE, REFERENCE, JOINT_REFERENCE = "target_pose", "reference", "joint_reference"
WRENCH, WRENCH_REFERENCE = "wrench", "wrench_reference"
#: The values the force part is built from: it is rebuilt (its state restarted) only when one changes.
FORCE_KEYS = tuple(spec.name for spec in FORCE_PARAMETERS) + (
    "end_effector_frame",
    "output_interface",
    "command_period",
    "task",
    "tasks",
)

#: In wall time, joint_states that resume after this long a silence (and after more than five
#: of their own previous intervals) are a new state stream: a restarted sim, a link back up.
NEW_STREAM_GAP = 0.5  # [s]

#: A measured force above this [N] is reported as contact in /diagnostics.
CONTACT_FORCE = 0.5

#: The `manipulability` topic's layout: w, the velocity ellipsoid's semi-axes, the force ellipsoid's.
MANIPULABILITY_LABELS = "yoshikawa,sigma_1,sigma_2,sigma_3,force_1,force_2,force_3"


class KinematicControllerNode(ServoInputs, ConfiguredNode):
    def __init__(self, **kwargs: Any) -> None:
        self.controller: ControllerStep | None = None
        self.start_positions: np.ndarray | None = None
        self.force_part: ReferenceShaping | Impedance | None = None
        self.force_key: tuple | None = None
        self.unread_wrench: bytes | None = None  # the newest `wrench` bytes not yet decoded
        super().__init__("kinematic_controller", PARAMETERS, **kwargs)
        self.exact_sync = bool(self.get_parameter("use_sim_time").value)
        self.output_interface = self.parameter_values["output_interface"]
        self.joint_order = JointOrder(self.robot.joint_names)
        self.kinematics = Kinematics(self.robot)
        self.references = ReferenceBuffer()
        self.constant_target: PoseReference | None = None
        self.source: str | None = None
        self.pending_state: tuple[int, np.ndarray, np.ndarray | None] | None = None
        self.last_cycle: CycleResult | None = None
        self.phase = "waiting"  # waiting -> tracking <-> converged, logged on change
        self.last_manipulability: float | None = None
        self.last_state_wall: float | None = None  # [s] monotonic, when the last state came
        self.state_interval = 0.0  # [s] between the last two states
        self.cycles = 0
        self.rejected = {"joint_states": 0, REFERENCE: 0, TARGET_POSE: 0, JOINT_REFERENCE: 0}
        self.internal_errors = InternalErrors(self)
        self.command_publisher = CommandPublisher(
            self.create_publisher(Float64MultiArray, f"{self.output_interface}_commands", 10)
        )
        self.error_publisher = Float64MultiArrayPublisher(self.create_publisher(Float64MultiArray, "task_error", 10))
        self.state_decoder = JointStateDecoder()
        self.reference_decoder = TrajectoryDecoder(MULTI_DOF)
        self.joint_reference_decoder = TrajectoryDecoder(JOINT)
        # In wall time only the newest state matters (a backlog would be answered late);
        # in lockstep every state is one step and is answered once.
        depth = 10 if self.exact_sync else 1
        self.create_subscription(JointState, "joint_states", self.on_joint_states, depth, raw=True)
        self.create_subscription(MultiDOFJointTrajectory, "reference", self.on_reference, 10, raw=True)
        self.create_subscription(JointTrajectory, "joint_reference", self.on_joint_reference, 10, raw=True)
        self.create_subscription(PoseStamped, "target_pose", self.on_target_pose, 10)
        self.manipulability_publisher = self.create_publisher(Float64MultiArray, "manipulability", 10)
        self._create_force_inputs()
        self.create_timer(
            1.0 / self.parameter_values["manipulability_rate"], self.publish_manipulability, clock=rclpy.clock.Clock()
        )
        self.init_servo_inputs()
        self.diagnostics = Diagnostics(self, self.report)
        self.get_logger().info(f"{self.controller!r}; {'lockstep (sim time)' if self.exact_sync else 'wall time'}")
        apply_realtime_options(self, self.parameter_values)

    def more_parameters(self, values: dict[str, Any]) -> list[ParameterSpec]:
        """<name>.* for each task of the stack; F's parameters default to the global ones."""
        return [spec for name in values["tasks"] for spec in task_parameters(name, values)]

    def configure(self, values: dict[str, Any]) -> None:
        """Build the whole configuration in locals; swap it in only when every part is accepted."""
        check_realtime_options(values)
        robot = self.robot if hasattr(self, "robot") else load_robot(values)
        stack = task_settings(values)
        end_effector_frame = values["end_effector_frame"] or robot.default_end_effector
        try:
            robot.frame_id(end_effector_frame)  # the manipulability timer reads it, with or without a stack
        except ValueError as error:
            raise ValueError(f"end_effector_frame: {error}") from error
        controller = build_controller(robot, values, self.start_positions, self.controller)
        force_key = tuple(str(values[name]) for name in FORCE_KEYS)
        force_part = self.force_part if force_key == self.force_key else build_force_part(robot, values)
        # Accepted: nothing below can fail.
        self.robot, self.base_frame = robot, robot.base_frame
        self.stack_settings, self.end_effector_frame, self.controller = stack, end_effector_frame, controller
        self.force_part, self.force_key = force_part, force_key

    # What the node reports of its step (read by monitors and tests) -----------------------
    @property
    def law(self) -> KinematicControlLaw | None:
        return None if self.controller is None else self.controller.law

    @property
    def recovery(self) -> RecoveringLaw | None:
        return None if self.controller is None else self.controller.recovery

    @property
    def supervisor(self) -> Supervisor | None:
        return None if self.controller is None else self.controller.supervisor

    @property
    def velocity_scale(self) -> float:
        return 1.0 if self.last_cycle is None else self.last_cycle.velocity_scale

    @property
    def last_task_value(self) -> np.ndarray | None:
        return None if self.last_cycle is None else self.last_cycle.task_value

    # Inputs ------------------------------------------------------------------------------
    def on_joint_states(self, message: bytes | JointState) -> None:
        try:
            state = self.state_decoder.decode(wire_bytes(message))
            names = state.names
            q = self.joint_order.read(names, state.position, "positions")
            qd = (
                self.joint_order.read(names, state.velocity, "velocities")
                if self.output_interface == "effort"
                else None
            )
        except (CodecError, MessageRejected) as error:
            self.refuse_input("joint_states", str(error))
            return
        stamp = state.stamp.ns
        answered_ns = self.command_publisher.answered_ns
        if self.exact_sync and answered_ns is not None:
            if self.command_publisher.answer_again(stamp):
                return
            if stamp < answered_ns:
                self.get_logger().info("sim time went back: a new run; references cleared")
                self.references.clear()
                self.start_over()
        now = monotonic()
        if not self.exact_sync and self.last_state_wall is not None:
            silence = now - self.last_state_wall
            if self.start_positions is not None and silence > max(NEW_STREAM_GAP, 5.0 * self.state_interval):
                self.get_logger().info(f"joint_states resumed after {silence:.2f} s: a new state stream")
                self.start_over()
            else:
                self.state_interval = silence
        self.last_state_wall = now
        self.pending_state = (stamp, q, qd)
        self.try_compute()

    def start_over(self) -> None:
        """A new state stream: no command is built on the old one. The output's integral (position,
        effort) and a task's start pose (relative offsets) are taken anew from its next state."""
        self.start_positions = None
        self.controller = build_controller(self.robot, self.parameter_values, None)  # a fresh output
        self.last_cycle = None
        self._restart_force()
        self.phase = "waiting"
        self.servo_reset()

    def _take_samples(self, source: str, samples: list[tuple[int, object]]) -> None:
        if self.source != source:
            self.references.clear()  # a pose stream's samples do not serve the joint task, nor back
        for time, sample in samples:
            self.references.add(time, sample)
        self.source = source
        self.task_target_arrived()
        self.try_compute()

    @property
    def joint_space(self) -> bool:
        """True when the task is the joint task, which follows `joint_reference`."""
        return self.parameter_values["task"] == "joint" and not self.stack_settings

    def on_joint_reference(self, message: bytes | JointTrajectory) -> None:
        try:
            if not self.joint_space:
                raise MessageRejected("this controller's task is not the joint task (task:=joint)")
            trajectory = self.joint_reference_decoder.decode(wire_bytes(message))
            samples = joint_samples(
                trajectory.stamp.ns, trajectory.joint_names, trajectory.points, self.robot.joint_names
            )
        except (CodecError, MessageRejected) as error:
            self.refuse_input(JOINT_REFERENCE, str(error))
            return
        self._take_samples(JOINT_REFERENCE, samples)

    def on_reference(self, message: bytes | MultiDOFJointTrajectory) -> None:
        try:
            if self.joint_space:
                raise MessageRejected("the joint task follows joint_reference, not a pose reference")
            trajectory = self.reference_decoder.decode(wire_bytes(message))
            if trajectory.joint_names and trajectory.joint_names != (self.end_effector_frame,):
                raise MessageRejected(
                    f"it is for frame(s) {list(trajectory.joint_names)}, this controller drives "
                    f"'{self.end_effector_frame}'"
                )
            if trajectory.frame_id not in ("", self.base_frame):
                raise MessageRejected(f"frame_id '{trajectory.frame_id}' is not '{self.base_frame}'")
            samples = pose_samples(trajectory.stamp.ns, trajectory.points)
        except (CodecError, MessageRejected) as error:
            self.refuse_input(REFERENCE, str(error))
            return
        self._take_samples(REFERENCE, samples)

    def on_target_pose(self, message: PoseStamped) -> None:
        try:
            if self.joint_space:
                raise MessageRejected("the joint task follows joint_reference, not a target pose")
            if message.header.frame_id not in ("", self.base_frame):
                raise MessageRejected(f"frame_id '{message.header.frame_id}' is not '{self.base_frame}'")
            self.constant_target = pose_reference(message.pose)
        except MessageRejected as error:
            self.refuse_input(TARGET_POSE, str(error))
            return
        self.source = TARGET_POSE
        self.task_target_arrived()
        self.try_compute()

    # The control cycle ---------------------------------------------------------------------
    def reference_for(self, stamp: int) -> PoseReference | None:
        if self.source == TARGET_POSE:
            return self.constant_target
        if self.source in (REFERENCE, JOINT_REFERENCE):
            return self.references.exact(stamp) if self.exact_sync else self.references.latest_at(stamp)
        return None

    def try_compute(self) -> None:
        """Answer the pending state once its reference sample is here."""
        if self.pending_state is None:
            return
        stamp, q, qd = self.pending_state
        servo = self.servo_engaged(stamp)  # a fresh Servo command, or the hold after one
        reference = None if servo else self.reference_for(stamp)
        if reference is None and not servo:
            return
        self.pending_state = None
        if self.start_positions is None:
            self.start_positions = q
        try:
            self.kinematics.update(q)
            if servo:
                result, step = self.servo_cycle(stamp, qd)
            else:
                if self.controller is None:  # a task takes its offset from this first state (start_positions)
                    self.controller = build_controller(self.robot, self.parameter_values, q)
                    self.get_logger().info(f"{self.controller!r}")
                result, step = self._compute_cycle(reference, stamp, qd), self.controller
        except Exception:  # not the input's fault: a bug; stop the robot for this cycle
            self.internal_errors.record("the control cycle")
            self._answered(stamp, self._stop_command(q, qd))
            return
        self.internal_errors.cleared()
        self._answered(stamp, result.command)
        self.error_publisher.publish(result.task_value, ",".join(step.law.task.component_names))
        self._log_transitions(self.last_cycle, result, stamp)
        self.last_cycle = result
        self.cycles += 1

    def _answered(self, stamp: int, command: np.ndarray) -> None:
        """Publish the state's command and let go of the reference samples it no longer needs."""
        if self.exact_sync:
            self.references.drop_before(stamp)
        else:  # keep the sample in use: a stalled stream holds its last reference
            self.references.drop_older_than_latest_at(stamp)
        self.command_publisher.answer(stamp, command)

    def _stop_command(self, q: np.ndarray, qd: np.ndarray | None) -> np.ndarray:
        """The step's stop (Output.stop); if even that fails, zero velocity or effort, q on position."""
        try:
            if self.controller is not None:
                return self.controller.stop(q, qd)
        except Exception:
            self.internal_errors.record("the stop command")
        return q.copy() if self.output_interface == "position" else np.zeros_like(q)

    def _log_transitions(self, previous: CycleResult | None, result: CycleResult, stamp: int) -> None:
        """Info once per change of phase, failure detection state and supervisor verdict; debug per cycle."""
        logger = self.get_logger()
        largest = largest_magnitude(result.task_value)
        phase = "converged" if largest < self.parameter_values["convergence_tolerance"] else "tracking"
        if phase != self.phase:
            logger.info(f"{self.phase} -> {phase} at t = {seconds(stamp):.3f} s (max |r_i| = {largest:.3g})")
            self.phase = phase
        if result.recovery_state is not None:
            before = previous.recovery_state if previous is not None and previous.recovery_state else "tracking"
            if result.recovery_state != before:
                logger.info(f"task error {before} -> {result.recovery_state} at t = {seconds(stamp):.3f} s")
        if result.verdict is not None:
            was_stopped = previous is not None and previous.verdict is not None and not previous.verdict.allowed
            if not result.verdict.allowed and not was_stopped:
                logger.info(f"supervisor stops the robot: {result.verdict.reason}")
            elif result.verdict.allowed and was_stopped:
                logger.info("supervisor lets the robot move again")
        if logger.is_enabled_for(LoggingSeverity.DEBUG):
            logger.debug(
                f"t = {seconds(stamp):.3f} s: max |r_i| = {largest:.3g}, velocity scale {result.velocity_scale:.3g}, "
                f"command {np.array2string(result.command, precision=4)}"
            )

    def publish_manipulability(self) -> None:
        """[w, sigma_1, sigma_2, sigma_3, 1/sigma_1, 1/sigma_2, 1/sigma_3] of the end effector's J_v at the
        last state, for monitoring: Yoshikawa's w, the velocity ellipsoid's semi-axes and the force
        ellipsoid's along the same axes."""
        if self.start_positions is None or self.robot.nq < 3:  # w of J_v needs 3 <= n joints
            return
        frame = self.robot.frame_id(self.end_effector_frame)
        manipulability = frame_manipulability(self.kinematics, frame)
        self.last_manipulability = manipulability.measure
        ellipsoid = manipulability.ellipsoid
        values = np.concatenate(([manipulability.measure], ellipsoid.semi_axes, ellipsoid.force_semi_axes))
        self.manipulability_publisher.publish(float_array(values, MANIPULABILITY_LABELS))

    def report(self) -> tuple[int, str, dict[str, Any]]:
        values: dict[str, Any] = {
            "law": repr(self.law) if self.law else "waiting for the first state (a task's offset)",
            "output_interface": self.output_interface,
            "velocity_scale": f"{self.velocity_scale:.3g}",
            "target_source": self.source or "none",
            "cycles": self.cycles,
            "repeated_answers": self.command_publisher.repeated_answers,
            "rejected_joint_states": self.rejected["joint_states"],
            "rejected_references": self.rejected[REFERENCE],
            "rejected_target_poses": self.rejected[TARGET_POSE],
            "rejected_joint_references": self.rejected[JOINT_REFERENCE],
            "last_rejection": self.last_rejection,
            "internal_errors": self.internal_errors.count,
            "last_internal_error": self.internal_errors.last,
        }
        self._report_force_inputs(values)
        servo_warnings = self.servo_diagnostics(values)
        if self.internal_errors.failing:
            return ERROR, f"internal error in the last cycle, robot sent a stop: {self.internal_errors.last}", values
        if self.last_cycle is None:
            waiting = "joint_states" if self.source else "a target on reference or target_pose"
            return WARN, f"waiting for {waiting}", values
        cycle = self.last_cycle
        largest = float(np.max(np.abs(cycle.task_value)))
        values["max_abs_task_error"] = f"{largest:.6g}"
        if self.last_manipulability is not None:
            values["manipulability"] = f"{self.last_manipulability:.6g}"
        warnings = servo_warnings  # most urgent first; every part's values are reported whatever the status
        if self.supervisor is not None:
            values["supervisor_stops"] = self.supervisor.stop_count
            if cycle.verdict is not None and not cycle.verdict.allowed:
                warnings.append(f"stopped by the supervisor: {cycle.verdict.reason}")
        if self.recovery is not None:
            values["failure_detection"] = (
                f"{self.recovery.state}, {self.recovery.stall_count} stalls, {self.recovery.recovery_count} recoveries"
            )
            if self.recovery.state != "tracking":
                warnings.append(f"task error stalled: {self.recovery.state}")
        singular = self.law.singularity if self.law is not None else None
        if singular is not None:
            values["sigma_min"], values["damping_used"] = f"{singular.sigma_min:.6g}", f"{singular.damping:.6g}"
            if singular.sigma_min < self.parameter_values["damping_threshold"]:
                warnings.append(f"near a singularity: sigma_min {singular.sigma_min:.3g}, damping raised")
        self._report_force(values, warnings)
        if warnings:
            return WARN, "; ".join(warnings), values
        if largest < self.parameter_values["convergence_tolerance"]:
            return OK, "converged", values
        return OK, "tracking", values

    # Force control (notes 001): the sensor, the reference, the cycle, the report ---------------
    def _create_force_inputs(self) -> None:
        self.measured_wrench: tuple[int, FrameWrench] | None = None  # (stamp [ns], the sensor's wrench)
        self.desired_wrench: FrameWrench | None = None
        self.force_step: ForceControlledStep | None = None
        self.force_sample: ForceSample | None = None
        self.create_subscription(WrenchStamped, WRENCH, self.on_wrench, 10, raw=True)
        self.create_subscription(WrenchStamped, WRENCH_REFERENCE, self.on_wrench_reference, 10)

    def _frame_wrench(self, frame_name: str, vector: np.ndarray) -> FrameWrench:
        """The checked wrench `vector` in the model's frame `frame_name`; MessageRejected with the reason."""
        if not frame_name:
            raise MessageRejected("it has no header.frame_id: the sensor's frame must be named")
        try:
            frame_id = self.robot.frame_id(frame_name)
        except ValueError as error:
            raise MessageRejected(f"frame_id: {error}") from error
        return FrameWrench(frame_id, checked_wrench(vector, self.parameter_values["max_wrench"]))

    def on_wrench(self, message: bytes | WrenchStamped) -> None:
        """The sensor: the wrench on the tool by the environment, in header.frame_id at its origin.

        Read as it comes while force control is on; kept unread while it is off (see the module's docstring)."""
        self.unread_wrench = wire_bytes(message)
        if self.force_part is not None:
            self._read_wrench()

    def _read_wrench(self) -> None:
        """Decode and check the unread sensor bytes: the measured wrench, or refused input."""
        data, self.unread_wrench = self.unread_wrench, None
        try:
            values = decode_wrench_stamped(data)
            wrench = self._frame_wrench(values.frame_id, values.wrench)
        except (CodecError, MessageRejected) as error:
            self.refuse_input(WRENCH, str(error))
            return
        self.measured_wrench = (values.stamp.ns, wrench)

    def on_wrench_reference(self, message: WrenchStamped) -> None:
        """f_ref, held until the next: components in header.frame_id's axes (empty: the base frame)."""
        try:
            self.desired_wrench = self._frame_wrench(message.header.frame_id or self.base_frame, wrench_vector(message))
        except MessageRejected as error:
            self.refuse_input(WRENCH_REFERENCE, str(error))

    def _fresh_wrench(self, stamp: int) -> FrameWrench | None:
        """The newest sensor wrench, or None when there is none or it is older than wrench_timeout."""
        if self.measured_wrench is None:
            return None
        measured_at, wrench = self.measured_wrench
        return wrench if seconds(stamp - measured_at) <= self.parameter_values["wrench_timeout"] else None

    def _compute_cycle(self, reference: PoseReference, stamp: int, qd: np.ndarray | None) -> CycleResult:
        """The step's cycle, through the force part when force_control is on."""
        if self.force_part is None:
            self.force_sample = None
            return self.controller.compute(self.kinematics, reference, seconds(stamp), qd)
        if (
            self.force_step is None
            or self.force_step.step is not self.controller
            or (self.force_part not in (self.force_step.shaping, self.force_step.impedance))
        ):
            shaping = self.force_part if isinstance(self.force_part, ReferenceShaping) else None
            impedance = self.force_part if isinstance(self.force_part, Impedance) else None
            end_effector = self.robot.frame_id(self.end_effector_frame)
            self.force_step = ForceControlledStep(self.controller, end_effector, shaping, impedance)
        if self.unread_wrench is not None:  # force control was just turned on: the sensor's newest bytes
            self._read_wrench()
        measured = self._fresh_wrench(stamp)
        result = self.force_step.compute(self.kinematics, reference, seconds(stamp), qd, measured, self.desired_wrench)
        self.force_sample = self.force_step.last_sample
        return result

    def _restart_force(self) -> None:
        """A new state stream: the force filters start from rest, the old sensor wrench is gone."""
        if isinstance(self.force_part, ReferenceShaping | Impedance):
            self.force_part.reset()
        self.measured_wrench = None
        self.unread_wrench = None
        self.force_sample = None

    def _report_force_inputs(self, values: dict[str, Any]) -> None:
        """The force mode and the refused wrenches, in every report."""
        values["force_control"] = self.parameter_values["force_control"]
        values["rejected_wrenches"] = self.rejected.get(WRENCH, 0)
        values["rejected_wrench_references"] = self.rejected.get(WRENCH_REFERENCE, 0)

    def _report_force(self, values: dict[str, Any], warnings: list[str]) -> None:
        """The force part's last cycle: wrenches (world axes, at the end effector), offset, contact."""
        mode = self.parameter_values["force_control"]
        if mode == "none" or self.force_sample is None:
            return
        sample = self.force_sample
        values["measured_wrench"] = np.array2string(sample.measured, precision=4)
        values["desired_wrench"] = np.array2string(sample.desired, precision=4)
        values["force_offset"] = np.array2string(sample.offset, precision=6)
        values["contact"] = (
            "no sensor wrench"
            if sample.stale
            else ("in contact" if np.linalg.norm(sample.measured[:3]) > CONTACT_FORCE else "free")
        )
        if sample.stale and mode != "impedance":
            warnings.append(
                f"wrench stale or missing (wrench_timeout {self.parameter_values['wrench_timeout']:g} s): {mode} held"
            )


def main(args: list[str] | None = None) -> int:
    return run_node(KinematicControllerNode, args, SCHEMA)


if __name__ == "__main__":
    raise SystemExit(main())
