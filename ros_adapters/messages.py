"""Conversions between ROS messages and the core's numpy types, in one place.

The hot topics' conversions take and give the numbers ros_adapters.codecs reads from and
writes to CDR bytes (`pose_samples`, `joint_samples`, `reference_point_numbers`,
`joint_point_numbers`); the message forms call them, so both check and refuse alike.
No rclpy here: message classes only, so the conversions are unit-tested like the core.
"""

from __future__ import annotations

import functools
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

from control_core.metrics import all_finite
from control_core.references.joint_reference import JointReference
from control_core.references.pose_reference import PoseReference
from control_core.time import nanoseconds
from ros_adapters.codecs import JointPoint, MultiDOFPoint, Stamp
from ros_adapters.codecs.cdr import FLOAT64
from ros_adapters.codecs.trajectories import TRANSFORM_WIDTH, TWIST_WIDTH

#: How far from 1 a quaternion's norm may be before it is refused rather than normalized.
QUATERNION_NORM_TOLERANCE = 1e-3
_NO_TWIST = np.zeros(TWIST_WIDTH)  # a point's missing velocity or acceleration
_NO_VALUES = np.zeros(0)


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


@functools.lru_cache(maxsize=256)
def _kept_unit_rotation(coefficients: bytes) -> np.ndarray:
    """`_unit_rotation` of the float64 coefficients (x, y, z, w) in `coefficients`, kept: a stream's
    R_d often repeats (the planar streams' is constant). Not to be changed: callers copy it."""
    return _unit_rotation(np.frombuffer(coefficients, dtype=np.float64))


_ORIGIN = np.zeros(3)


def _quaternion_coefficients(rotation: np.ndarray) -> list[float]:
    """(x, y, z, w) of R's unit quaternion.

    Through SE3ToXYZQUAT, which gives pin.Quaternion(R)'s very numbers: building a
    pin.Quaternion from a 3x3 matrix leaks 80 bytes a call in pin 4.1.0 (the soak's memory
    growth, one call per reference sample)."""
    return pin.SE3ToXYZQUAT(pin.SE3(rotation, _ORIGIN))[3:].tolist()


def quaternion_from_rotation(rotation: np.ndarray) -> Quaternion:
    x, y, z, w = _quaternion_coefficients(rotation)
    return Quaternion(x=x, y=y, z=z, w=w)


def set_transform(transform: Transform, placement: pin.SE3) -> None:
    """Set a geometry_msgs/Transform in place to a pose (pinocchio's SE3): a message reused per publish."""
    translation, rotation = transform.translation, transform.rotation
    translation.x, translation.y, translation.z = placement.translation.tolist()
    rotation.x, rotation.y, rotation.z, rotation.w = _quaternion_coefficients(placement.rotation)


def _finite(array: np.ndarray, what: str) -> np.ndarray:
    """`array` (one dimension) when its values are finite; MessageRejected naming `what` otherwise."""
    if not all_finite(array.tolist()):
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


def reference_point_numbers(reference: PoseReference, time_from_start_ns: int = 0) -> MultiDOFPoint:
    """`reference_point`'s numbers, as ros_adapters.codecs writes them: the same float64 values."""
    return MultiDOFPoint(
        np.concatenate((reference.position, _quaternion_coefficients(reference.rotation))).reshape(1, TRANSFORM_WIDTH),
        np.concatenate((reference.linear_velocity, reference.angular_velocity)).reshape(1, TWIST_WIDTH),
        np.concatenate((reference.linear_acceleration, reference.angular_acceleration)).reshape(1, TWIST_WIDTH),
        Stamp.from_ns(time_from_start_ns),
    )


class ReferencePointValues:
    """`reference_point_numbers(reference)`'s values in a row (transform, velocity, acceleration)
    as the bytes ros_adapters.codecs' MultiDOFPointsEncoder takes: the same float64 values.

    The quaternion of the last rotation is kept, keyed by the rotation's bytes: the planar
    streams' R_d is constant, and R -> quaternion is most of a point's conversion.
    """

    def __init__(self) -> None:
        self._rotation = b""
        self._quaternion = b""

    def __call__(self, reference: PoseReference) -> bytes:
        rotation = np.ascontiguousarray(reference.rotation, dtype=float).tobytes()
        if rotation != self._rotation:
            self._quaternion = np.array(_quaternion_coefficients(reference.rotation), dtype=FLOAT64).tobytes()
            self._rotation = rotation
        # each part's own bytes joined: a third cheaper than concatenating the six arrays first
        return b"".join(
            (
                np.asarray(reference.position, FLOAT64).tobytes(),
                self._quaternion,
                np.asarray(reference.linear_velocity, FLOAT64).tobytes(),
                np.asarray(reference.angular_velocity, FLOAT64).tobytes(),
                np.asarray(reference.linear_acceleration, FLOAT64).tobytes(),
                np.asarray(reference.angular_acceleration, FLOAT64).tobytes(),
            )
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
    """(time [ns], sample) of every point: header.stamp + time_from_start (`pose_samples` of the message's numbers).

    Any object with the message's fields will do (rclpy's message, rosbags' from a bag).
    """
    points = tuple(
        MultiDOFPoint(
            _records([_transform_numbers(transform) for transform in point.transforms[:1]], TRANSFORM_WIDTH),
            _records([_twist_numbers(twist) for twist in point.velocities[:1]], TWIST_WIDTH),
            _records([_twist_numbers(twist) for twist in point.accelerations[:1]], TWIST_WIDTH),
            Stamp(point.time_from_start.sec, point.time_from_start.nanosec),
        )
        for point in message.points
    )
    return pose_samples(time_ns(message.header.stamp), points)


def _transform_numbers(transform: Transform) -> list[float]:
    translation, rotation = transform.translation, transform.rotation
    return [translation.x, translation.y, translation.z, rotation.x, rotation.y, rotation.z, rotation.w]


def _twist_numbers(twist: Twist) -> list[float]:
    linear, angular = twist.linear, twist.angular
    return [linear.x, linear.y, linear.z, angular.x, angular.y, angular.z]


def _records(rows: list[list[float]], width: int) -> np.ndarray:
    return np.array(rows, dtype=float).reshape(len(rows), width)


def pose_samples(stamp_ns: int, points: Sequence[MultiDOFPoint]) -> list[tuple[int, PoseReference]]:
    """(time [ns], sample) of every point, at stamp_ns + time_from_start: a `reference`'s numbers
    (as ros_adapters.codecs decodes them from its bytes, or `reference_samples` reads them from a message).

    Only the first transform of each point is read (one frame per reference stream); a
    point without velocities or accelerations has zero ones.
    """
    if not points:
        raise MessageRejected("the reference has no points")
    samples = []
    for index, (transforms, velocities, accelerations, time_from_start) in enumerate(points):
        if not len(transforms):
            raise MessageRejected(f"reference point {index} has no transform")
        values = np.concatenate(
            (
                transforms[0],
                velocities[0] if len(velocities) else _NO_TWIST,
                accelerations[0] if len(accelerations) else _NO_TWIST,
            )
        )
        _finite(values, f"reference point {index}")
        rotation = _kept_unit_rotation(values[3:7].tobytes()).copy()
        samples.append(
            (
                stamp_ns + time_from_start.ns,
                PoseReference(values[0:3], rotation, values[7:10], values[10:13], values[13:16], values[16:19]),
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


def joint_point_numbers(sample: JointReference, time_from_start_ns: int = 0) -> JointPoint:
    """A `joint_reference_points_message` point's numbers, as ros_adapters.codecs writes them (no effort)."""
    return JointPoint(
        sample.positions, sample.velocities, sample.accelerations, _NO_VALUES, Stamp.from_ns(time_from_start_ns)
    )


def joint_reference_samples(message: JointTrajectory, joint_names: list[str]) -> list[tuple[int, JointReference]]:
    """(time [ns], sample in the order `joint_names`) of every point (`joint_samples` of the message's numbers)."""
    points = tuple(
        JointPoint(
            point.positions,
            point.velocities,
            point.accelerations,
            point.effort,
            Stamp(point.time_from_start.sec, point.time_from_start.nanosec),
        )
        for point in message.points
    )
    return joint_samples(time_ns(message.header.stamp), tuple(message.joint_names), points, joint_names)


def joint_samples(
    stamp_ns: int, names: Sequence[str], points: Sequence[JointPoint], joint_names: list[str]
) -> list[tuple[int, JointReference]]:
    """(time [ns], sample in the order `joint_names`) of every point: stamp_ns + time_from_start.

    `names` are the message's joint_names: the joints in any order, others among them; missing
    velocities or accelerations are zero.
    """
    if not points:
        raise MessageRejected("the joint reference has no points")
    order = joint_indices(names, joint_names, "the joint reference")
    samples = []
    for number, point in enumerate(points):
        vectors = []
        for field, values in zip(("positions", "velocities", "accelerations"), point[:3], strict=True):
            if len(values) == 0 and field != "positions":
                vectors.append(np.zeros(len(joint_names)))
                continue
            if len(values) != len(names):
                named = len(set(names))
                raise MessageRejected(f"joint reference point {number} has {len(values)} {field} for {named} joints")
            vectors.append(_finite(np.asarray(values, dtype=float)[order], f"joint reference point {number}'s {field}"))
        samples.append((stamp_ns + point.time_from_start.ns, JointReference(*vectors)))
    return samples


def wrench_vectors(wrench: Wrench) -> tuple[np.ndarray, np.ndarray]:
    """(force [N], torque [N m]) of a geometry_msgs/Wrench; `MessageRejected` when not finite."""
    force = np.array([wrench.force.x, wrench.force.y, wrench.force.z])
    torque = np.array([wrench.torque.x, wrench.torque.y, wrench.torque.z])
    return _finite(force, "the wrench's force"), _finite(torque, "the wrench's torque")
