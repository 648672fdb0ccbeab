"""sensor_msgs/JointState as CDR bytes: header, name[], position[], velocity[], effort[]."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from ros_adapters.codecs.cdr import FLOAT64, CdrReader, CdrWriter, Stamp, StringsCache, stamp_bytes

TYPE_NAME = "sensor_msgs/JointState"


class JointStateValues(NamedTuple):
    """A JointState's fields; the arrays are read-only views into the bytes they were decoded from."""

    stamp: Stamp
    frame_id: str
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


class JointStateDecoder:
    """Decodes JointState bytes; the names are decoded again only when their bytes change."""

    def __init__(self) -> None:
        self._names = StringsCache()

    def decode(self, data: bytes) -> JointStateValues:
        """The values of one message; CodecError if the bytes are not a JointState."""
        reader = CdrReader(data, TYPE_NAME)
        stamp = reader.stamp("header.stamp")
        frame_id = reader.string("header.frame_id")
        return JointStateValues(
            stamp,
            frame_id,
            self._names.read(reader, "name"),
            reader.float64s("position"),
            reader.float64s("velocity"),
            reader.float64s("effort"),
        )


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
