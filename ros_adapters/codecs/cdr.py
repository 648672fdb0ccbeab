"""Little-endian CDR (XCDR1, the encoding rmw_fastrtps puts on the wire) read and written by hand.

A serialized ROS 2 message is a 4-byte encapsulation header (00 01 00 00: CDR, little
endian) and the payload. Every primitive is aligned to its own size, counted from the start
of the payload (byte 4 of the buffer): uint32 and int32 to 4, float64 to 8. A string is a
uint32 length that counts its terminating NUL, then the UTF-8 bytes and the NUL. A sequence
is a uint32 count, then its elements; Fast CDR aligns a sequence's first element only when
there is one, so an empty float64 sequence is four bytes with no padding after them.

rclpy leaves the padding bytes as they were in its buffer (stale bytes of earlier messages);
the reader ignores them, the writer writes zeros.
"""

from __future__ import annotations

import operator
import struct
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from control_core.time import nanoseconds

#: CDR, little endian, no options.
ENCAPSULATION = b"\x00\x01\x00\x00"
#: Where the payload starts: alignment is counted from here.
PAYLOAD_START = len(ENCAPSULATION)
#: What CdrReader checks of the encapsulation: little-endian CDR.
LITTLE_ENDIAN = ENCAPSULATION[:2]
#: Where a message that starts with a header's stamp has its stamp's end.
STAMP_END = PAYLOAD_START + 8
FLOAT64 = np.dtype("<f8")
_UINT32 = struct.Struct("<I")
_TIME = struct.Struct("<iI")
#: What a reader gives for an empty float64 sequence.
EMPTY_FLOAT64 = np.empty(0, dtype=FLOAT64)
EMPTY_FLOAT64.flags.writeable = False
_NANOSECONDS_PER_SECOND = 1_000_000_000


class CodecError(ValueError):
    """Bytes that are not a message of the expected layout, or values no message can carry; the text says why."""


class Stamp(NamedTuple):
    """A builtin_interfaces/Time or Duration as it is on the wire: int32 sec, uint32 nanosec."""

    sec: int
    nanosec: int

    @classmethod
    def from_ns(cls, ns: int) -> Stamp:
        """The stamp of ns nanoseconds (nanosec in [0, 1e9), as rclpy's Time.to_msg gives it)."""
        return tuple.__new__(cls, divmod(ns, _NANOSECONDS_PER_SECOND))  # cls(sec, nanosec) without its Python __new__

    @property
    def ns(self) -> int:
        """The time [ns] the stamp stands for."""
        return nanoseconds(self.sec, self.nanosec)


def aligned(offset: int, alignment: int) -> int:
    """The first offset from `offset` on at an `alignment` boundary (counted from the payload's start)."""
    return offset + (PAYLOAD_START - offset) % alignment


class SameLayout:
    """What a stream's next message must share with the last one to be read at the last one's
    offsets, with no reader (the joint_states and trajectory decoders' fast path): its size, the
    encapsulation, the bytes after the header's stamp up to the end of the first sequence's count
    (frame_id, the names, that count) and each later sequence's count (its 4 bytes and their
    offset). With these equal every field is where it was; only the values (and padding) differ.
    """

    __slots__ = ("_expected", "_pick", "size")

    def __init__(self, size: int, block: bytes, counts: Sequence[tuple[bytes, int]]) -> None:
        self.size = size
        spans = ((LITTLE_ENDIAN, 0), (block, STAMP_END), *counts)
        # one itemgetter call slices every span (at least two, so it gives a tuple)
        self._pick = operator.itemgetter(*(slice(offset, offset + len(part)) for part, offset in spans))
        self._expected = tuple(part for part, _ in spans)

    def matches(self, data: bytes) -> bool:
        return len(data) == self.size and self._pick(data) == self._expected


def read_stamp(data: bytes, offset: int) -> Stamp:
    """The Time or Duration at `offset` of bytes already known to hold one there."""
    return Stamp._make(_TIME.unpack_from(data, offset))


class CdrReader:
    """Reads one serialized message front to back; every read checks the buffer's end first.

    Arrays are read-only numpy views into the bytes (no copy): they live as long as the bytes.
    """

    __slots__ = ("data", "offset", "type_name")

    def __init__(self, data: bytes, type_name: str) -> None:
        if len(data) < PAYLOAD_START:
            raise CodecError(f"{type_name}: {len(data)} bytes, shorter than the 4-byte CDR header")
        if data[0] != 0 or data[1] != 1:
            raise CodecError(f"{type_name}: encapsulation {data[:2].hex()} is not little-endian CDR (0001)")
        self.data = data
        self.offset = PAYLOAD_START
        self.type_name = type_name

    def _take(self, size: int, alignment: int, what: str, part: str = "") -> int:
        """The offset of `size` bytes at the next `alignment` boundary; the reader moves past them.

        `part` + `what` name the field in the error (formatted only on error: this runs per field).
        """
        start = self.offset + (PAYLOAD_START - self.offset) % alignment
        end = start + size
        if end > len(self.data):
            raise CodecError(
                f"{self.type_name}: {part}{what} at byte {start} needs {size} bytes, "
                f"past the end ({len(self.data)} bytes)"
            )
        self.offset = end
        return start

    def align(self, alignment: int) -> None:
        """Move to the next `alignment` boundary (over padding)."""
        self._take(0, alignment, "padding")

    def uint32(self, what: str, part: str = "") -> int:
        return _UINT32.unpack_from(self.data, self._take(4, 4, what, part))[0]

    def count(self, minimum_element_size: int, what: str) -> int:
        """A sequence's length, refused when even the smallest elements could not fit in the bytes left."""
        count = _UINT32.unpack_from(self.data, self._take(4, 4, what, "the length of "))[0]
        if count * minimum_element_size > len(self.data) - self.offset:
            raise CodecError(
                f"{self.type_name}: {what} claims {count} elements at byte {self.offset}, "
                f"more than the {len(self.data) - self.offset} bytes left hold"
            )
        return count

    def stamp(self, what: str) -> Stamp:
        return read_stamp(self.data, self._take(8, 4, what))

    def string(self, what: str) -> str:
        data = self.data
        length = _UINT32.unpack_from(data, self._take(4, 4, what, "the length of "))[0]
        start = self._take(length, 1, what)
        end = start + length
        if length and data[end - 1] == 0:  # the NUL; Fast CDR accepts a string without it too
            end -= 1
        try:
            return data[start:end].decode()
        except UnicodeDecodeError as error:
            raise CodecError(f"{self.type_name}: {what} at byte {start} is not UTF-8 ({error.reason})") from None

    def strings(self, what: str) -> list[str]:
        return [self.string(what) for _ in range(self.count(4, what))]

    def skip_block(self, block: bytes) -> bool:
        """Move past `block` if the bytes at the reader's offset are exactly it."""
        if self.data.startswith(block, self.offset):
            self.offset += len(block)
            return True
        return False

    def float64s(self, what: str) -> np.ndarray:
        """A float64 sequence as a read-only view, shape (count,)."""
        count = self.count(8, what)
        if count == 0:
            return EMPTY_FLOAT64
        return np.frombuffer(self.data, FLOAT64, count, self._take(8 * count, 8, what))

    def float64_array(self, count: int, what: str) -> np.ndarray:
        """`count` float64 of fixed fields or a fixed-size array (no length on the wire) as a read-only view."""
        return np.frombuffer(self.data, FLOAT64, count, self._take(8 * count, 8, what))

    def float64_records(self, width: int, what: str) -> np.ndarray:
        """A sequence of structs of `width` float64 each (Transform: 7, Twist: 6), shape (count, width)."""
        count = self.count(8 * width, what)
        if count == 0:
            return EMPTY_FLOAT64.reshape(0, width)
        start = self._take(8 * width * count, 8, what)
        return np.frombuffer(self.data, FLOAT64, width * count, start).reshape(count, width)


class StringsCache:
    """A string sequence (names that rarely change) decoded again only when its bytes change."""

    __slots__ = ("_block", "_values")

    def __init__(self) -> None:
        self._block: bytes | None = None
        self._values: tuple[str, ...] = ()

    def read(self, reader: CdrReader, what: str) -> tuple[str, ...]:
        reader.align(4)
        if self._block is None or not reader.skip_block(self._block):
            start = reader.offset
            self._values = tuple(reader.strings(what))
            self._block = reader.data[start : reader.offset]
        return self._values


class CdrWriter:
    """Appends a message's fields to a bytearray that starts with the encapsulation header."""

    __slots__ = ("buffer", "type_name")

    def __init__(self, type_name: str, prefix: bytes = ENCAPSULATION) -> None:
        self.buffer = bytearray(prefix)
        self.type_name = type_name

    def _align(self, alignment: int) -> None:
        self.buffer += bytes((PAYLOAD_START - len(self.buffer)) % alignment)

    def uint32(self, value: int, what: str = "a uint32") -> None:
        self._align(4)
        try:
            self.buffer += _UINT32.pack(value)
        except struct.error:
            raise CodecError(f"{self.type_name}: {what} {value} is not a uint32") from None

    def stamp(self, stamp: Stamp, what: str = "a stamp") -> int:
        """Write a Time or Duration; returns its offset."""
        self._align(4)
        offset = len(self.buffer)
        self.buffer += bytes(_TIME.size)
        self.stamp_at(offset, stamp, what)
        return offset

    def stamp_at(self, offset: int, stamp: Stamp, what: str = "a stamp") -> None:
        """Overwrite the Time or Duration written at `offset`."""
        try:
            _TIME.pack_into(self.buffer, offset, *stamp)
        except struct.error:
            raise _stamp_error(self.type_name, what, stamp) from None

    def string(self, value: str) -> None:
        encoded = value.encode()
        self.uint32(len(encoded) + 1)
        self.buffer += encoded
        self.buffer.append(0)

    def strings(self, values: list[str] | tuple[str, ...]) -> None:
        self.uint32(len(values))
        for value in values:
            self.string(value)

    def float64s(self, values: np.ndarray) -> int:
        """Write a float64 sequence (any shape, flattened in C order); returns the offset of its values."""
        array = np.ascontiguousarray(values, dtype=FLOAT64)
        self.uint32(array.size)
        if array.size:
            self._align(8)
        offset = len(self.buffer)
        self.buffer += array.tobytes()
        return offset

    def float64_array(self, count: int) -> int:
        """Room for `count` float64 of fixed fields (zeros, no length); returns their offset."""
        self._align(8)
        offset = len(self.buffer)
        self.buffer += bytes(8 * count)
        return offset

    def float64_records(self, records: np.ndarray, width: int, what: str) -> None:
        """Write a sequence of structs of `width` float64 each from an array of shape (count, width)."""
        array = np.ascontiguousarray(records, dtype=FLOAT64)
        if array.ndim != 2 or array.shape[1] != width:
            raise CodecError(f"{self.type_name}: {what} must have shape (count, {width}), not {array.shape}")
        self.uint32(array.shape[0])
        if array.size:
            self._align(8)
        self.buffer += array.tobytes()

    def float64_view(self, offset: int, count: int) -> np.ndarray:
        """A writable view of `count` float64 at `offset` of the buffer (the buffer may not grow after)."""
        return np.frombuffer(self.buffer, FLOAT64, count, offset)


def stamp_bytes(stamp: Stamp, type_name: str, what: str = "a stamp") -> bytes:
    """A Time or Duration's 8 bytes on the wire (4-aligned: the caller puts them at such an offset)."""
    try:
        return _TIME.pack(*stamp)
    except struct.error:
        raise _stamp_error(type_name, what, stamp) from None


def _stamp_error(type_name: str, what: str, stamp: Stamp) -> CodecError:
    return CodecError(f"{type_name}: {what} {tuple(stamp)} does not fit (int32 sec, uint32 nanosec)")
