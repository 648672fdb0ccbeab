"""std_msgs/Float64MultiArray as CDR bytes: layout (dim[], data_offset), data[].

The command topics (the forward_command_controller convention: no dimensions), task_error
and manipulability (one labelled dimension) carry this layout.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from ros_adapters.codecs.cdr import FLOAT64, LITTLE_ENDIAN, PAYLOAD_START, CdrReader, CdrWriter

TYPE_NAME = "std_msgs/Float64MultiArray"
#: The smallest MultiArrayDimension on the wire: an empty label (length + NUL) and two uint32.
_SMALLEST_DIMENSION = 4 + 1 + 3 + 4 + 4
#: No dimensions: the header, layout.dim's count, layout.data_offset and data's count (uint32 each),
#: 4 bytes of padding to the float64 alignment, then the values at byte 20.
_COMMAND_COUNTS = struct.Struct(f"<{PAYLOAD_START}xI4xI")
_COMMAND_DATA = _COMMAND_COUNTS.size + 4


class Dimension(NamedTuple):
    """A std_msgs/MultiArrayDimension."""

    label: str
    size: int
    stride: int


class Float64MultiArrayValues(NamedTuple):
    """A Float64MultiArray's fields; `data` is a read-only view into the bytes."""

    dims: tuple[Dimension, ...]
    data_offset: int
    data: np.ndarray


def decode_float64_multi_array(data: bytes) -> Float64MultiArrayValues:
    """The values of one message; CodecError if the bytes are not a Float64MultiArray."""
    reader = CdrReader(data, TYPE_NAME)
    dims = tuple(
        Dimension(
            reader.string("layout.dim.label"), reader.uint32("layout.dim.size"), reader.uint32("layout.dim.stride")
        )
        for _ in range(reader.count(_SMALLEST_DIMENSION, "layout.dim"))
    )
    data_offset = reader.uint32("layout.data_offset")
    return Float64MultiArrayValues(dims, data_offset, reader.float64s("data"))


class CommandArrayDecoder:
    """The data of Float64MultiArrays of `length` values and no dimensions (the command topics'
    layout), as `decode_float64_multi_array(data).data` gives it.

    Bytes of that layout are read with one unpack of the counts (per command, no reader); any
    others go through `decode_float64_multi_array`, for its checks and its one-line reason.
    As there, bytes after the values are ignored.
    """

    __slots__ = ("_size", "length")

    def __init__(self, length: int) -> None:
        self.length = length
        self._size = _COMMAND_DATA + 8 * length

    def data(self, data: bytes) -> np.ndarray:
        """The values, a read-only view into the bytes; CodecError if they are not a Float64MultiArray."""
        if self.length and len(data) >= self._size and data.startswith(LITTLE_ENDIAN):
            dims, count = _COMMAND_COUNTS.unpack_from(data)
            if dims == 0 and count == self.length:
                return np.frombuffer(data, FLOAT64, count, _COMMAND_DATA)
        return decode_float64_multi_array(data).data


class Float64MultiArrayEncoder:
    """Encodes Float64MultiArrays of one layout into a preallocated buffer.

    The layout is encoded once; each `encode` writes the data in place. Data of a new length
    lays the buffer out again (once per change).
    """

    def __init__(self, dims: Sequence[Dimension] = (), data_offset: int = 0) -> None:
        self.dims = tuple(Dimension(*dim) for dim in dims)
        self.data_offset = data_offset
        self._length: int | None = None

    @classmethod
    def labelled(cls, label: str, length: int) -> Float64MultiArrayEncoder:
        """One dimension named `label` of `length` values (ros_adapters.messages.float_array's layout)."""
        return cls([Dimension(label, length, length)])

    def _lay_out(self, length: int) -> None:
        writer = CdrWriter(TYPE_NAME)
        writer.uint32(len(self.dims))
        for dim in self.dims:
            writer.string(dim.label)
            writer.uint32(dim.size, "layout.dim.size")
            writer.uint32(dim.stride, "layout.dim.stride")
        writer.uint32(self.data_offset, "layout.data_offset")
        self._data = writer.float64_view(writer.float64s(np.zeros(length)), length)
        self._writer = writer
        self._length = length

    def encode(self, data: np.ndarray) -> bytes:
        """The message's bytes."""
        if len(data) != self._length:
            self._lay_out(len(data))
        self._data[:] = data
        return bytes(self._writer.buffer)


class Float64MultiArrayPublisher:
    """Publishes float arrays as Float64MultiArray bytes through an rclpy publisher of that type.

    The layout is `ros_adapters.messages.float_array`'s: none without a label (the command
    topics), one dimension of the array's length named `label` otherwise; the bytes are the
    ones rclpy would send for that message.
    """

    def __init__(self, publisher: Any) -> None:
        self.publisher = publisher
        self._layout: tuple[str, int] | None = None

    def publish(self, values: np.ndarray, label: str = "") -> None:
        layout = (label, len(values))
        if layout != self._layout:  # a new label or length: laid out again (once per change)
            self._encoder = Float64MultiArrayEncoder.labelled(*layout) if label else Float64MultiArrayEncoder()
            self._layout = layout
        self.publisher.publish(self._encoder.encode(values))

    def get_subscription_count(self) -> int:
        return self.publisher.get_subscription_count()
