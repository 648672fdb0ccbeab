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

from ros_adapters.codecs.cdr import (
    ENCAPSULATION,
    FLOAT64,
    PAYLOAD_START,
    STAMP_END,
    CdrReader,
    CdrWriter,
    CodecError,
    SameLayout,
    Stamp,
    StringsCache,
    aligned,
    read_stamp,
    stamp_bytes,
)

MULTI_DOF_TYPE_NAME = "trajectory_msgs/MultiDOFJointTrajectory"
JOINT_TYPE_NAME = "trajectory_msgs/JointTrajectory"
TRANSFORM_WIDTH = 7
TWIST_WIDTH = 6
#: A MultiDOFPointsEncoder point: one transform, one velocity and one acceleration.
POINT_VALUES = TRANSFORM_WIDTH + 2 * TWIST_WIDTH
_POINT_BYTES = 8 * POINT_VALUES
_VELOCITY_START = 8 * TRANSFORM_WIDTH
_ACCELERATION_START = _VELOCITY_START + 8 * TWIST_WIDTH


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


#: A point's float64 sequences, in order: (the field's name, float64 per element; 0 for plain float64s).
_MULTI_DOF_SEQUENCES = (
    ("points.transforms", TRANSFORM_WIDTH),
    ("points.velocities", TWIST_WIDTH),
    ("points.accelerations", TWIST_WIDTH),
)
_JOINT_SEQUENCES = (
    ("points.positions", 0),
    ("points.velocities", 0),
    ("points.accelerations", 0),
    ("points.effort", 0),
)


class _Sequence(NamedTuple):
    """Where one float64 sequence of a point was: its count and its values."""

    count_offset: int
    count_bytes: bytes
    values_offset: int
    shape: tuple[int, ...]  # (count,) or, for records, (count, width)
    empty: np.ndarray | None  # what the sequence reads as when it is empty, else None


class _Layout(NamedTuple):
    """Where the fields of one trajectory's bytes are, to read the next of the same layout."""

    same: SameLayout  # through points' count, then every point's sequences' counts
    frame_id: str
    joint_names: tuple[str, ...]
    points: tuple[tuple[tuple[_Sequence, ...], int], ...]  # per point: its sequences, its time_from_start's offset


def _read_point(reader: CdrReader, layout: TrajectoryLayout) -> tuple[MultiDOFPoint | JointPoint, tuple]:
    """One point, field by field, and where its fields were (a _Layout's point)."""
    values, sequences = [], []
    for what, width in layout.sequences:
        count_offset = aligned(reader.offset, 4)
        array = reader.float64_records(width, what) if width else reader.float64s(what)
        sequences.append(
            _Sequence(
                count_offset,
                reader.data[count_offset : count_offset + 4],
                reader.offset - array.nbytes,
                array.shape,
                None if array.size else array,
            )
        )
        values.append(array)
    stamp_offset = aligned(reader.offset, 4)
    values.append(reader.stamp("points.time_from_start"))
    return layout.point(*values), (tuple(sequences), stamp_offset)


def _view(data: bytes, sequence: _Sequence) -> np.ndarray:
    """A sequence's values where _read_point found them: the same read-only view."""
    if sequence.empty is not None:
        return sequence.empty
    return np.ndarray(sequence.shape, FLOAT64, data, sequence.values_offset)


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
    point: type[MultiDOFPoint] | type[JointPoint]
    sequences: tuple[tuple[str, int], ...]  # the point's float64 sequences: (name, float64 per element or 0)
    write_point: Callable[[CdrWriter, MultiDOFPoint | JointPoint], None]


MULTI_DOF = TrajectoryLayout(
    MULTI_DOF_TYPE_NAME, 3 * 4 + 8, MultiDOFPoint, _MULTI_DOF_SEQUENCES, _write_multi_dof_point
)
JOINT = TrajectoryLayout(JOINT_TYPE_NAME, 4 * 4 + 8, JointPoint, _JOINT_SEQUENCES, _write_joint_point)


class TrajectoryDecoder:
    """Decodes one trajectory type; the joint names are decoded again only when their bytes change.

    Bytes of the last message's layout (the same size, frame_id, joint_names and sequence
    lengths: a publisher's stream) are read at the offsets found then, with no reader: the
    same values.
    """

    def __init__(self, layout: TrajectoryLayout) -> None:
        self.layout = layout
        self._joint_names = StringsCache()
        self._last: _Layout | None = None

    def decode(self, data: bytes) -> TrajectoryValues:
        """The values of one message; CodecError if the bytes are not this trajectory type."""
        last = self._last
        if last is not None and last.same.matches(data):
            point = self.layout.point
            return TrajectoryValues(
                read_stamp(data, PAYLOAD_START),
                last.frame_id,
                last.joint_names,
                tuple(
                    point(*(_view(data, sequence) for sequence in sequences), read_stamp(data, stamp_offset))
                    for sequences, stamp_offset in last.points
                ),
            )
        return self._read(data)

    def _read(self, data: bytes) -> TrajectoryValues:
        """`decode` field by field through a reader; the layout is kept for the next message."""
        layout = self.layout
        reader = CdrReader(data, layout.type_name)
        stamp = reader.stamp("header.stamp")
        frame_id = reader.string("header.frame_id")
        joint_names = self._joint_names.read(reader, "joint_names")
        count = reader.count(layout.smallest_point, "points")
        block = data[STAMP_END : reader.offset]
        points, offsets = zip(*(_read_point(reader, layout) for _ in range(count)), strict=True) if count else ((), ())
        counts = tuple(
            (sequence.count_bytes, sequence.count_offset) for sequences, _ in offsets for sequence in sequences
        )
        self._last = _Layout(SameLayout(len(data), block, counts), frame_id, joint_names, offsets)
        return TrajectoryValues(stamp, frame_id, joint_names, points)


def _header_writer(type_name: str, joint_names: Sequence[str], frame_id: str) -> CdrWriter:
    """A writer holding a trajectory's header (its stamp zero) and joint_names."""
    writer = CdrWriter(type_name)
    writer.stamp(Stamp(0, 0))
    writer.string(frame_id)
    writer.strings(tuple(joint_names))
    return writer


class TrajectoryEncoder:
    """Encodes trajectories of one type, frame_id and set of joint names (the header encoded once)."""

    def __init__(self, layout: TrajectoryLayout, joint_names: Sequence[str], frame_id: str = "") -> None:
        self.layout = layout
        self._prefix = bytes(_header_writer(layout.type_name, joint_names, frame_id).buffer)

    def encode(self, stamp: Stamp, points: Sequence[MultiDOFPoint] | Sequence[JointPoint]) -> bytes:
        """The message's bytes (CodecError for a stamp out of range or arrays of the wrong shape)."""
        writer = CdrWriter(self.layout.type_name, self._prefix)
        writer.stamp_at(PAYLOAD_START, stamp, "header.stamp")
        writer.uint32(len(points))
        write_point = self.layout.write_point
        for point in points:
            write_point(writer, point)
        return bytes(writer.buffer)


class MultiDOFPointsEncoder:
    """Encodes MultiDOFJointTrajectories whose points hold one transform, one velocity and one
    acceleration each (the `reference` topic's layout), from bytes laid out once per point count.

    A point is given as its POINT_VALUES float64 in a row, little endian (the transform's 7,
    the velocity's 6, the acceleration's 6), and its time_from_start; `encode` joins them with
    the header and the counts and padding between, and gives the bytes
    `TrajectoryEncoder(MULTI_DOF, joint_names, frame_id).encode` gives for the same values.
    """

    def __init__(self, joint_names: Sequence[str], frame_id: str = "") -> None:
        header = bytes(_header_writer(MULTI_DOF_TYPE_NAME, joint_names, frame_id).buffer)
        self._header = header
        self._after_stamp = header[PAYLOAD_START + 8 :]  # frame_id and joint_names
        self._layouts: dict[int, tuple[bytes, list[tuple[bytes, bytes, bytes, bytes]]]] = {}

    def _lay_out(self, points: int) -> tuple[bytes, list[tuple[bytes, bytes, bytes, bytes]]]:
        """The points' count, and per point the bytes before each of its records and its time_from_start."""
        writer = CdrWriter(MULTI_DOF_TYPE_NAME, self._header)
        writer.uint32(points)
        count_end = len(writer.buffer)
        edges = []  # (start, end) of each record's values and of each time_from_start, in order
        for _ in range(points):
            for width in (TRANSFORM_WIDTH, TWIST_WIDTH, TWIST_WIDTH):
                writer.float64_records(np.zeros((1, width)), width, "points")
                edges.append((len(writer.buffer) - 8 * width, len(writer.buffer)))
            time_offset = writer.stamp(Stamp(0, 0))
            edges.append((time_offset, time_offset + 8))
        template = bytes(writer.buffer)
        starts = [count_end, *(end for _, end in edges)][: len(edges)]  # where each gap starts
        gaps = [template[start:end] for start, (end, _) in zip(starts, edges, strict=True)]
        layout = (template[len(self._header) : count_end], [tuple(gaps[k : k + 4]) for k in range(0, len(gaps), 4)])
        self._layouts[points] = layout
        return layout

    def encode(self, stamp: Stamp, points: Sequence[tuple[bytes, Stamp]]) -> bytes:
        """The message's bytes (CodecError for a stamp out of range or a point not of POINT_VALUES float64)."""
        count, gaps = self._layouts.get(len(points)) or self._lay_out(len(points))
        parts = [ENCAPSULATION, stamp_bytes(stamp, MULTI_DOF_TYPE_NAME, "header.stamp"), self._after_stamp, count]
        for (before_transform, before_velocity, before_acceleration, before_time), (values, time_from_start) in zip(
            gaps, points, strict=True
        ):
            if len(values) != _POINT_BYTES:
                raise CodecError(f"{MULTI_DOF_TYPE_NAME}: a point of {len(values)} bytes, not {POINT_VALUES} float64")
            parts += (
                before_transform,
                values[:_VELOCITY_START],
                before_velocity,
                values[_VELOCITY_START:_ACCELERATION_START],
                before_acceleration,
                values[_ACCELERATION_START:],
                before_time,
                stamp_bytes(time_from_start, MULTI_DOF_TYPE_NAME, "points.time_from_start"),
            )
        return b"".join(parts)
