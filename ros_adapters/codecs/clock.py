"""rosgraph_msgs/Clock as CDR bytes: one builtin_interfaces/Time."""

from __future__ import annotations

import struct

from control_core.time import nanoseconds
from ros_adapters.codecs.cdr import ENCAPSULATION, LITTLE_ENDIAN, CdrReader, CodecError, Stamp

TYPE_NAME = "rosgraph_msgs/Clock"
_CLOCK = struct.Struct(f"<{len(ENCAPSULATION)}siI")
_CLOCK_TIME = struct.Struct(f"<{len(ENCAPSULATION)}xiI")  # the Time after the header, read alone


def decode_clock(data: bytes) -> Stamp:
    """The clock's time; CodecError if the bytes are not a Clock.

    Bytes long enough with the little-endian header are read in one unpack (per /clock tick,
    no reader); any others go through CdrReader for its checks and its one-line reason."""
    if len(data) >= _CLOCK.size and data.startswith(LITTLE_ENDIAN):
        return Stamp._make(_CLOCK_TIME.unpack_from(data))
    return CdrReader(data, TYPE_NAME).stamp("clock")


def decode_clock_ns(data: bytes) -> int:
    """The clock's time [ns] (`decode_clock(data).ns`, in one unpack for a well-formed Clock)."""
    if len(data) >= _CLOCK.size and data.startswith(LITTLE_ENDIAN):
        sec, nanosec = _CLOCK_TIME.unpack_from(data)
        return nanoseconds(sec, nanosec)
    return CdrReader(data, TYPE_NAME).stamp("clock").ns


def encode_clock(stamp: Stamp) -> bytes:
    """The bytes of a Clock at `stamp`."""
    try:
        return _CLOCK.pack(ENCAPSULATION, *stamp)
    except struct.error:
        raise CodecError(f"{TYPE_NAME}: clock {tuple(stamp)} does not fit (int32 sec, uint32 nanosec)") from None
