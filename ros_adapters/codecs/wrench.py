"""geometry_msgs/WrenchStamped as CDR bytes: header, then force and torque (two Vector3, six float64).

The six float64 follow the header's frame_id at the next 8-byte boundary, so their offset
depends on the frame name's length; on the wire they are [f_x, f_y, f_z, mu_x, mu_y, mu_z].
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ros_adapters.codecs.cdr import CdrReader, CdrWriter, Stamp

TYPE_NAME = "geometry_msgs/WrenchStamped"
#: force (x, y, z) then torque (x, y, z).
WRENCH_SIZE = 6


class WrenchStampedValues(NamedTuple):
    """A WrenchStamped's fields; `wrench` [f; mu] (6,) [N, N m] is a read-only view into the bytes."""

    stamp: Stamp
    frame_id: str
    wrench: np.ndarray


def decode_wrench_stamped(data: bytes) -> WrenchStampedValues:
    """The values of one message; CodecError if the bytes are not a WrenchStamped."""
    reader = CdrReader(data, TYPE_NAME)
    stamp = reader.stamp("header.stamp")
    frame_id = reader.string("header.frame_id")
    return WrenchStampedValues(stamp, frame_id, reader.float64_array(WRENCH_SIZE, "wrench"))


class WrenchStampedEncoder:
    """Encodes WrenchStampeds of one frame into a preallocated buffer.

    The header's frame_id is encoded once; each `encode` writes the stamp and the six values in place.
    """

    def __init__(self, frame_id: str) -> None:
        self.frame_id = frame_id
        writer = CdrWriter(TYPE_NAME)
        self._stamp_offset = writer.stamp(Stamp(0, 0))
        writer.string(frame_id)
        self._wrench = writer.float64_view(writer.float64_array(WRENCH_SIZE), WRENCH_SIZE)
        self._writer = writer

    def encode(self, stamp: Stamp, wrench: np.ndarray) -> bytes:
        """The bytes of [f; mu] (6,) [N, N m] at `stamp` (CodecError for a stamp out of range)."""
        self._writer.stamp_at(self._stamp_offset, stamp, "header.stamp")
        self._wrench[:] = wrench
        return bytes(self._writer.buffer)
