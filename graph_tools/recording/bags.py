"""What the bag tools share: the Jazzy typestore, the storages, and one reader that reports a broken bag in one line.

`open_bag(path)` opens a rosbag2 bag (mcap or sqlite3) with rosbags' AnyReader; what rosbags
raises while opening it, reading its messages or deserializing them becomes a BagReadError
(one line, with the way out: bag_repair). Errors of the caller's own code inside the `with`
are not touched.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag2 import ReaderError, StoragePlugin
from rosbags.typesys import Stores, get_typestore

STORAGE_PLUGINS = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
#: Depth of the bag tools' queues: deep enough for a burst while the writer (or a subscriber) is busy.
QUEUE_DEPTH = 1000
# What rosbags' readers raise on a broken bag (cut short, garbage, unknown definitions, no metadata.yaml).
BAG_DATA_ERRORS = (
    AnyReaderError,
    ReaderError,
    OSError,
    ValueError,
    KeyError,
    IndexError,
    ArithmeticError,
    struct.error,
)


def jazzy_typestore() -> Any:
    """A new typestore of the ROS 2 Jazzy message types (new each call: a caller may register more)."""
    return get_typestore(Stores.ROS2_JAZZY)


class BagReadError(ValueError):
    """A bag rosbags cannot read, in one line, with the way out."""

    def __init__(self, path: str | Path, error: BaseException) -> None:
        text = " ".join(str(error).split()) or type(error).__name__
        super().__init__(f"cannot read the bag {path}: {text} (bag_repair <bag> <new bag> recovers what is readable)")


class BagReader:
    """An open bag: AnyReader's connections, times, messages and deserialize, raising BagReadError."""

    def __init__(self, reader: AnyReader, path: Path) -> None:
        self._reader, self.path = reader, path

    @property
    def connections(self) -> list:
        return self._reader.connections

    @property
    def start_time(self) -> int:
        return self._reader.start_time

    @property
    def end_time(self) -> int:
        return self._reader.end_time

    def messages(self, connections: Sequence[Any] = (), start: int | None = None) -> Iterator[tuple[Any, int, bytes]]:
        """(connection, bag time [ns], CDR data) in time order, of `connections` (all if empty)."""
        try:
            iterator = self._reader.messages(connections=connections, start=start)
            while True:
                try:
                    item = next(iterator)
                except StopIteration:
                    return
                yield item
        except BAG_DATA_ERRORS as error:
            raise BagReadError(self.path, error) from error

    def deserialize(self, data: bytes, msgtype: str) -> Any:
        try:
            return self._reader.deserialize(data, msgtype)
        except BAG_DATA_ERRORS as error:
            raise BagReadError(self.path, error) from error


@contextmanager
def open_bag(path: str | Path) -> Iterator[BagReader]:
    """The bag at `path` (its directory) open for reading, with the Jazzy types and the bag's own."""
    path = Path(path)
    try:
        reader = AnyReader([path], default_typestore=jazzy_typestore())
        reader.open()
    except BAG_DATA_ERRORS as error:
        raise BagReadError(path, error) from error
    try:
        yield BagReader(reader, path)
    finally:
        reader.close()
