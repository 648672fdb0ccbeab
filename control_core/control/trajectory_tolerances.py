"""Path and goal tolerances of a joint trajectory and the check of a goal's execution, with
joint_trajectory_controller's semantics and no ROS.

A tolerance of 0 is not checked. The controller's parameters give the defaults
(`constraints.<joint>.trajectory` for the path's position, `constraints.<joint>.goal` for the
goal's position, `constraints.stopped_velocity_tolerance` for the goal's velocity,
`constraints.goal_time`); a goal's own tolerance replaces the default where it is > 0, removes it
where it is -1, and keeps it where it is 0 (FollowJointTrajectory's convention).

While the trajectory runs (t < t_end), |q_d(t) - q| and |dq_d/dt - dq/dt| must stay within the
path tolerances, else PATH_TOLERANCE_VIOLATED. From t_end on, the goal succeeds as soon as the
robot is within the goal tolerances of the final point (at rest); if it is not by
t_end + goal_time (goal_time > 0; 0 waits for ever), GOAL_TOLERANCE_VIOLATED.
Accelerations are not measured here, so acceleration tolerances are not checked.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from control_core.references.joint_reference import JointReference
from control_core.references.joint_splines import JointSpline
from control_core.references.trajectory_goal import GoalError, GoalRefused
from control_core.time import seconds

#: A goal's tolerance of this value removes the default (no check).
NO_TOLERANCE = -1.0


@dataclass(frozen=True)
class JointTolerance:
    """A goal's tolerance for one joint, as control_msgs/JointTolerance has it."""

    name: str
    position: float = 0.0
    velocity: float = 0.0


@dataclass(frozen=True)
class StateTolerances:
    """|position error| and |velocity error| bounds per controlled joint [rad, rad/s]; 0: not checked."""

    position: np.ndarray
    velocity: np.ndarray

    def violation(self, names: Sequence[str], position_error: np.ndarray, velocity_error: np.ndarray) -> str | None:
        """The first bound exceeded, in words, or None."""
        for what, error, bound in (
            ("position", position_error, self.position),
            ("velocity", velocity_error, self.velocity),
        ):
            exceeded = (bound > 0.0) & (np.abs(error) > bound)
            if exceeded.any():
                i = int(np.argmax(exceeded))
                return f"joint '{names[i]}' {what} error {error[i]:.4g} exceeds the tolerance {bound[i]:.4g}"
        return None

    def merged(self, names: Sequence[str], given: Sequence[JointTolerance], what: str) -> StateTolerances:
        """These tolerances with a goal's `given` ones applied; GoalRefused (INVALID_GOAL) for a bad one."""
        position, velocity = self.position.copy(), self.velocity.copy()
        for tolerance in given:
            if tolerance.name not in names:
                raise GoalRefused(
                    GoalError.INVALID_GOAL, f"{what} names joint '{tolerance.name}', not a controller joint"
                )
            i = list(names).index(tolerance.name)
            for values, value in ((position, tolerance.position), (velocity, tolerance.velocity)):
                if not np.isfinite(value) or (value < 0.0 and value != NO_TOLERANCE):
                    raise GoalRefused(
                        GoalError.INVALID_GOAL, f"{what} of joint '{tolerance.name}' is {value}: it must be >= 0 or -1"
                    )
                if value == NO_TOLERANCE:
                    values[i] = 0.0
                elif value > 0.0:
                    values[i] = value
        return StateTolerances(position, velocity)


@dataclass(frozen=True)
class SegmentTolerances:
    """The tolerances of one trajectory: path, goal, and the time allowed after its end [s] (0: no limit)."""

    path: StateTolerances
    goal: StateTolerances
    goal_time: float

    @classmethod
    def defaults(
        cls, trajectory: np.ndarray, goal: np.ndarray, stopped_velocity: float, goal_time: float
    ) -> SegmentTolerances:
        """From the parameters: position tolerances per joint, the goal's velocity, goal_time."""
        trajectory, goal = np.asarray(trajectory, dtype=float), np.asarray(goal, dtype=float)
        return cls(
            StateTolerances(trajectory, np.zeros_like(trajectory)),
            StateTolerances(goal, np.full_like(goal, stopped_velocity)),
            goal_time,
        )

    def for_goal(
        self,
        names: Sequence[str],
        path: Sequence[JointTolerance],
        goal: Sequence[JointTolerance],
        goal_time_tolerance: float,
    ) -> SegmentTolerances:
        """The tolerances a goal asks for over these defaults (goal_time_tolerance 0: the default)."""
        if not np.isfinite(goal_time_tolerance) or goal_time_tolerance < 0.0:
            raise GoalRefused(GoalError.INVALID_GOAL, f"goal_time_tolerance must be >= 0, got {goal_time_tolerance}")
        return SegmentTolerances(
            self.path.merged(names, path, "path_tolerance"),
            self.goal.merged(names, goal, "goal_tolerance"),
            goal_time_tolerance if goal_time_tolerance > 0.0 else self.goal_time,
        )


@dataclass(frozen=True)
class Outcome:
    """How a goal ended: `error` None for success, else the code; `message` says why."""

    error: GoalError | None
    message: str


class GoalMonitor:
    """Checks one goal's execution each cycle against its tolerances.

    Args:
        spline: the trajectory executed (every robot joint).
        tolerances: per controlled joint.
        names: the controlled joints' names; indices: where they are in the robot's joint vectors.
    """

    def __init__(
        self, spline: JointSpline, tolerances: SegmentTolerances, names: list[str], indices: list[int]
    ) -> None:
        self.spline = spline
        self.tolerances = tolerances
        self.names = names
        self.indices = indices

    def check(self, time_ns: int, reference: JointReference, q: np.ndarray, qd: np.ndarray) -> Outcome | None:
        """The outcome at t [ns] with the reference sampled then and the measured q, dq/dt; None: running."""
        i = self.indices
        if time_ns < self.spline.end_ns:
            reason = self.tolerances.path.violation(
                self.names, reference.positions[i] - q[i], reference.velocities[i] - qd[i]
            )
            return None if reason is None else Outcome(GoalError.PATH_TOLERANCE_VIOLATED, reason)
        final = self.spline.final
        reason = self.tolerances.goal.violation(self.names, final.positions[i] - q[i], final.velocities[i] - qd[i])
        if reason is None:
            return Outcome(None, "")
        late = seconds(time_ns - self.spline.end_ns)
        if self.tolerances.goal_time > 0.0 and late > self.tolerances.goal_time:
            return Outcome(GoalError.GOAL_TOLERANCE_VIOLATED, f"{late:.3f} s after the trajectory's end, {reason}")
        return None
