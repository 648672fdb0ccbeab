"""joint_trajectory_controller: a FollowJointTrajectory server with joint_trajectory_controller's semantics.

What MoveIt (or any trajectory sender) drives a ros2_control arm through, in front of robot_sim:
- action `~/follow_joint_trajectory` (control_msgs/action/FollowJointTrajectory): a goal with the
  joints in any order (a subset with `allow_partial_joints_goal`); interpolated from the robot's
  state now through its points (`control_core.references.trajectory_goal`, `joint_splines`);
  checked against the path and goal tolerances each cycle (`trajectory_tolerances`); feedback
  (desired, actual, error) at `action_monitor_rate`. A new goal preempts the running one (aborted,
  INVALID_GOAL, as JTC reports it); a cancel stops the robot at constant deceleration within
  `stop_duration` (CANCELED). A goal that cannot run is accepted and aborted at once with its
  error code (INVALID_GOAL, INVALID_JOINTS, OLD_HEADER_TIMESTAMP) and a one-line error_string,
  so a client learns why; nothing else changes.
- topic `~/joint_trajectory` (trajectory_msgs/JointTrajectory): the same trajectory without
  monitoring; it replaces the running one (a running goal is aborted).
- `~/controller_state` (control_msgs/msg/JointTrajectoryControllerState): reference, feedback,
  error and output, one per joint state.
- `path_velocity_control` (effort interface): a trajectory is tracked along its path f(s) =
  q_d(t_0 + s T) with its time scaled online (`control_core.control.path_velocity_control`,
  `SplineTiming`): where the effort limits cannot give its torques, its time runs slower rather
  than the robot leaving the path. The tolerances are checked at the scaled time (the path
  tolerances against the reference at that time; goal_time from the end the scaled time
  reaches), as ros2_controllers' scaled joint trajectory controller does, so a goal that is slowed
  is late, not aborted; `speed_scaling_factor` of controller_state is the time's rate, and the
  points' time_from_start (reference, feedback's desired) the scaled time.
Each `joint_states` message is one control cycle: one command on `position_commands`,
`velocity_commands` or `effort_commands` (`command_interfaces`), stamped by the state, so in
lockstep (use_sim_time) the sim steps once per cycle and a run is reproducible. The sim repeating
a state it has answered has not taken the answer (lost, refused or late): the same command goes
again, marked with the state's time (ros_adapters.lockstep.CommandPublisher, as kinematic_controller
and lqr_controller do), which the sim takes only at that state, and nothing else happens (no cycle,
no controller_state); /diagnostics counts them (`repeated_answers`).
"""

from __future__ import annotations

import traceback
from dataclasses import dataclass
from typing import Any

import numpy as np
from control_msgs.action import FollowJointTrajectory
from control_msgs.msg import JointTrajectoryControllerState
from rclpy.action import ActionServer, CancelResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.task import Future
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

from control_core.control.path_velocity_control import PathVelocityControl, SplineTiming
from control_core.control.trajectory_following import TrajectoryFollowing
from control_core.control.trajectory_tolerances import GoalMonitor, SegmentTolerances
from control_core.model.dynamics import RigidBodyDynamics
from control_core.references.joint_reference import JointReference
from control_core.references.joint_splines import JointSpline
from control_core.references.trajectory_goal import ControlledJoints, GoalError, GoalRefused, plan
from control_core.time import seconds
from joint_controllers.trajectory_messages import (
    fill_point,
    fill_tracking,
    joint_tolerances,
    trajectory_points,
    unsupported_parts,
)
from joint_controllers.trajectory_server_parameters import (
    COMMAND_INTERFACES,
    DEFAULT_GAINS,
    PARAMETERS,
    SCHEMA,
    joint_parameters,
)
from ros_adapters.joint_order import JointOrder
from ros_adapters.lockstep import CommandPublisher
from ros_adapters.messages import MessageRejected, duration_msg, time_msg, time_ns
from ros_adapters.node_support import OK, WARN, ConfiguredNode, Diagnostics, ParameterSpec, load_robot, run_node

Result = FollowJointTrajectory.Result
PREEMPTED = "Current goal cancelled due to new incoming action."  # JTC's words


@dataclass
class ActiveGoal:
    """The goal being executed: its handle, its monitor, and the future its execute callback awaits."""

    handle: ServerGoalHandle
    monitor: GoalMonitor
    done: Future
    last_feedback_ns: int


class ScaledTracking:
    """Path velocity control of one trajectory: its time t_s runs at sigma' T instead of 1.

    t_s = t_0 + sigma T while sigma < 1; after the end (sigma = 1 at time t_e) t_s = t_0 + T + (t - t_e).
    """

    def __init__(self, control: PathVelocityControl, timing: SplineTiming) -> None:
        self.control, self.timing = control, timing
        self.ended_ns: int | None = None  # t_e

    def time_ns(self, now: int) -> int:
        """t_s [ns] at the time now [ns]."""
        if self.ended_ns is None:
            return self.timing.time_ns(self.control.sigma)
        return self.timing.spline.end_ns + now - self.ended_ns

    @property
    def rate(self) -> float:
        """dt_s/dt: sigma' T while the path runs, 1 after its end."""
        return 1.0 if self.ended_ns is not None else self.control.sigma_rate * self.timing.duration

    def torque(self, now: int, q: np.ndarray, qd: np.ndarray, dt: float) -> np.ndarray:
        tau = self.control.torque(q, qd, dt)
        if self.ended_ns is None and self.control.sigma >= 1.0:
            self.ended_ns = now
        return tau


class TrajectoryServerNode(ConfiguredNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("joint_trajectory_controller", PARAMETERS, **kwargs)
        self.order = JointOrder(self.robot.joint_names)
        self.state: tuple[int, np.ndarray, np.ndarray] | None = None  # (t [ns], q, qd) of the latest joint_states
        self.exact_sync = bool(self.get_parameter("use_sim_time").value)  # lockstep: one command per state
        self.spline: JointSpline | None = None
        self.active: ActiveGoal | None = None
        self.scaled: ScaledTracking | None = None  # path velocity control of the running trajectory
        self.period = 0.0  # [s] between the last two joint_states
        self.counts = {"goals": 0, "succeeded": 0, "aborted": 0, "canceled": 0, "refused": 0, "topic": 0}
        self.last_refusal = ""
        self.internal_errors = 0
        interface = self.interface
        self.command_publisher = CommandPublisher(self.create_publisher(Float64MultiArray, f"{interface}_commands", 10))
        self.state_publisher = self.create_publisher(JointTrajectoryControllerState, "~/controller_state", 10)
        self.state_message = JointTrajectoryControllerState(joint_names=self.joints.names, speed_scaling_factor=1.0)
        self.feedback_message = FollowJointTrajectory.Feedback(joint_names=self.joints.names)
        self.create_subscription(JointState, "joint_states", self.on_joint_states, 10)
        self.create_subscription(JointTrajectory, "~/joint_trajectory", self.on_trajectory, 10)
        self.action_server = ActionServer(
            self,
            FollowJointTrajectory,
            "~/follow_joint_trajectory",
            execute_callback=self.execute,
            cancel_callback=lambda goal_handle: CancelResponse.ACCEPT,
        )
        self.diagnostics = Diagnostics(self, self.report)
        self.get_logger().info(
            f"{self.robot.name}: joints {self.joints.names} on the {interface} interface; "
            f"action {self.action_server_name}"
        )

    @property
    def action_server_name(self) -> str:
        return f"{self.get_fully_qualified_name()}/follow_joint_trajectory"

    # Parameters -----------------------------------------------------------------------
    def more_parameters(self, values: dict[str, Any]) -> list[ParameterSpec]:
        self.robot = load_robot(values)  # read-only: loaded once
        interface = values["command_interfaces"][0] if values["command_interfaces"] else ""
        return joint_parameters(values["joints"] or self.robot.joint_names, interface)

    def configure(self, values: dict[str, Any]) -> None:
        robot = self.robot
        interfaces = values["command_interfaces"]
        if len(interfaces) != 1 or interfaces[0] not in COMMAND_INTERFACES:
            raise ValueError(f"command_interfaces must be one of {list(COMMAND_INTERFACES)} alone, got {interfaces}")
        if values["path_velocity_control"]:
            if interfaces[0] != "effort" or values["interpolation_method"] != "splines":
                raise ValueError(
                    "path_velocity_control needs command_interfaces [effort] and interpolation_method splines, "
                    f"got {interfaces} and {values['interpolation_method']}"
                )
            if not (np.all(np.isfinite(robot.effort_limit)) and np.all(robot.effort_limit > 0.0)):
                raise ValueError(
                    f"path_velocity_control needs finite effort limits > 0, the URDF has {robot.effort_limit.tolist()}"
                )
        names = values["joints"] or robot.joint_names
        unknown = [name for name in names if name not in robot.joint_names]
        if unknown or len(set(names)) != len(names):
            raise ValueError(f"joints must name distinct joints of {robot.joint_names}, got {names}")
        indices = [robot.joint_names.index(name) for name in names]
        # Joints outside `joints` hold their positions with the interface's default gains.
        p, d = DEFAULT_GAINS[interfaces[0]]
        kp = np.array([values.get(f"gains.{name}.p", p) for name in robot.joint_names])
        kd = np.array([values.get(f"gains.{name}.d", d) for name in robot.joint_names])
        if interfaces[0] == "effort" and not hasattr(self, "dynamics"):
            self.dynamics = RigidBodyDynamics(robot)
        follower = TrajectoryFollowing(interfaces[0], kp, kd, getattr(self, "dynamics", None))
        tolerances = SegmentTolerances.defaults(
            [values[f"constraints.{name}.trajectory"] for name in names],
            [values[f"constraints.{name}.goal"] for name in names],
            values["constraints.stopped_velocity_tolerance"],
            values["constraints.goal_time"],
        )
        # Everything built: take it.
        self.interface = interfaces[0]
        self.joints = ControlledJoints(
            robot.joint_names, list(names), robot.lower, robot.upper, values["allow_partial_joints_goal"]
        )
        self.indices = indices
        self.follower = follower
        self.gains = (kp, kd)
        self.path_velocity_control = values["path_velocity_control"]
        self.default_tolerances = tolerances
        self.feedback_period_ns = round(1e9 / values["action_monitor_rate"])
        self.stop_duration_ns = round(values["stop_duration"] * 1e9)
        self.interpolation = values["interpolation_method"]

    # The control cycle ----------------------------------------------------------------
    def on_joint_states(self, message: JointState) -> None:
        try:
            q, qd = self.order.positions(message), self.order.velocities(message)
        except MessageRejected as error:
            self.refuse("joint_states", str(error))
            return
        now = time_ns(message.header.stamp)
        if self.exact_sync and self.command_publisher.answer_again(now):
            return
        if self.state is not None and now > self.state[0]:
            self.period = seconds(now - self.state[0])  # sigma advances by it (the next one is not known yet)
        self.state = (now, q, qd)
        if self.spline is None:
            self.spline = JointSpline.hold(now, q)
        try:
            scaled = self.scaled if self.scaled is not None and now >= self.scaled.timing.start_ns else None
            trajectory_ns = now if scaled is None else scaled.time_ns(now)
            reference = self.spline.sample(now) if scaled is None else scaled.control.reference()
            if self.active is not None:
                followed = self.spline
                self.supervise(now, trajectory_ns, reference, q, qd)
                if self.spline is not followed:  # a stop: it starts with this cycle's command
                    scaled, trajectory_ns = None, now
                    reference = self.spline.sample(now)
            if scaled is not None and self.period > 0.0:
                command = scaled.torque(now, q, qd, self.period)
            else:
                command = self.follower.command(reference, q, qd)
        except Exception:  # a bug, not the input: say where, and hold the robot for this cycle
            self.internal_errors += 1
            self.get_logger().error(f"internal error, holding the robot:\n{traceback.format_exc()}")
            self.spline, self.scaled = JointSpline.hold(now, q), None
            scaled, trajectory_ns = None, now
            reference = self.spline.sample(now)
            command = self.follower.command(reference, q, qd)
        self.command_publisher.answer(now, command)
        self.publish_state(now, trajectory_ns, 1.0 if scaled is None else scaled.rate, reference, q, qd, command)

    def take(self, spline: JointSpline) -> None:
        """Run `spline` from now on: with path velocity control when it is on and the spline moves
        (holds and the server's own stops are followed on time)."""
        self.spline, self.scaled = spline, None
        if self.path_velocity_control and spline.end_ns > spline.start_ns:
            kp, kd = self.gains
            timing = SplineTiming(spline)
            control = PathVelocityControl(self.dynamics, timing, kp, kd, self.robot.effort_limit, self.period or 1e-3)
            self.scaled = ScaledTracking(control, timing)

    def publish_state(
        self,
        now: int,
        trajectory_ns: int,
        rate: float,
        reference: JointReference,
        q: np.ndarray,
        qd: np.ndarray,
        command: np.ndarray,
    ) -> None:
        i, message = self.indices, self.state_message
        message.header.stamp = time_msg(now)
        message.speed_scaling_factor = rate
        message.reference.time_from_start = duration_msg(max(trajectory_ns - self.spline.start_ns, 0))
        fill_tracking(message.reference, message.feedback, message.error, self.controlled(reference), q[i], qd[i])
        output = command[i]
        if self.interface == "position":
            fill_point(message.output, output)
        elif self.interface == "velocity":
            fill_point(message.output, np.zeros(0), output)
        else:
            fill_point(message.output, np.zeros(0), effort=output)
        self.state_publisher.publish(message)

    def supervise(self, now: int, trajectory_ns: int, reference: JointReference, q: np.ndarray, qd: np.ndarray) -> None:
        """Cancel, the tolerances' outcome (at the trajectory's time t_s [ns], now unless path
        velocity control scales it), feedback: one goal's part of a cycle."""
        active = self.active
        if active.handle.is_cancel_requested:
            self.spline, self.scaled = JointSpline.stop(now, q, qd, self.stop_duration_ns), None
            self.finish("canceled", Result.SUCCESSFUL, "canceled: the robot stops within stop_duration")
            return
        outcome = active.monitor.check(trajectory_ns, reference, q, qd)
        if outcome is None:
            if now - active.last_feedback_ns >= self.feedback_period_ns:
                active.last_feedback_ns = now
                self.publish_feedback(now, trajectory_ns, reference, q, qd)
            return
        if outcome.error is None:
            self.finish("succeeded", Result.SUCCESSFUL, "")
            return
        if outcome.error is GoalError.PATH_TOLERANCE_VIOLATED:
            self.spline, self.scaled = JointSpline.stop(now, q, qd, self.stop_duration_ns), None
        self.finish("aborted", getattr(Result, outcome.error.value), outcome.message)

    def publish_feedback(
        self, now: int, trajectory_ns: int, reference: JointReference, q: np.ndarray, qd: np.ndarray
    ) -> None:
        i, feedback = self.indices, self.feedback_message
        feedback.header.stamp = time_msg(now)
        fill_tracking(feedback.desired, feedback.actual, feedback.error, self.controlled(reference), q[i], qd[i])
        feedback.desired.time_from_start = duration_msg(max(trajectory_ns - self.spline.start_ns, 0))
        self.active.handle.publish_feedback(feedback)

    def controlled(self, reference: JointReference) -> JointReference:
        """The reference of the controller's joints alone (in the order of `joints`)."""
        i = self.indices
        return JointReference(reference.positions[i], reference.velocities[i], reference.accelerations[i])

    def finish(self, ending: str, code: int, reason: str) -> None:
        """End the active goal: `ending` is succeeded, aborted or canceled; its result carries code and reason."""
        active, self.active = self.active, None
        getattr(active.handle, {"succeeded": "succeed", "aborted": "abort", "canceled": "canceled"}[ending])()
        self.counts[ending] += 1
        if reason:
            log = self.get_logger().info if ending == "canceled" else self.get_logger().warning
            log(f"goal {ending}: {reason}")
        active.done.set_result(Result(error_code=code, error_string=reason))

    # Trajectories in ------------------------------------------------------------------
    def planned(self, message: JointTrajectory) -> JointSpline:
        """The spline for a trajectory message from the state now, or GoalRefused."""
        if self.state is None:
            raise GoalRefused(GoalError.INVALID_GOAL, "no joint_states received yet: the robot's state is unknown")
        now, q, qd = self.state
        state = JointReference(q, qd, np.zeros_like(q))
        hold = self.spline.sample(now).positions
        return plan(
            list(message.joint_names),
            time_ns(message.header.stamp),
            trajectory_points(message),
            self.joints,
            now,
            state,
            hold,
            self.interpolation,
        )

    async def execute(self, goal_handle: ServerGoalHandle) -> Result:
        """An accepted goal: started, or aborted at once with the reason it cannot run."""
        self.counts["goals"] += 1
        goal = goal_handle.request
        try:
            unsupported = unsupported_parts(goal)
            if unsupported is not None:
                raise GoalRefused(GoalError.INVALID_GOAL, unsupported)
            spline = self.planned(goal.trajectory)
            tolerances = self.default_tolerances.for_goal(
                self.joints.names,
                joint_tolerances(goal.path_tolerance),
                joint_tolerances(goal.goal_tolerance),
                seconds(time_ns(goal.goal_time_tolerance)),
            )
        except GoalRefused as refusal:
            self.refuse("goal", f"{refusal.code.value}: {refusal}")
            goal_handle.abort()
            return Result(error_code=getattr(Result, refusal.code.value), error_string=str(refusal))
        if self.active is not None:
            self.finish("aborted", Result.INVALID_GOAL, PREEMPTED)
        self.take(spline)
        done = Future()
        monitor = GoalMonitor(spline, tolerances, self.joints.names, self.indices)
        # The first feedback goes with the first cycle.
        self.active = ActiveGoal(goal_handle, monitor, done, self.state[0] - self.feedback_period_ns)
        return await done

    def on_trajectory(self, message: JointTrajectory) -> None:
        try:
            spline = self.planned(message)
        except GoalRefused as refusal:
            self.refuse("~/joint_trajectory", f"{refusal.code.value}: {refusal}")
            return
        if self.active is not None:
            self.finish("aborted", Result.INVALID_GOAL, "replaced by a trajectory on ~/joint_trajectory")
        self.counts["topic"] += 1
        self.take(spline)

    def refuse(self, source: str, reason: str) -> None:
        self.counts["refused"] += 1
        self.last_refusal = f"{source}: {reason}"
        self.refusal_warnings.warning(f"{source} refused: {reason}")  # decided before rclpy's slow logger

    def report(self) -> tuple[int, str, dict[str, Any]]:
        values: dict[str, Any] = {
            "command_interface": self.interface,
            "joints": self.joints.names,
            "active_goal": self.active is not None,
            **self.counts,
            "last_refusal": self.last_refusal,
            "internal_errors": self.internal_errors,
            "repeated_answers": self.command_publisher.repeated_answers,
            "path_velocity_control": self.path_velocity_control,
            "speed_scaling_factor": 1.0 if self.scaled is None else self.scaled.rate,
        }
        if self.state is None:
            return WARN, "stale input: no joint_states yet", values
        state = "executing a goal" if self.active is not None else "holding or following a topic trajectory"
        return OK, f"{self.interface} interface, {state}", values


def main(args: list[str] | None = None) -> int:
    return run_node(TrajectoryServerNode, args, SCHEMA)


if __name__ == "__main__":
    raise SystemExit(main())
