"""kinematic_controller: the notes' kinematic control law as a ROS 2 node.

Takes `joint_states`, and a target from `reference` (trajectory_msgs/MultiDOFJointTrajectory:
pose, twist and acceleration samples, stamped) or `target_pose` (geometry_msgs/PoseStamped,
constant, zero feedforward); the last of the two to arrive is followed. For each new state
it computes u = J_r^{+(eps)} (F(r) - dr/dt) and publishes `velocity_commands` and
`task_error` (r).

With use_sim_time (the sim in lockstep) it answers each state once, with the reference
sample stamped at the state's own time, waiting for that sample if it has not come yet;
the graph then computes exactly what the core loop computes. In wall time it uses the
newest sample not later than the state.
"""

from __future__ import annotations

from time import monotonic
from typing import Any

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

from control_core.control.assembly import build_law, build_output, build_recovery, build_supervisor, task_settings
from control_core.control.configuration import (
    CONTROL_FUNCTIONS,
    TASK_TYPES,
    TASKS,
)
from control_core.control.control_law import DEFAULT_DAMPING, KinematicControlLaw
from control_core.control.outputs import limit_velocity
from control_core.model.manipulability import frame_manipulability
from control_core.model.robot_model import Kinematics
from control_core.references.pose_reference import PoseReference
from control_core.references.reference_buffer import ReferenceBuffer
from control_core.time import seconds
from ros_adapters.joint_order import JointOrder
from ros_adapters.messages import (
    MessageRejected,
    float_array,
    joint_reference_samples,
    pose_reference,
    reference_samples,
    time_ns,
)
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

PARAMETERS = ROBOT_PARAMETERS + (
    ParameterSpec("end_effector_frame", "", "The frame the task acts on; empty: the URDF's last frame."),
    ParameterSpec("task", "pose", "The task function r(q, t), when `tasks` is empty.", choices=TASKS),
    ParameterSpec(
        "tasks",
        [],
        "Names of a stack of tasks r = [r_1; r_2; ...], each set by <name>.type, <name>.frames, "
        "<name>.aligned_axis, <name>.offset, <name>.gain, <name>.saturation, <name>.tolerance; "
        "empty: the single `task`.",
        read_only=True,
        empty_type=Parameter.Type.STRING_ARRAY,
    ),
    ParameterSpec("position_components", "xyz", "For task partial_pose: the rows of s_e - s_d kept."),
    ParameterSpec("aligned_axes", "xyz", "For task partial_pose: the axes whose 1 - a_d^T a_e rows are kept."),
    ParameterSpec(
        "aligned_axis",
        "z",
        "For task position_and_axis: the frame axis aligned with the reference's.",
        choices=("x", "y", "z"),
    ),
    ParameterSpec("control_function", "linear", "F(r), per component.", choices=CONTROL_FUNCTIONS),
    ParameterSpec("gain", 2.0, "K of the linear and arctan F, A of the power F [1/s].", minimum=1e-9, maximum=1e6),
    ParameterSpec("saturation", 0.25, "A of the saturated F [unit of r per s].", minimum=1e-9, maximum=1e6),
    ParameterSpec("tolerance", 0.01, "w_tol of the saturated F [unit of r].", minimum=1e-12, maximum=1e6),
    ParameterSpec("sharpness", 1.0, "A of the arctan F = -gain arctan(A r).", minimum=1e-12, maximum=1e6),
    ParameterSpec("exponent", 0.5, "n of the power F = -gain |r|^(n-1) r.", minimum=1e-3, maximum=10.0),
    ParameterSpec(
        "damping",
        DEFAULT_DAMPING,
        "eps of the damped pseudoinverse (with singularity_robust: eps away from singularities, may be 0).",
        minimum=0.0,
        maximum=1e6,
    ),
    ParameterSpec(
        "output_interface",
        "velocity",
        "The robot interface commanded: velocity (u), position (q_0 + integral of u) or effort "
        "(computed torque along that reference).",
        choices=("velocity", "position", "effort"),
        read_only=True,
    ),
    ParameterSpec(
        "command_period",
        0.01,
        "dt [s] of the position and effort outputs (the robot's cycle).",
        minimum=1e-6,
        maximum=1.0,
        read_only=True,
    ),
    ParameterSpec("limit_velocity", True, "Scale u down, keeping its direction, to the URDF velocity limits."),
    ParameterSpec("effort_kp", 400.0, "Effort output: Kp [1/s^2] of computed torque.", minimum=1e-9, maximum=1e9),
    ParameterSpec("effort_kd", 40.0, "Effort output: Kd [1/s] of computed torque.", minimum=0.0, maximum=1e9),
    ParameterSpec("convergence_tolerance", 1e-3, "Converged when every |r_i| is below this.", minimum=0.0, maximum=1e6),
    ParameterSpec(
        "singularity_robust",
        False,
        "Damping that grows as the smallest singular value of the task's motion Jacobian (J_r; with axis rows "
        "the frame's J_v rows and J_w) falls below damping_threshold "
        "(eps = damping + damping_max (1 - (sigma_min / threshold)^2)).",
    ),
    ParameterSpec("damping_threshold", 0.05, "sigma_min below which the damping grows.", minimum=1e-9, maximum=1e3),
    ParameterSpec("damping_max", 0.05, "The damping added at sigma_min = 0.", minimum=0.0, maximum=1e3),
    ParameterSpec(
        "secondary_objective",
        "none",
        "A motion in the null space of the task: none, joint_centring, limit_distance or manipulability.",
        choices=("none", "joint_centring", "limit_distance", "manipulability"),
    ),
    ParameterSpec("secondary_gain", 0.5, "Gain of the secondary objective.", minimum=1e-9, maximum=1e6),
    ParameterSpec(
        "manipulability_rate",
        10.0,
        "Wall Hz of the `manipulability` topic: Yoshikawa's w and the velocity ellipsoid's semi-axes of J_v.",
        minimum=0.1,
        maximum=1000.0,
        read_only=True,
    ),
    ParameterSpec(
        "failure_detection",
        False,
        "Detect a stalled task error and apply the notes' remedy: a short random joint motion, then the law again.",
    ),
    ParameterSpec(
        "stall_window",
        1.0,
        "Stalled: ||r|| fell by less than stall_min_decrease in this time [s].",
        minimum=1e-3,
        maximum=3600.0,
    ),
    ParameterSpec(
        "stall_min_decrease", 0.05, "The fraction ||r|| must fall by per window.", minimum=1e-6, maximum=0.999
    ),
    ParameterSpec("recovery_duration", 0.5, "Length of the random motion [s].", minimum=1e-3, maximum=60.0),
    ParameterSpec(
        "recovery_amplitude", 1.0, "Peak joint speed of the random motion [rad/s].", minimum=1e-6, maximum=100.0
    ),
    ParameterSpec("supervise", False, "Stop before a joint-limit margin or an obstacle's safety distance is crossed."),
    ParameterSpec(
        "joint_limit_margin",
        0.05,
        "Supervision: distance kept from each position limit [rad or m].",
        minimum=0.0,
        maximum=10.0,
    ),
    ParameterSpec("obstacles", [], "Supervision: spheres x, y, z, radius [m], four numbers each."),
    ParameterSpec(
        "safety_distance", 0.05, "Supervision: least clearance from an obstacle [m].", minimum=0.0, maximum=100.0
    ),
    ParameterSpec(
        "supervised_frames",
        [],
        "Supervision: frames kept clear of the obstacles; empty: the end effector.",
        empty_type=Parameter.Type.STRING_ARRAY,
    ),
)

TARGET_POSE, REFERENCE, JOINT_REFERENCE = "target_pose", "reference", "joint_reference"

#: In wall time, joint_states that resume after this long a silence (and after more than five
#: of their own previous intervals) are a new state stream: a restarted sim, a link back up.
NEW_STREAM_GAP = 0.5  # [s]


class KinematicControllerNode(ConfiguredNode):
    def __init__(self, **kwargs: Any) -> None:
        self.law: KinematicControlLaw | None = None
        self.start_positions: np.ndarray | None = None
        super().__init__("kinematic_controller", PARAMETERS, **kwargs)
        self.exact_sync = bool(self.get_parameter("use_sim_time").value)
        self.joint_order = JointOrder(self.robot.joint_names)
        self.kinematics = Kinematics(self.robot)
        self.references = ReferenceBuffer()
        self.constant_target: PoseReference | None = None
        self.source: str | None = None
        self.pending_state: tuple[int, np.ndarray, np.ndarray | None] | None = None
        self.velocity_scale = 1.0
        self.supervision_reason = ""
        self.last_manipulability: float | None = None
        self.last_answered_ns: int | None = None
        self.last_state_wall: float | None = None  # [s] monotonic, when the last state came
        self.state_interval = 0.0  # [s] between the last two states
        self.last_task_value: np.ndarray | None = None
        self.cycles = 0
        self.rejected = {"joint_states": 0, REFERENCE: 0, TARGET_POSE: 0, JOINT_REFERENCE: 0}
        self.last_rejection = ""
        self.command_publisher = self.create_publisher(Float64MultiArray, f"{self.output.interface}_commands", 10)
        self.error_publisher = self.create_publisher(Float64MultiArray, "task_error", 10)
        # In wall time only the newest state matters (a backlog would be answered late);
        # in lockstep every state is one step and is answered once.
        self.create_subscription(JointState, "joint_states", self.on_joint_states, 10 if self.exact_sync else 1)
        self.create_subscription(MultiDOFJointTrajectory, "reference", self.on_reference, 10)
        self.create_subscription(JointTrajectory, "joint_reference", self.on_joint_reference, 10)
        self.create_subscription(PoseStamped, "target_pose", self.on_target_pose, 10)
        self.manipulability_publisher = self.create_publisher(Float64MultiArray, "manipulability", 10)
        self.create_timer(
            1.0 / self.parameter_values["manipulability_rate"], self.publish_manipulability, clock=rclpy.clock.Clock()
        )
        self.diagnostics = Diagnostics(self, self.report)
        self.get_logger().info(f"{self.law!r}; {'lockstep (sim time)' if self.exact_sync else 'wall time'}")

    def more_parameters(self, values: dict[str, Any]) -> list[ParameterSpec]:
        """<name>.* for each task of the stack; F's parameters default to the global ones."""
        specs = []
        for name in values["tasks"]:
            specs += [
                ParameterSpec(f"{name}.type", "pose", "The kind of this task.", choices=TASK_TYPES),
                ParameterSpec(
                    f"{name}.frames",
                    [],
                    "One frame (pose types; empty: the URDF's last) or two (relative_position, midpoint).",
                    empty_type=Parameter.Type.STRING_ARRAY,
                ),
                ParameterSpec(f"{name}.aligned_axis", "z", "For position_and_axis.", choices=("x", "y", "z")),
                ParameterSpec(f"{name}.position_components", "xyz", "For partial_pose: rows of s_e - s_d."),
                ParameterSpec(f"{name}.aligned_axes", "xyz", "For partial_pose: the axis rows."),
                ParameterSpec(f"{name}.offset", [], "relative_position's s_ab0 [m]; empty: from the first state."),
                ParameterSpec(f"{name}.gain", values["gain"], "This task's gain.", minimum=1e-9, maximum=1e6),
                ParameterSpec(f"{name}.saturation", values["saturation"], "This task's A.", minimum=1e-9, maximum=1e6),
                ParameterSpec(
                    f"{name}.tolerance", values["tolerance"], "This task's w_tol.", minimum=1e-12, maximum=1e6
                ),
            ]
        return specs

    def configure(self, values: dict[str, Any]) -> None:
        if not hasattr(self, "robot"):
            self.robot = load_robot(values)
        self.base_frame = self.robot.base_frame
        self.stack_settings = task_settings(values)
        self.end_effector_frame = values["end_effector_frame"] or self.robot.default_end_effector
        self.build_law(values)
        self.supervisor = build_supervisor(self.robot, values, self.end_effector_frame)
        self.output = build_output(self.robot, values, getattr(self, "output", None))

    def build_law(self, values: dict[str, Any]) -> None:
        """The law and its recovery; no law yet while a task waits for the first state's q."""
        self.law = build_law(self.robot, values, self.stack_settings, self.end_effector_frame, self.start_positions)
        self.recovery = build_recovery(values, self.law)

    # Inputs ------------------------------------------------------------------------------
    def _refuse(self, topic: str, reason: str) -> None:
        self.rejected[topic] += 1
        self.last_rejection = f"{topic}: {reason}"
        self.refusal_warnings.warning(topic, f"{topic} refused: {reason}")

    def on_joint_states(self, message: JointState) -> None:
        try:
            q = self.joint_order.positions(message)
            qd = self.joint_order.velocities(message) if self.output.interface == "effort" else None
        except MessageRejected as error:
            self._refuse("joint_states", str(error))
            return
        stamp = time_ns(message.header.stamp)
        if self.exact_sync and self.last_answered_ns is not None:
            if stamp == self.last_answered_ns:
                return  # the sim repeating a state it already has a command for
            if stamp < self.last_answered_ns:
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
        self.output = build_output(self.robot, self.parameter_values, None)
        self.start_positions = None
        self.build_law(self.parameter_values)

    def _take_samples(self, source: str, samples: list[tuple[int, object]]) -> None:
        if self.source != source:
            self.references.clear()  # a pose stream's samples do not serve the joint task, nor back
        for time, sample in samples:
            self.references.add(time, sample)
        self.source = source
        self.try_compute()

    @property
    def joint_space(self) -> bool:
        """True when the task is the joint task, which follows `joint_reference`."""
        return self.parameter_values["task"] == "joint" and not self.stack_settings

    def on_joint_reference(self, message: JointTrajectory) -> None:
        try:
            if not self.joint_space:
                raise MessageRejected("this controller's task is not the joint task (task:=joint)")
            samples = joint_reference_samples(message, self.robot.joint_names)
        except MessageRejected as error:
            self._refuse(JOINT_REFERENCE, str(error))
            return
        self._take_samples(JOINT_REFERENCE, samples)

    def on_reference(self, message: MultiDOFJointTrajectory) -> None:
        try:
            if self.joint_space:
                raise MessageRejected("the joint task follows joint_reference, not a pose reference")
            if message.joint_names and list(message.joint_names) != [self.end_effector_frame]:
                raise MessageRejected(
                    f"it is for frame(s) {list(message.joint_names)}, this controller drives "
                    f"'{self.end_effector_frame}'"
                )
            if message.header.frame_id not in ("", self.base_frame):
                raise MessageRejected(f"frame_id '{message.header.frame_id}' is not '{self.base_frame}'")
            samples = reference_samples(message)
        except MessageRejected as error:
            self._refuse(REFERENCE, str(error))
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
            self._refuse(TARGET_POSE, str(error))
            return
        self.source = TARGET_POSE
        self.try_compute()

    # The control cycle ---------------------------------------------------------------------
    def reference_for(self, stamp: int) -> PoseReference | None:
        if self.source == TARGET_POSE:
            return self.constant_target
        if self.source in (REFERENCE, JOINT_REFERENCE):
            return self.references.exact(stamp) if self.exact_sync else self.references.latest_at(stamp)
        return None

    def try_compute(self) -> None:
        if self.pending_state is None:
            return
        stamp, q, qd = self.pending_state
        reference = self.reference_for(stamp)
        if reference is None:
            return
        if self.start_positions is None:
            self.start_positions = q
        if self.law is None:  # a task takes its offset from this first state (start_positions)
            self.build_law(self.parameter_values)
            self.get_logger().info(f"{self.law!r}")
        self.kinematics.update(q)
        try:
            step = self._compute(reference, stamp)
        except (ValueError, np.linalg.LinAlgError) as error:  # never die of an input
            self.pending_state = None
            self._refuse("joint_states", f"no command for this state: {error}")
            return
        u = step.command
        if self.parameter_values["limit_velocity"]:
            u, self.velocity_scale = limit_velocity(u, self.robot.velocity_limit)
        if self.supervisor is not None:
            verdict = self.supervisor.check(q, u)
            if not verdict.allowed and verdict.reason != self.supervision_reason:
                self.get_logger().warning(f"supervisor: {verdict.reason}")
            self.supervision_reason = "" if verdict.allowed else verdict.reason
            u = verdict.command
        self.pending_state = None
        self.last_answered_ns = stamp
        if self.exact_sync:
            self.references.drop_before(stamp)
        else:  # keep the sample in use: a stalled stream holds its last reference
            self.references.drop_older_than_latest_at(stamp)
        self.command_publisher.publish(float_array(self.output.command(u, q, qd)))
        self.error_publisher.publish(float_array(step.task_value, ",".join(self.law.task.component_names)))
        self.last_task_value = step.task_value
        self.cycles += 1

    def publish_manipulability(self) -> None:
        """[w, sigma_1, sigma_2, sigma_3] of the end effector's J_v at the last state, for monitoring."""
        if self.start_positions is None or self.robot.nq < 3:  # w of J_v needs 3 <= n joints
            return
        frame = self.robot.frame_id(self.end_effector_frame)
        manipulability = frame_manipulability(self.kinematics, frame)
        self.last_manipulability = manipulability.measure
        values = np.concatenate(([manipulability.measure], manipulability.ellipsoid.semi_axes))
        self.manipulability_publisher.publish(float_array(values, "yoshikawa,sigma_1,sigma_2,sigma_3"))

    def _compute(self, reference: object, stamp: int):
        if self.recovery is None:
            return self.law.compute(self.kinematics, reference)
        state = self.recovery.state
        step = self.recovery.compute(self.kinematics, reference, seconds(stamp))
        if self.recovery.state != state:
            self.get_logger().warning(f"task error {self.recovery.state} (was {state})")
        return step

    def report(self) -> tuple[int, str, dict[str, Any]]:
        values: dict[str, Any] = {
            "law": repr(self.law) if self.law else "waiting for the first state (a task's offset)",
            "output_interface": self.output.interface,
            "velocity_scale": f"{self.velocity_scale:.3g}",
            "target_source": self.source or "none",
            "cycles": self.cycles,
            "rejected_joint_states": self.rejected["joint_states"],
            "rejected_references": self.rejected[REFERENCE],
            "rejected_target_poses": self.rejected[TARGET_POSE],
            "rejected_joint_references": self.rejected[JOINT_REFERENCE],
            "last_rejection": self.last_rejection,
        }
        if self.last_task_value is None:
            waiting = "joint_states" if self.source else "a target on reference or target_pose"
            return WARN, f"waiting for {waiting}", values
        largest = float(np.max(np.abs(self.last_task_value)))
        values["max_abs_task_error"] = f"{largest:.6g}"
        if self.last_manipulability is not None:
            values["manipulability"] = f"{self.last_manipulability:.6g}"
        warnings = []  # most urgent first; every part's values are reported whatever the status
        if self.supervisor is not None:
            values["supervisor_stops"] = self.supervisor.stop_count
            if self.supervision_reason:
                warnings.append(f"stopped by the supervisor: {self.supervision_reason}")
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
        if warnings:
            return WARN, "; ".join(warnings), values
        if largest < self.parameter_values["convergence_tolerance"]:
            return OK, "converged", values
        return OK, "tracking", values


def main(args: list[str] | None = None) -> int:
    return run_node(KinematicControllerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
