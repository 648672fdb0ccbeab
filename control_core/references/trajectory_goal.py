"""A joint trajectory goal (what FollowJointTrajectory and `~/joint_trajectory` carry), checked and
turned into the spline the robot follows, with joint_trajectory_controller's semantics and no ROS.

- Joints may come in any order; with `allow_partial_joints_goal` a subset of the controller's
  joints, the others holding their positions.
- Start: header.stamp t_s (0: now). Point k is due at t_s + time_from_start_k. The spline runs from
  the robot's state now (measured q and dq/dt, zero acceleration) to the first point still due,
  then through the rest: points already passed are dropped (the robot does not jump back to
  them); a trajectory whose last point is already passed is refused (OLD_HEADER_TIMESTAMP).
- Degree: positions only: linear; with velocities: cubic; with accelerations too: quintic
  (`joint_splines`).
Every refusal is a `GoalRefused` with the result code's name and a one-line reason.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from control_core.references.joint_reference import JointReference
from control_core.references.joint_splines import JointSpline, SplineDegree
from control_core.time import seconds


class GoalError(StrEnum):
    """FollowJointTrajectory's result codes for a failure, by name."""

    INVALID_GOAL = "INVALID_GOAL"
    INVALID_JOINTS = "INVALID_JOINTS"
    OLD_HEADER_TIMESTAMP = "OLD_HEADER_TIMESTAMP"
    PATH_TOLERANCE_VIOLATED = "PATH_TOLERANCE_VIOLATED"
    GOAL_TOLERANCE_VIOLATED = "GOAL_TOLERANCE_VIOLATED"


class GoalRefused(ValueError):
    """A goal that cannot be executed: `code` (a GoalError) and the reason as the message."""

    def __init__(self, code: GoalError, reason: str) -> None:
        self.code = code
        super().__init__(reason)


@dataclass(frozen=True)
class TrajectoryPoint:
    """One point as the message gives it: time_from_start [ns] and per-joint values (maybe empty)."""

    time_from_start_ns: int
    positions: Sequence[float]
    velocities: Sequence[float] = ()
    accelerations: Sequence[float] = ()


@dataclass(frozen=True)
class ControlledJoints:
    """The joints a controller drives, in the robot's order, with their position limits.

    Attributes:
        robot_joints: every joint of the robot, in the order of its joint vectors.
        names: the controller's joints (a subset of robot_joints).
        lower, upper: position limits of every robot joint [rad or m].
        allow_partial: a goal may name a subset of `names` (the others hold).
    """

    robot_joints: list[str]
    names: list[str]
    lower: np.ndarray
    upper: np.ndarray
    allow_partial: bool = False


def _check_joints(names: Sequence[str], joints: ControlledJoints) -> None:
    if not names:
        raise GoalRefused(GoalError.INVALID_JOINTS, "the trajectory names no joints")
    seen: set[str] = set()
    for name in names:
        if name in seen:
            raise GoalRefused(GoalError.INVALID_JOINTS, f"joint '{name}' is named twice")
        seen.add(name)
    unknown = [name for name in names if name not in joints.names]
    if unknown:
        raise GoalRefused(
            GoalError.INVALID_JOINTS, f"joints {unknown} are not among the controller's joints {joints.names}"
        )
    missing = [name for name in joints.names if name not in seen]
    if missing and not joints.allow_partial:
        raise GoalRefused(
            GoalError.INVALID_JOINTS, f"the trajectory lacks joints {missing} and allow_partial_joints_goal is false"
        )


def _field(point: TrajectoryPoint, number: int, field: str, size: int) -> np.ndarray | None:
    """The point's `field` as a finite (size,) array, None if empty; GoalRefused otherwise."""
    values = getattr(point, field)
    if len(values) == 0 and field != "positions":
        return None
    if len(values) != size:
        raise GoalRefused(GoalError.INVALID_GOAL, f"point {number} has {len(values)} {field} for {size} joints")
    array = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(array)):
        raise GoalRefused(GoalError.INVALID_GOAL, f"point {number} has non-finite {field}: {array.tolist()}")
    return array


def _degree(points: Sequence[TrajectoryPoint]) -> SplineDegree:
    """The one degree every point allows; mixed fields are refused."""
    has_velocities = {len(point.velocities) > 0 for point in points}
    has_accelerations = {len(point.accelerations) > 0 for point in points}
    if len(has_velocities) > 1 or len(has_accelerations) > 1:
        raise GoalRefused(GoalError.INVALID_GOAL, "some points have velocities or accelerations and others not")
    if has_accelerations == {True} and has_velocities == {False}:
        raise GoalRefused(GoalError.INVALID_GOAL, "the points have accelerations but no velocities")
    if has_accelerations == {True}:
        return SplineDegree.QUINTIC
    return SplineDegree.CUBIC if has_velocities == {True} else SplineDegree.LINEAR


def plan(
    names: Sequence[str],
    start_ns: int,
    points: Sequence[TrajectoryPoint],
    joints: ControlledJoints,
    now_ns: int,
    state: JointReference,
    hold: np.ndarray,
    interpolation: str = "splines",
) -> JointSpline:
    """The spline over every robot joint that executes the goal, or GoalRefused.

    Args:
        names: the goal's joint names, in the order of its points' values.
        start_ns: header.stamp [ns]; 0 means now.
        points: the goal's points.
        joints: the controller's joints.
        now_ns: the time now [ns] (the latest joint state's stamp).
        state: the measured state now, every robot joint (accelerations are taken as zero).
        hold: where the robot joints the goal does not name stay [rad or m].
        interpolation: JTC's interpolation_method: "splines" (the degree the points' fields
            allow) or "none" (each waypoint as given, from the previous one's time on).
    """
    _check_joints(names, joints)
    if not points:
        raise GoalRefused(GoalError.INVALID_GOAL, "the trajectory has no points")
    degree = _degree(points) if interpolation == "splines" else SplineDegree.NONE
    size = len(names)
    order = [joints.robot_joints.index(name) for name in names]
    previous = None
    values = []
    for number, point in enumerate(points):
        time = point.time_from_start_ns
        if time < 0:
            raise GoalRefused(
                GoalError.INVALID_GOAL, f"point {number} has a negative time_from_start {seconds(time)} s"
            )
        if previous is not None and time <= previous:
            raise GoalRefused(
                GoalError.INVALID_GOAL,
                f"time_from_start must increase strictly: point {number} at {seconds(time)} s "
                f"follows {seconds(previous)} s",
            )
        previous = time
        positions = _field(point, number, "positions", size)
        outside = (positions < joints.lower[order]) | (positions > joints.upper[order])
        if outside.any():
            i = int(np.argmax(outside))
            raise GoalRefused(
                GoalError.INVALID_GOAL,
                f"point {number}: joint '{names[i]}' at {positions[i]:.6g} is outside its limits "
                f"[{joints.lower[order[i]]:.6g}, {joints.upper[order[i]]:.6g}]",
            )
        values.append(
            (positions, _field(point, number, "velocities", size), _field(point, number, "accelerations", size))
        )
    begin_ns = now_ns if start_ns == 0 else start_ns
    if begin_ns + points[-1].time_from_start_ns < now_ns:
        raise GoalRefused(
            GoalError.OLD_HEADER_TIMESTAMP,
            f"the trajectory started at t = {seconds(begin_ns)} s ends at "
            f"t = {seconds(begin_ns + points[-1].time_from_start_ns)} s, before now (t = {seconds(now_ns)} s)",
        )
    return _spline(begin_ns, points, values, order, degree, now_ns, state, hold)


def _spline(
    begin_ns: int,
    points: Sequence[TrajectoryPoint],
    values: list[tuple[np.ndarray, np.ndarray | None, np.ndarray | None]],
    order: list[int],
    degree: SplineDegree,
    now_ns: int,
    state: JointReference,
    hold: np.ndarray,
) -> JointSpline:
    """The knots: the state now (unless a point is due now), then every point still due."""
    zero = np.zeros_like(hold, dtype=float)
    named = np.zeros(hold.size, dtype=bool)
    named[order] = True
    start = JointReference(np.where(named, state.positions, hold), np.where(named, state.velocities, 0.0), zero.copy())
    times, knots = [], []
    dropped = False
    for point, (positions, velocities, accelerations) in zip(points, values, strict=True):
        due = begin_ns + point.time_from_start_ns
        if due < now_ns:
            dropped = True
            continue  # already passed: dropped
        knot = [np.array(hold, dtype=float), zero.copy(), zero.copy()]
        for full, given in zip(knot, (positions, velocities, accelerations), strict=True):
            if given is not None:
                full[order] = given
        times.append(due)
        knots.append(JointReference(*knot))
    inserted = times[0] > now_ns
    if inserted:
        times.insert(0, now_ns)
        knots.insert(0, start)
    # "none": before its first point JTC holds the state it started from; between points, the next one
    return JointSpline(times, knots, degree, start_held=inserted and not dropped)
