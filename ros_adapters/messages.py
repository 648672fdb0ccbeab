"""Conversions between ROS messages and the core's numpy types, in one place.

No rclpy here: message classes only, so the conversions are unit-tested like the core.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Pose, PoseStamped, Quaternion, Transform, Twist, Vector3, Wrench
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import (
    JointTrajectory,
    JointTrajectoryPoint,
    MultiDOFJointTrajectory,
    MultiDOFJointTrajectoryPoint,
)

from control_core.references.joint_reference import JointReference
from control_core.references.pose_reference import PoseReference
from control_core.time import nanoseconds

#: How far from 1 a quaternion's norm may be before it is refused rather than normalized.
QUATERNION_NORM_TOLERANCE = 1e-3


class MessageRejected(ValueError):
    """A message that cannot be used; the text is the one-line reason."""


def time_msg(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def time_ns(stamp: Time | Duration) -> int:
    return nanoseconds(stamp.sec, stamp.nanosec)


def float_array(values: np.ndarray, label: str = "") -> Float64MultiArray:
    """A Float64MultiArray of one dimension (the forward_command_controller layout when unlabelled)."""
    message = Float64MultiArray(data=np.asarray(values, dtype=float).tolist())
    if label:
        message.layout.dim = [MultiArrayDimension(label=label, size=len(values), stride=len(values))]
    return message


def _to_vector3(v: np.ndarray) -> Vector3:
    x, y, z = v.tolist()
    return Vector3(x=x, y=y, z=z)


def rotation_from_quaternion(q: Quaternion) -> np.ndarray:
    """R from a unit quaternion; one off by more than the tolerance is refused, a nearly unit one normalized."""
    coefficients = np.array([q.x, q.y, q.z, q.w])
    if not np.all(np.isfinite(coefficients)):
        raise MessageRejected("the orientation quaternion has non-finite values")
    return _unit_rotation(coefficients)


def _unit_rotation(coefficients: np.ndarray) -> np.ndarray:
    """R from finite quaternion coefficients (x, y, z, w)."""
    norm = math.hypot(*coefficients.tolist())  # no overflow for huge coefficients
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise MessageRejected(f"the orientation quaternion is not unit (norm {norm:.6g})")
    return pin.Quaternion(coefficients / norm).toRotationMatrix()


def _quaternion_coefficients(rotation: np.ndarray) -> list[float]:
    """(x, y, z, w) of R's unit quaternion."""
    return pin.Quaternion(rotation).coeffs().tolist()


def quaternion_from_rotation(rotation: np.ndarray) -> Quaternion:
    x, y, z, w = _quaternion_coefficients(rotation)
    return Quaternion(x=x, y=y, z=z, w=w)


def set_transform(transform: Transform, placement: pin.SE3) -> None:
    """Set a geometry_msgs/Transform in place to a pose (pinocchio's SE3): a message reused per publish."""
    translation, rotation = transform.translation, transform.rotation
    translation.x, translation.y, translation.z = placement.translation.tolist()
    rotation.x, rotation.y, rotation.z, rotation.w = _quaternion_coefficients(placement.rotation)


def _finite(array: np.ndarray, what: str) -> np.ndarray:
    if not np.all(np.isfinite(array)):
        raise MessageRejected(f"{what} has non-finite values")
    return array


def reference_point(reference: PoseReference, time_from_start_ns: int = 0) -> MultiDOFJointTrajectoryPoint:
    """One trajectory point: the pose, the twist and the acceleration of the reference."""
    return MultiDOFJointTrajectoryPoint(
        transforms=[
            Transform(
                translation=_to_vector3(reference.position),
                rotation=quaternion_from_rotation(reference.rotation),
            )
        ],
        velocities=[
            Twist(linear=_to_vector3(reference.linear_velocity), angular=_to_vector3(reference.angular_velocity))
        ],
        accelerations=[
            Twist(
                linear=_to_vector3(reference.linear_acceleration),
                angular=_to_vector3(reference.angular_acceleration),
            )
        ],
        time_from_start=duration_msg(time_from_start_ns),
    )


def duration_msg(ns: int) -> Duration:
    return Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def reference_message(
    reference: PoseReference, stamp_ns: int, frame_id: str, end_effector_frame: str
) -> MultiDOFJointTrajectory:
    """The `reference` topic's message for one sample at stamp_ns."""
    return reference_points_message([(0, reference)], stamp_ns, frame_id, end_effector_frame)


def reference_points_message(
    samples: Sequence[tuple[int, PoseReference]], stamp_ns: int, frame_id: str, end_effector_frame: str
) -> MultiDOFJointTrajectory:
    """The `reference` topic's message for samples (time_from_start [ns], sample) after stamp_ns.

    `reference_samples` reads them back at stamp_ns + time_from_start, in integer ns.
    """
    message = MultiDOFJointTrajectory(
        joint_names=[end_effector_frame] if end_effector_frame else [],
        points=[reference_point(sample, offset_ns) for offset_ns, sample in samples],
    )
    message.header.stamp = time_msg(stamp_ns)
    message.header.frame_id = frame_id
    return message


def reference_samples(message: MultiDOFJointTrajectory) -> list[tuple[int, PoseReference]]:
    """(time [ns], sample) of every point: header.stamp + time_from_start.

    Only the first transform of each point is read (one frame per reference stream); a
    point without velocities or accelerations has zero ones.
    """
    if not message.points:
        raise MessageRejected("the reference has no points")
    stamp = time_ns(message.header.stamp)
    samples = []
    for index, point in enumerate(message.points):
        if not point.transforms:
            raise MessageRejected(f"reference point {index} has no transform")
        translation, rotation = point.transforms[0].translation, point.transforms[0].rotation
        numbers = [translation.x, translation.y, translation.z, rotation.x, rotation.y, rotation.z, rotation.w]
        for twists in (point.velocities, point.accelerations):
            if twists:
                linear, angular = twists[0].linear, twists[0].angular
                numbers += [linear.x, linear.y, linear.z, angular.x, angular.y, angular.z]
            else:
                numbers += [0.0] * 6
        values = _finite(np.array(numbers), f"reference point {index}")
        samples.append(
            (
                stamp + time_ns(point.time_from_start),
                PoseReference(
                    values[0:3], _unit_rotation(values[3:7]), values[7:10], values[10:13], values[13:16], values[16:19]
                ),
            )
        )
    return samples


def pose_reference(pose: Pose) -> PoseReference:
    """A constant reference (zero twist) from a geometry_msgs/Pose."""
    position = _finite(np.array([pose.position.x, pose.position.y, pose.position.z]), "the target position")
    return PoseReference(position, rotation_from_quaternion(pose.orientation))


def pose_stamped(reference: PoseReference, stamp_ns: int, frame_id: str) -> PoseStamped:
    message = PoseStamped()
    message.header.stamp = time_msg(stamp_ns)
    message.header.frame_id = frame_id
    position = reference.position
    message.pose.position.x, message.pose.position.y, message.pose.position.z = (float(v) for v in position)
    message.pose.orientation = quaternion_from_rotation(reference.rotation)
    return message


class MissingJoints(MessageRejected):
    """A message lacks joints that were asked for (`missing`, their names)."""

    def __init__(self, what: str, missing: list[str]) -> None:
        self.missing = missing
        super().__init__(f"{what} lacks joints {missing}")


def joint_indices(names: Sequence[str], joint_names: Sequence[str], what: str) -> list[int]:
    """Where each of `joint_names` is in a message's `names` (which may hold others, in any order).

    A joint missing from `names` raises MissingJoints (a MessageRejected): "<what> lacks joints [...]".
    """
    index = {name: i for i, name in enumerate(names)}
    missing = [name for name in joint_names if name not in index]
    if missing:
        raise MissingJoints(what, missing)
    return [index[name] for name in joint_names]


def joint_reference_points_message(
    samples: Sequence[tuple[int, JointReference]], stamp_ns: int, joint_names: list[str]
) -> JointTrajectory:
    """The `joint_reference` topic's message for samples (time_from_start [ns], sample) after stamp_ns."""
    message = JointTrajectory(
        joint_names=list(joint_names),
        points=[
            JointTrajectoryPoint(
                positions=sample.positions.tolist(),
                velocities=sample.velocities.tolist(),
                accelerations=sample.accelerations.tolist(),
                time_from_start=duration_msg(offset_ns),
            )
            for offset_ns, sample in samples
        ],
    )
    message.header.stamp = time_msg(stamp_ns)
    return message


def joint_reference_samples(message: JointTrajectory, joint_names: list[str]) -> list[tuple[int, JointReference]]:
    """(time [ns], sample in the order `joint_names`) of every point: header.stamp + time_from_start.

    The message may name the joints in any order and carry others; missing velocities or
    accelerations are zero.
    """
    if not message.points:
        raise MessageRejected("the joint reference has no points")
    order = joint_indices(message.joint_names, joint_names, "the joint reference")
    stamp = time_ns(message.header.stamp)
    samples = []
    for number, point in enumerate(message.points):
        vectors = []
        for field in ("positions", "velocities", "accelerations"):
            values = getattr(point, field)
            if len(values) == 0 and field != "positions":
                vectors.append(np.zeros(len(joint_names)))
                continue
            if len(values) != len(message.joint_names):
                named = len(set(message.joint_names))
                raise MessageRejected(f"joint reference point {number} has {len(values)} {field} for {named} joints")
            vectors.append(_finite(np.asarray(values, dtype=float)[order], f"joint reference point {number}'s {field}"))
        samples.append((stamp + time_ns(point.time_from_start), JointReference(*vectors)))
    return samples


def wrench_vectors(wrench: Wrench) -> tuple[np.ndarray, np.ndarray]:
    """(force [N], torque [N m]) of a geometry_msgs/Wrench; `MessageRejected` when not finite."""
    force = np.array([wrench.force.x, wrench.force.y, wrench.force.z])
    torque = np.array([wrench.torque.x, wrench.torque.y, wrench.torque.z])
    return _finite(force, "the wrench's force"), _finite(torque, "the wrench's torque")


def set_wrench(wrench: Wrench, values: np.ndarray) -> None:
    """Write [fx, fy, fz, mx, my, mz] [N, N m] into a geometry_msgs/Wrench."""
    wrench.force.x, wrench.force.y, wrench.force.z, wrench.torque.x, wrench.torque.y, wrench.torque.z = values.tolist()
