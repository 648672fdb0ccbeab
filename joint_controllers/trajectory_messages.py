"""Conversions between trajectory_msgs / control_msgs and the ground's trajectory types."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from control_core.control.trajectory_tolerances import JointTolerance
from control_core.references.joint_reference import JointReference
from control_core.references.trajectory_goal import TrajectoryPoint
from ros_adapters.messages import time_ns


def trajectory_points(message: JointTrajectory) -> list[TrajectoryPoint]:
    """The message's points with time_from_start in ns (values checked later, by `plan`)."""
    return [
        TrajectoryPoint(
            time_ns(point.time_from_start),
            list(point.positions),
            list(point.velocities),
            list(point.accelerations),
        )
        for point in message.points
    ]


def joint_tolerances(tolerances: Sequence[object]) -> list[JointTolerance]:
    """control_msgs/JointTolerance[] as the ground's JointTolerance (acceleration is not checked)."""
    return [JointTolerance(t.name, float(t.position), float(t.velocity)) for t in tolerances]


def unsupported_parts(goal: object) -> str | None:
    """Why a FollowJointTrajectory goal asks what this controller cannot do, or None.

    ROS 2's JTC reads `trajectory` alone and drops a goal's multi_dof_trajectory and component
    tolerances without a word; this controller refuses such a goal (INVALID_GOAL) with the
    reason instead, so a client never believes a motion or a check ran that did not.
    Acceleration tolerances are accepted and, as JTC without an acceleration state interface,
    not checked (joint_states carries no accelerations).
    """
    multi_dof = goal.multi_dof_trajectory
    if multi_dof.points or multi_dof.joint_names:
        return (
            f"multi_dof_trajectory (joints {list(multi_dof.joint_names)}, {len(multi_dof.points)} points) "
            "is not supported: this controller drives single-DOF joints through `trajectory` only"
        )
    for field in ("component_path_tolerance", "component_goal_tolerance"):
        if getattr(goal, field):
            return f"{field} is not supported (multi-DOF joints): give per-joint path_tolerance / goal_tolerance"
    return None


def fill_point(
    point: JointTrajectoryPoint,
    positions: np.ndarray,
    velocities: np.ndarray | None = None,
    accelerations: np.ndarray | None = None,
    effort: np.ndarray | None = None,
) -> None:
    """Set a JointTrajectoryPoint's fields in place (an absent one stays empty)."""
    point.positions = positions.tolist()
    point.velocities = [] if velocities is None else velocities.tolist()
    point.accelerations = [] if accelerations is None else accelerations.tolist()
    point.effort = [] if effort is None else effort.tolist()


def fill_tracking(
    desired: JointTrajectoryPoint,
    actual: JointTrajectoryPoint,
    error: JointTrajectoryPoint,
    reference: JointReference,
    q: np.ndarray,
    qd: np.ndarray,
) -> None:
    """desired = (q_d, dq_d/dt, d2q_d/dt2), actual = (q, dq/dt), error = desired - actual, in place."""
    fill_point(desired, reference.positions, reference.velocities, reference.accelerations)
    fill_point(actual, q, qd)
    fill_point(error, reference.positions - q, reference.velocities - qd)
