"""From a goal to a collision-free, time-optimal joint trajectory (notes 003, then notes 001).

1. OMPL finds waypoints q_0 .. q_k whose straight segments keep the margin (`JointSpacePlanner`).
2. The time law runs along f(s), the cubic spline through them (`TimeOptimalParametrization.
   path_through`), which is not the polyline: near a corner the spline bulges outward and can
   cut an obstacle the segments miss. So f itself is checked, piece by piece: on the piece
   s in [s_j, s_(j+1)] between waypoints j and j + 1 the robot moves at most

       K_j = sum_i R_i max_(s in [s_j, s_(j+1)]) |f'_i(s)|       [m per unit s]

   (R_i the sweep radii; f'_i is a quadratic on the piece, so its largest |.| is exact: at
   an end or at its vertex), and `CollisionChecker.first_collision_along` walks the piece
   with that bound, as it walks a straight motion. A piece that fails gets the midpoint of its
   straight segment (which OMPL checked) as a new waypoint, which pulls the spline onto the
   segment there; the spline is rebuilt and checked again, at most `max_refinements` times.
3. toppra times the checked f(s) (the geometry does not change: q(t) = f(s(t))).

A pose goal becomes a joint goal first: IK (`InverseKinematics`) from the start and then from
random configurations, keeping the first solution that is a valid goal (within the limits and
clear of the world by the margin): `goal_for_pose`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from control_core.inverse_kinematics import InverseKinematics
from control_core.planning.planner import JointSpacePlanner
from control_core.references.pose_reference import PoseReference
from control_core.references.time_optimal import (
    ParametrizationError,
    TimeOptimalParametrization,
    TimeOptimalTrajectory,
)

#: Midpoints inserted at most before a spline that still cuts the world is given up.
DEFAULT_MAX_REFINEMENTS = 50


@dataclass(frozen=True)
class PlannedTrajectory:
    """The answer to one goal.

    Attributes:
        success: a collision-free, time-parametrized trajectory was found.
        reason: why not ('' on success), one line.
        waypoints: (k, n) the spline's waypoints [rad or m] (OMPL's and the inserted midpoints).
        trajectory: the time-optimal trajectory along f(s) (None without success).
        planning_time: [s] OMPL's query; check_time: [s] the spline checks and refinements;
        parametrization_time: [s] toppra.
        inserted_waypoints: midpoints added before the spline was free.
    """

    success: bool
    reason: str
    waypoints: np.ndarray
    trajectory: TimeOptimalTrajectory | None
    planning_time: float = 0.0
    check_time: float = 0.0
    parametrization_time: float = 0.0
    inserted_waypoints: int = 0

    def __repr__(self) -> str:
        if not self.success:
            return f"PlannedTrajectory(no trajectory: {self.reason})"
        return (
            f"PlannedTrajectory({len(self.waypoints)} waypoints, {self.inserted_waypoints} inserted, "
            f"T = {self.trajectory.duration:.3f} s)"
        )


class TrajectoryPlanner:
    """Plan (OMPL), check the spline, time it (toppra): one robot, one world.

    Args:
        planner: the joint-space planner (robot, world, margin, resolution h).
        timing: the limits of the time law.
        max_refinements: midpoints inserted at most into a spline that cuts the world.
    """

    def __init__(
        self,
        planner: JointSpacePlanner,
        timing: TimeOptimalParametrization,
        max_refinements: int = DEFAULT_MAX_REFINEMENTS,
    ) -> None:
        if planner.checker.robot is not timing.robot:
            raise ValueError("the planner and the time law must be of the same robot model")
        self.planner, self.timing, self.max_refinements = planner, timing, int(max_refinements)

    def first_collision_on_spline(self, waypoints: np.ndarray) -> int | None:
        """The index j of the first piece [s_j, s_(j+1)] of f(s) through the waypoints that comes
        closer than the margin (with the edge padding of h), or None when f is free everywhere."""
        spline = self.timing.path_through(waypoints).cspl  # scipy CubicSpline, s in [0, 1]
        checker, resolution = self.planner.checker, self.planner.resolution
        knots = spline.x
        for j, speed_bound in enumerate(spline_speed_bounds(spline, checker.sweep_radii)):
            start, length = knots[j], knots[j + 1] - knots[j]
            if (
                checker.first_collision_along(
                    lambda t, start=start, length=length: spline(start + t * length), speed_bound * length, resolution
                )
                is not None
            ):
                return j
        return None

    def free_spline_waypoints(self, waypoints: np.ndarray) -> tuple[np.ndarray | None, int]:
        """Waypoints whose spline keeps the margin: the given ones, or with midpoints of the
        failing pieces' segments inserted; (None, inserted) when max_refinements were not enough."""
        waypoints = np.asarray(waypoints, float)
        for inserted in range(self.max_refinements + 1):
            piece = self.first_collision_on_spline(waypoints)
            if piece is None:
                return waypoints, inserted
            if inserted == self.max_refinements:
                break
            midpoint = 0.5 * (waypoints[piece] + waypoints[piece + 1])
            waypoints = np.insert(waypoints, piece + 1, midpoint, axis=0)
        return None, self.max_refinements

    def plan(self, start: np.ndarray, goal: np.ndarray, time_limit: float) -> PlannedTrajectory:
        """The trajectory from start to goal (both at rest), or the reason there is none."""
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        empty = np.zeros((0, self.timing.robot.nq))
        if np.array_equal(start, goal):
            return PlannedTrajectory(False, "the goal is the start: nothing to do", empty, None)
        result = self.planner.plan(start, goal, time_limit)
        if not result.success:
            return PlannedTrajectory(False, result.reason, empty, None, result.planning_time)
        began = time.perf_counter()
        waypoints, inserted = self.free_spline_waypoints(result.path)
        checked = time.perf_counter()
        if waypoints is None:
            reason = (
                f"the spline through the {len(result.path)} waypoints still cuts the world after "
                f"{inserted} inserted midpoints"
            )
            return PlannedTrajectory(False, reason, empty, None, result.planning_time, checked - began)
        try:
            trajectory = self.timing.parametrize(waypoints)
        except ParametrizationError as error:
            return PlannedTrajectory(
                False, f"time law: {error}", waypoints, None, result.planning_time, checked - began
            )
        return PlannedTrajectory(
            True,
            "",
            waypoints,
            trajectory,
            result.planning_time,
            checked - began,
            time.perf_counter() - checked,
            inserted,
        )


def spline_speed_bounds(spline, sweep_radii: np.ndarray) -> np.ndarray:
    """K_j = sum_i R_i max_(s in piece j) |f'_i(s)| (m,) of a scipy CubicSpline f (m pieces).

    On piece j, f'_i(u) = c_1 + 2 c_2 u + 3 c_3 u^2 with u = s - s_j in [0, L_j] (scipy keeps
    the coefficients highest power first: c[0] = c_3): its largest |.| is at u = 0, u = L_j or
    the vertex u* = -c_2 / (3 c_3) when it lies inside.
    """
    c3, c2, c1 = spline.c[0], spline.c[1], spline.c[2]  # (m, n) each
    lengths = np.diff(spline.x)[:, None]

    def derivative(u: np.ndarray) -> np.ndarray:
        return c1 + 2.0 * c2 * u + 3.0 * c3 * u * u

    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.where(c3 != 0.0, -c2 / (3.0 * c3), 0.0)
    vertex = np.clip(vertex, 0.0, lengths)
    largest = np.maximum.reduce(
        [np.abs(derivative(np.zeros_like(lengths))), np.abs(derivative(lengths + 0.0 * c1)), np.abs(derivative(vertex))]
    )
    return largest @ np.asarray(sweep_radii, float)


def goal_for_pose(
    planner: JointSpacePlanner,
    ik: InverseKinematics,
    target: PoseReference,
    start: np.ndarray,
    attempts: int,
    random: np.random.Generator,
) -> tuple[np.ndarray | None, str]:
    """A collision-free configuration that reaches the pose, or (None, the reason).

    Attempt 0 starts IK from `start` (the nearest solution first), the others from random
    configurations uniform within the limits; a solution is kept when `planner.problem_with`
    finds nothing wrong with it as a goal (limits, clearance with the margin and edge padding).
    """
    robot = planner.checker.robot
    reached, last_problem, last_miss = 0, "", ""
    for attempt in range(attempts + 1):
        seed = start if attempt == 0 else random.uniform(robot.lower, robot.upper)
        solution = ik.solve(target, seed)
        if not solution.success:
            if solution.iterations == 0:  # refused before any iteration: malformed or out of reach
                return None, f"IK: {solution.reason}"
            last_miss = solution.reason
            continue
        reached += 1
        problem = planner.problem_with(solution.positions, "the IK solution")
        if not problem:
            return solution.positions, ""
        last_problem = problem
    if reached:
        return None, (
            f"IK found no collision-free configuration in {attempts + 1} attempts: {reached} reached the pose, "
            f"none is a valid goal (last: {last_problem})"
        )
    return None, f"IK did not reach the pose in {attempts + 1} attempts (last: {last_miss})"
