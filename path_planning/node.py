"""path_planner: goals in, collision-free time-optimal joint trajectories out (notes 003 and 001).

The start is the latest `joint_states`. A goal on `planning_goal` (sensor_msgs/JointState: every
robot joint by name, positions only) or on `planning_goal_pose` (geometry_msgs/PoseStamped of
`end_effector_frame` in the world's frame: IK to a configuration clear of the world, random
restarts) is planned at once (`control_core.planning.trajectory_planning`: OMPL, the spline
checked and refined, toppra) and published on `trajectory_topic` as a JointTrajectory with
positions, velocities and accelerations every `sample_period`, header.stamp 0 (start now), the
topic joint_trajectory_controller listens on. When there is no trajectory (the start or the
goal in collision or outside the limits, IK without a free solution, the time limit, limits
the time law cannot meet) nothing is published, the reason is logged and kept in
/diagnostics. A malformed goal (NaN, unknown or missing joints, the wrong frame) is refused
with its reason and counted, and plans nothing.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from control_core.inverse_kinematics import InverseKinematics
from control_core.planning.collision import CollisionChecker, CollisionModelError
from control_core.planning.planner import JointSpacePlanner, PlanningError
from control_core.planning.trajectory_planning import PlannedTrajectory, TrajectoryPlanner, goal_for_pose
from control_core.references.time_optimal import ParametrizationError, TimeOptimalParametrization
from control_core.world.description import WorldError, world_named
from path_planning.parameters import PARAMETERS, SCHEMA
from ros_adapters.joint_order import JointOrder
from ros_adapters.messages import MessageRejected, pose_reference
from ros_adapters.node_support import OK, WARN, ConfiguredNode, Diagnostics, InternalErrors, load_robot, run_node

#: The parameters that shape the planner itself: a change rebuilds it (and drops PRM's roadmap).
PLANNER_PARAMETERS = ("world", "planner", "margin", "resolution", "continuous_joints", "seed")
NS = 1_000_000_000


class PathPlannerNode(ConfiguredNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("path_planner", PARAMETERS, **kwargs)
        self.order = JointOrder(self.robot.joint_names)
        self.start: np.ndarray | None = None
        self.counts = {"goals": 0, "planned": 0, "no_path": 0}
        self.last_plan = ""
        self.last_failure = ""
        self.last_goal_failed = False
        self.internal_errors = InternalErrors(self)
        topic = self.parameter_values["trajectory_topic"]
        self.trajectory_publisher = self.create_publisher(JointTrajectory, topic, 10)
        self.create_subscription(JointState, "joint_states", self.on_joint_states, 10)
        self.create_subscription(JointState, "planning_goal", self.on_joint_goal, 10)
        self.create_subscription(PoseStamped, "planning_goal_pose", self.on_pose_goal, 10)
        self.diagnostics = Diagnostics(self, self.report)
        self.get_logger().info(
            f"{self.robot.name} in world '{self.parameter_values['world'] or '(empty)'}': "
            f"{self.trajectory_planner.planner.name}, margin {self.checker.margin:g} m; plans on "
            f"{self.trajectory_publisher.topic_name}"
        )

    # Parameters -----------------------------------------------------------------------
    def configure(self, values: dict[str, Any]) -> None:
        if not hasattr(self, "robot"):
            self.robot = load_robot(values)  # read-only: loaded once
            try:
                self.world = world_named(values["world"])
            except WorldError as error:
                raise ValueError(str(error)) from error
        robot = self.robot
        rebuild = not hasattr(self, "planner_values") or any(
            values[name] != self.planner_values[name] for name in PLANNER_PARAMETERS
        )
        seed = None if values["seed"] < 0 else values["seed"]
        acceleration = values["acceleration_limits"]
        if len(acceleration) not in (0, 1, robot.nq):
            raise ValueError(
                f"acceleration_limits needs one value per joint ({robot.nq}) or one for all, got {len(acceleration)}"
            )
        try:
            if rebuild:
                checker = CollisionChecker(robot, self.world, values["margin"])
                planner = JointSpacePlanner(
                    checker,
                    values["planner"],
                    values["resolution"],
                    values["continuous_joints"],
                    seed=seed,
                )
            else:
                checker, planner = self.checker, self.trajectory_planner.planner
            torque = values["torque_scaling_factor"]
            timing = TimeOptimalParametrization(
                robot,
                velocity_limit=values["max_velocity_scaling_factor"] * robot.velocity_limit,
                acceleration_limit=(
                    values["max_acceleration_scaling_factor"] * np.asarray(acceleration, float)
                    if acceleration
                    else None
                ),
                torque_limit=torque * robot.effort_limit if torque > 0.0 else None,
                with_torque=torque > 0.0,
            )
            trajectory_planner = TrajectoryPlanner(planner, timing, values["max_refinements"])
        except (CollisionModelError, PlanningError, ParametrizationError) as error:
            raise ValueError(str(error)) from error
        if not hasattr(self, "ik"):
            frame = values["end_effector_frame"] or robot.default_end_effector
            if frame not in robot.frame_names:
                raise ValueError(f"end_effector_frame '{frame}' is not a frame of robot '{robot.name}'")
            self.ik = InverseKinematics(robot, frame, restarts=0, seed=seed, position_only=values["ik_position_only"])
            self.random = np.random.default_rng(seed)
        # Everything built: take it.
        self.checker, self.trajectory_planner = checker, trajectory_planner
        self.planner_values = {name: values[name] for name in PLANNER_PARAMETERS}
        self.time_limit, self.sample_period = values["time_limit"], values["sample_period"]
        self.ik_attempts = values["ik_attempts"]

    # Inputs -----------------------------------------------------------------------------
    def on_joint_states(self, message: JointState) -> None:
        try:
            self.start = self.order.positions(message)
        except MessageRejected as error:
            self.refuse_input("joint_states", str(error))

    def on_joint_goal(self, message: JointState) -> None:
        try:
            goal = self.joint_goal(message)
        except MessageRejected as error:
            self.refuse_input("planning_goal", str(error))
            return
        if self.start is None:
            self.refuse_input("planning_goal", "no joint_states received yet: the start is unknown")
            return
        self.run("joint goal", lambda: self.trajectory_planner.plan(self.start, goal, self.time_limit))

    def joint_goal(self, message: JointState) -> np.ndarray:
        """The goal in the robot's joint order, or MessageRejected with the reason."""
        names, positions = list(message.name), np.asarray(message.position, float)
        unknown = [name for name in names if name not in self.robot.joint_names]
        if unknown:
            raise MessageRejected(f"unknown joint(s) {unknown}; robot '{self.robot.name}' has {self.robot.joint_names}")
        if len(set(names)) != len(names):
            raise MessageRejected(f"joint names repeat: {names}")
        missing = [name for name in self.robot.joint_names if name not in names]
        if missing:
            raise MessageRejected(f"the goal lacks joint(s) {missing}: every joint of the robot needs a position")
        if positions.size != len(names):
            raise MessageRejected(f"the goal has {len(names)} names and {positions.size} positions")
        if not np.all(np.isfinite(positions)):
            raise MessageRejected(f"the goal's positions are not finite: {positions.tolist()}")
        return positions[[names.index(name) for name in self.robot.joint_names]]

    def on_pose_goal(self, message: PoseStamped) -> None:
        frame = self.world.frame
        if message.header.frame_id != frame:
            self.refuse_input(
                "planning_goal_pose", f"frame_id '{message.header.frame_id}' is not the planning frame '{frame}'"
            )
            return
        try:
            target = pose_reference(message.pose)
        except MessageRejected as error:
            self.refuse_input("planning_goal_pose", str(error))
            return
        if self.start is None:
            self.refuse_input("planning_goal_pose", "no joint_states received yet: the start is unknown")
            return
        start = self.start

        def plan() -> PlannedTrajectory:
            goal, reason = goal_for_pose(
                self.trajectory_planner.planner, self.ik, target, start, self.ik_attempts, self.random
            )
            if goal is None:
                return PlannedTrajectory(False, reason, np.zeros((0, self.robot.nq)), None)
            return self.trajectory_planner.plan(start, goal, self.time_limit)

        self.run("pose goal", plan)

    # Planning ---------------------------------------------------------------------------
    def run(self, what: str, plan) -> None:
        """Plan, then publish the trajectory or report why there is none."""
        self.counts["goals"] += 1
        try:
            result = plan()
        except Exception:  # the goal was checked: a failure here is a bug, reported as one
            self.internal_errors.record(f"planning a {what}")
            return
        self.internal_errors.cleared()
        if not result.success:
            self.counts["no_path"] += 1
            self.last_goal_failed = True
            self.last_failure = f"{what}: {result.reason}"
            self.get_logger().warning(f"no path for the {what}: {result.reason}")
            return
        self.counts["planned"] += 1
        self.last_goal_failed = False
        self.trajectory_publisher.publish(self.message(result))
        trajectory = result.trajectory
        self.last_plan = (
            f"{len(result.waypoints)} waypoints ({result.inserted_waypoints} inserted), "
            f"T = {trajectory.duration:.3f} s; OMPL {result.planning_time * 1e3:.1f} ms, spline check "
            f"{result.check_time * 1e3:.1f} ms, toppra {result.parametrization_time * 1e3:.1f} ms"
        )
        self.get_logger().info(f"{what} planned: {self.last_plan}")

    def message(self, result: PlannedTrajectory) -> JointTrajectory:
        """The trajectory sampled every sample_period and at its end, stamp 0 (start on receipt).
        The last point is at rest (toppra ends with s' = 0; its deceleration is dropped there)."""
        duration, period = result.trajectory.duration, self.sample_period
        # The last interval is 0.5 to 1.5 periods long, so no two points share a nanosecond.
        times = np.append(np.arange(0.0, duration - 0.5 * period, period), duration)
        q, qd, qdd = result.trajectory.sample(times)
        qd[-1], qdd[-1] = 0.0, 0.0  # at rest at the goal (toppra's end: s' = 0)
        message = JointTrajectory(joint_names=list(self.robot.joint_names))
        for t, positions, velocities, accelerations in zip(times, q, qd, qdd, strict=True):
            ns = round(float(t) * NS)
            message.points.append(
                JointTrajectoryPoint(
                    positions=positions.tolist(),
                    velocities=velocities.tolist(),
                    accelerations=accelerations.tolist(),
                    time_from_start=Duration(sec=ns // NS, nanosec=ns % NS),
                )
            )
        return message

    def report(self) -> tuple[int, str, dict[str, Any]]:
        values: dict[str, Any] = {
            "robot": self.robot.name,
            "world": self.parameter_values["world"],
            "planner": self.trajectory_planner.planner.name,
            **self.counts,
            "last_plan": self.last_plan,
            "last_failure": self.last_failure,
            "rejected": sum(self.rejected.values()),
            "last_rejection": self.last_rejection,
            "internal_errors": self.internal_errors.count,
            "last_internal_error": self.internal_errors.last,
        }
        if self.start is None:
            return WARN, "stale input: no joint_states yet", values
        if self.internal_errors.failing:
            return WARN, f"internal error: {self.internal_errors.last}", values
        if self.last_goal_failed:
            return WARN, f"no path: {self.last_failure}", values
        return OK, f"planned: {self.last_plan}" if self.last_plan else "ready for goals", values


def main(args: list[str] | None = None) -> int:
    return run_node(PathPlannerNode, args, SCHEMA)


if __name__ == "__main__":
    raise SystemExit(main())
