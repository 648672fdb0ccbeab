"""geometry_msgs/WrenchStamped as CDR bytes: header, then force and torque (two Vector3, six float64).

The six float64 follow the header's frame_id at the next 8-byte boundary, so their offset
depends on the frame name's length; on the wire they are [f_x, f_y, f_z, mu_x, mu_y, mu_z].
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ros_adapters.codecs.cdr import FLOAT64, CdrReader, CdrWriter, CodecError, Stamp, stamp_bytes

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
    """Encodes WrenchStampeds of one frame from bytes laid out once.

    The header's frame_id and the padding before the six values are encoded once; each
    `encode` joins them with the stamp's and the values' own bytes.
    """

    def __init__(self, frame_id: str) -> None:
        self.frame_id = frame_id
        writer = CdrWriter(TYPE_NAME)
        stamp_offset = writer.stamp(Stamp(0, 0))
        writer.string(frame_id)
        wrench_offset = writer.float64_array(WRENCH_SIZE)
        template = bytes(writer.buffer)
        self._header, self._frame = template[:stamp_offset], template[stamp_offset + 8 : wrench_offset]

    def encode(self, stamp: Stamp, wrench: np.ndarray) -> bytes:
        """The bytes of [f; mu] (6,) [N, N m] at `stamp` (CodecError for a stamp out of range)."""
        values = np.asarray(wrench, FLOAT64)
        if values.shape != (WRENCH_SIZE,):
            raise CodecError(f"{TYPE_NAME}: the wrench must be {WRENCH_SIZE} values, not shape {values.shape}")
        return b"".join((self._header, stamp_bytes(stamp, TYPE_NAME, "header.stamp"), self._frame, values.tobytes()))
