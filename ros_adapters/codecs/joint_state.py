"""sensor_msgs/JointState as CDR bytes: header, name[], position[], velocity[], effort[]."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from ros_adapters.codecs.cdr import CdrReader, CdrWriter, Stamp, StringsCache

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
    """Encodes JointStates of fixed names into one preallocated buffer.

    The header's frame_id and the names are encoded once; each `encode` writes the stamp and
    the arrays in place. Arrays of new lengths lay the buffer out again (once per change).
    """

    def __init__(self, names: Sequence[str], frame_id: str = "") -> None:
        self.names = tuple(names)
        self.frame_id = frame_id
        self._lengths: tuple[int, int, int] | None = None

    def _lay_out(self, lengths: tuple[int, int, int]) -> None:
        writer = CdrWriter(TYPE_NAME)
        self._stamp_offset = writer.stamp(Stamp(0, 0))
        writer.string(self.frame_id)
        writer.strings(self.names)
        offsets = [writer.float64s(np.zeros(length)) for length in lengths]
        self._writer = writer
        self._arrays = [writer.float64_view(offset, length) for offset, length in zip(offsets, lengths, strict=True)]
        self._lengths = lengths

    def encode(self, stamp: Stamp, position: np.ndarray, velocity: np.ndarray, effort: np.ndarray) -> bytes:
        """The message's bytes (CodecError for a stamp out of range)."""
        lengths = (len(position), len(velocity), len(effort))
        if lengths != self._lengths:
            self._lay_out(lengths)
        self._writer.stamp_at(self._stamp_offset, stamp, "header.stamp")
        for array, values in zip(self._arrays, (position, velocity, effort), strict=True):
            array[:] = values
        return bytes(self._writer.buffer)
