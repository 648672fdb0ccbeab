"""sensor_msgs/JointState as CDR bytes: header, name[], position[], velocity[], effort[]."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from ros_adapters.codecs.cdr import (
    EMPTY_FLOAT64,
    FLOAT64,
    PAYLOAD_START,
    STAMP_END,
    CdrReader,
    CdrWriter,
    SameLayout,
    Stamp,
    StringsCache,
    aligned,
    read_stamp,
    stamp_bytes,
)

TYPE_NAME = "sensor_msgs/JointState"


class JointStateValues(NamedTuple):
    """A JointState's fields; the arrays are read-only views into the bytes they were decoded from."""

    stamp: Stamp
    frame_id: str
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


class _Layout(NamedTuple):
    """Where the fields of one JointState's bytes are, to read the next of the same layout."""

    same: SameLayout  # through position's count, then velocity's and effort's counts
    frame_id: str
    names: tuple[str, ...]
    position: tuple[int, int]  # the values' offset and count
    velocity: tuple[int, int]
    effort: tuple[int, int]


def _view(data: bytes, offset: int, count: int) -> np.ndarray:
    """The float64 sequence of `count` values at `offset`, as CdrReader.float64s gives it."""
    return np.frombuffer(data, FLOAT64, count, offset) if count else EMPTY_FLOAT64


class JointStateDecoder:
    """Decodes JointState bytes; the names are decoded again only when their bytes change.

    Bytes of the last message's layout (the same size, frame_id, names and array lengths: a
    sim's stream) are read at the offsets found then, with no reader: the same values.
    """

    def __init__(self) -> None:
        self._names = StringsCache()
        self._layout: _Layout | None = None

    def decode(self, data: bytes) -> JointStateValues:
        """The values of one message; CodecError if the bytes are not a JointState."""
        layout = self._layout
        if layout is not None and layout.same.matches(data):
            return JointStateValues(
                read_stamp(data, PAYLOAD_START),
                layout.frame_id,
                layout.names,
                _view(data, *layout.position),
                _view(data, *layout.velocity),
                _view(data, *layout.effort),
            )
        return self._read(data)

    def _read(self, data: bytes) -> JointStateValues:
        """`decode` field by field through a reader; the layout is kept for the next message."""
        reader = CdrReader(data, TYPE_NAME)
        stamp = reader.stamp("header.stamp")
        frame_id = reader.string("header.frame_id")
        names = self._names.read(reader, "name")
        count_offsets, arrays = [], []
        for what in ("position", "velocity", "effort"):
            count_offsets.append(aligned(reader.offset, 4))
            arrays.append(reader.float64s(what))
        position_count, velocity_count, effort_count = ((data[at : at + 4], at) for at in count_offsets)
        self._layout = _Layout(
            SameLayout(len(data), data[STAMP_END : position_count[1] + 4], (velocity_count, effort_count)),
            frame_id,
            names,
            *(
                (aligned(at + 4, 8) if array.size else at + 4, array.size)
                for at, array in zip(count_offsets, arrays, strict=True)
            ),
        )
        return JointStateValues(stamp, frame_id, names, *arrays)


class JointStateEncoder:
    """Encodes JointStates of fixed names from bytes laid out once.

    The header's frame_id, the names and each array's count and padding are encoded once per
    set of array lengths (again when they change); each `encode` joins those bytes with the
    stamp's and the arrays' own, with no writes field by field.
    """

    def __init__(self, names: Sequence[str], frame_id: str = "") -> None:
        self.names = tuple(names)
        self.frame_id = frame_id
        self._lengths: tuple[int, int, int] | None = None

    def _lay_out(self, lengths: tuple[int, int, int]) -> None:
        writer = CdrWriter(TYPE_NAME)
        stamp_offset = writer.stamp(Stamp(0, 0))
        writer.string(self.frame_id)
        writer.strings(self.names)
        offsets = [writer.float64s(np.zeros(length)) for length in lengths]
        template = bytes(writer.buffer)
        # The bytes between the stamp and the three arrays (what each encode leaves as laid out).
        starts = [0, stamp_offset + 8] + [offset + 8 * length for offset, length in zip(offsets, lengths, strict=True)]
        ends = [stamp_offset, *offsets, len(template)]
        self._pieces = tuple(template[start:end] for start, end in zip(starts, ends, strict=True))
        self._lengths = lengths

    def encode(self, stamp: Stamp, position: np.ndarray, velocity: np.ndarray, effort: np.ndarray) -> bytes:
        """The message's bytes (CodecError for a stamp out of range)."""
        lengths = (len(position), len(velocity), len(effort))
        if lengths != self._lengths:
            self._lay_out(lengths)
        header, before_position, before_velocity, before_effort, after = self._pieces
        return b"".join(
            (
                header,
                stamp_bytes(stamp, TYPE_NAME, "header.stamp"),
                before_position,
                np.asarray(position, FLOAT64).tobytes(),
                before_velocity,
                np.asarray(velocity, FLOAT64).tobytes(),
                before_effort,
                np.asarray(effort, FLOAT64).tobytes(),
                after,
            )
        )
