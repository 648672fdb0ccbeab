"""trajectory_msgs/MultiDOFJointTrajectory (`reference`) and JointTrajectory (`joint_reference`) as CDR bytes.

Both are a header, joint_names[] and points[]. A MultiDOFJointTrajectoryPoint is
transforms[] (Transform: translation xyz, rotation xyzw: 7 float64), velocities[] and
accelerations[] (Twist: linear xyz, angular xyz: 6 float64) and time_from_start; a
JointTrajectoryPoint is positions[], velocities[], accelerations[], effort[] and
time_from_start.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from ros_adapters.codecs.cdr import PAYLOAD_START, CdrReader, CdrWriter, Stamp, StringsCache

MULTI_DOF_TYPE_NAME = "trajectory_msgs/MultiDOFJointTrajectory"
JOINT_TYPE_NAME = "trajectory_msgs/JointTrajectory"
TRANSFORM_WIDTH = 7
TWIST_WIDTH = 6


class MultiDOFPoint(NamedTuple):
    """A MultiDOFJointTrajectoryPoint: arrays of shape (count, 7), (count, 6), (count, 6)."""

    transforms: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    time_from_start: Stamp


class JointPoint(NamedTuple):
    """A JointTrajectoryPoint: four float64 arrays and the time from the header's stamp."""

    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    effort: np.ndarray
    time_from_start: Stamp


class TrajectoryValues(NamedTuple):
    """A trajectory's fields; the points' arrays are read-only views into the bytes."""

    stamp: Stamp
    frame_id: str
    joint_names: tuple[str, ...]
    points: tuple[MultiDOFPoint, ...] | tuple[JointPoint, ...]


def _read_multi_dof_point(reader: CdrReader) -> MultiDOFPoint:
    return MultiDOFPoint(
        reader.float64_records(TRANSFORM_WIDTH, "points.transforms"),
        reader.float64_records(TWIST_WIDTH, "points.velocities"),
        reader.float64_records(TWIST_WIDTH, "points.accelerations"),
        reader.stamp("points.time_from_start"),
    )


def _read_joint_point(reader: CdrReader) -> JointPoint:
    return JointPoint(
        reader.float64s("points.positions"),
        reader.float64s("points.velocities"),
        reader.float64s("points.accelerations"),
        reader.float64s("points.effort"),
        reader.stamp("points.time_from_start"),
    )


def _write_multi_dof_point(writer: CdrWriter, point: MultiDOFPoint) -> None:
    writer.float64_records(point.transforms, TRANSFORM_WIDTH, "points.transforms")
    writer.float64_records(point.velocities, TWIST_WIDTH, "points.velocities")
    writer.float64_records(point.accelerations, TWIST_WIDTH, "points.accelerations")
    writer.stamp(point.time_from_start, "points.time_from_start")


def _write_joint_point(writer: CdrWriter, point: JointPoint) -> None:
    for values in point[:4]:
        writer.float64s(values)
    writer.stamp(point.time_from_start, "points.time_from_start")


class TrajectoryLayout(NamedTuple):
    """What tells the two trajectory types apart: their points."""

    type_name: str
    smallest_point: int  # bytes on the wire: empty sequences (a uint32 each) and the Duration
    read_point: Callable[[CdrReader], MultiDOFPoint | JointPoint]
    write_point: Callable[[CdrWriter, MultiDOFPoint | JointPoint], None]


MULTI_DOF = TrajectoryLayout(MULTI_DOF_TYPE_NAME, 3 * 4 + 8, _read_multi_dof_point, _write_multi_dof_point)
JOINT = TrajectoryLayout(JOINT_TYPE_NAME, 4 * 4 + 8, _read_joint_point, _write_joint_point)


class TrajectoryDecoder:
    """Decodes one trajectory type; the joint names are decoded again only when their bytes change."""

    def __init__(self, layout: TrajectoryLayout) -> None:
        self.layout = layout
        self._joint_names = StringsCache()

    def decode(self, data: bytes) -> TrajectoryValues:
        """The values of one message; CodecError if the bytes are not this trajectory type."""
        layout = self.layout
        reader = CdrReader(data, layout.type_name)
        stamp = reader.stamp("header.stamp")
        frame_id = reader.string("header.frame_id")
        joint_names = self._joint_names.read(reader, "joint_names")
        count = reader.count(layout.smallest_point, "points")
        return TrajectoryValues(stamp, frame_id, joint_names, tuple(layout.read_point(reader) for _ in range(count)))


class TrajectoryEncoder:
    """Encodes trajectories of one type, frame_id and set of joint names (the header encoded once)."""

    def __init__(self, layout: TrajectoryLayout, joint_names: Sequence[str], frame_id: str = "") -> None:
        self.layout = layout
        writer = CdrWriter(layout.type_name)
        writer.stamp(Stamp(0, 0))
        writer.string(frame_id)
        writer.strings(tuple(joint_names))
        self._prefix = bytes(writer.buffer)

    def encode(self, stamp: Stamp, points: Sequence[MultiDOFPoint] | Sequence[JointPoint]) -> bytes:
        """The message's bytes (CodecError for a stamp out of range or arrays of the wrong shape)."""
        writer = CdrWriter(self.layout.type_name, self._prefix)
        writer.stamp_at(PAYLOAD_START, stamp, "header.stamp")
        writer.uint32(len(points))
        write_point = self.layout.write_point
        for point in points:
            write_point(writer, point)
        return bytes(writer.buffer)
