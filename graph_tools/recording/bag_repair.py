"""bag_repair: copy every message still readable in a broken rosbag2 bag into a new, clean bag.

    bag_repair <broken bag> <new bag> [--storage mcap|sqlite3]

What it repairs: a bag that bag_record (or anything writing with rosbags) left behind when
it was killed (kill -9, a crash, a power cut): no metadata.yaml, an .mcap without its summary
and footer, possibly cut in the middle of a record; an .mcap with garbage appended or written
over part of it; an sqlite3 bag without metadata.yaml. The .mcap is read record by record
from its start, as far as the records make sense: schemas, channels and messages, in chunks
or not; a chunk that does not decompress or fails its checksum is skipped, the walk stops at
the footer or at the first record that is cut short or is not an MCAP record. Every message
is checked by deserializing it (Jazzy types, or the bag's own definitions for other types);
those that do not deserialize are left out and counted. The new bag is written with
rosbags' Writer (mcap by default) and has the topics' types, definitions and offered QoS.

Prints what was recovered (`recovered N messages on T topics ...`) and exits 0; one-line
errors and exit 2 when nothing can be repaired (no bag there, not a bag, the output exists).
"""

from __future__ import annotations

import argparse
import sqlite3
import struct
import sys
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rosbags.rosbag2 import Writer, WriterError
from rosbags.rosbag2.metadata import parse_qos
from rosbags.rosbag2.storage_mcap import decompress, get_qos
from rosbags.typesys import get_types_from_idl, get_types_from_msg

from graph_tools.recording.bags import STORAGE_PLUGINS, jazzy_typestore

MAGIC = b"\x89MCAP0\r\n"
OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 0x02, 0x03, 0x04, 0x05, 0x06
KNOWN_OPS = set(range(0x01, 0x11))


class BagRepairError(Exception):
    """What cannot be repaired, in one line."""


@dataclass
class Topic:
    name: str
    msgtype: str
    msgdef: str = ""  # the bag's definition text ('' if none)
    encoding: str = "ros2msg"
    qos: list = field(default_factory=list)


@dataclass
class Scan:
    """What a broken bag holds: its topics and messages (topic name, time, CDR), and what was wrong."""

    topics: dict[int, Topic] = field(default_factory=dict)
    messages: list[tuple[int, int, bytes]] = field(default_factory=list)  # (topic id, time ns, data)
    problems: list[str] = field(default_factory=list)


class _Cut(Exception):
    """The records end here (cut short or garbage)."""


def _records(data: bytes | memoryview, start: int, where: str) -> Iterator[tuple[int, memoryview, int]]:
    """(opcode, body, offset) of each MCAP record from `start`; raises _Cut where they stop making sense."""
    view = memoryview(data)
    offset = start
    while offset < len(view):
        if len(view) - offset < 9:
            raise _Cut(f"{where}: cut short at byte {offset}")
        op = view[offset]
        (length,) = struct.unpack_from("<Q", view, offset + 1)
        if op not in KNOWN_OPS:
            raise _Cut(f"{where}: no MCAP record at byte {offset} (garbage)")
        if length > len(view) - offset - 9:
            raise _Cut(f"{where}: record at byte {offset} cut short")
        yield op, view[offset + 9 : offset + 9 + length], offset
        offset += 9 + length


class _Fields:
    """Little-endian MCAP fields of a record body."""

    def __init__(self, body: memoryview) -> None:
        self.body, self.at = body, 0

    def take(self, fmt: str) -> int:
        (value,) = struct.unpack_from(fmt, self.body, self.at)
        self.at += struct.calcsize(fmt)
        return value

    def raw(self, size: int) -> bytes:
        if size > len(self.body) - self.at:
            raise struct.error("field beyond the record")
        value = bytes(self.body[self.at : self.at + size])
        self.at += size
        return value

    def string(self) -> str:
        return self.raw(self.take("<I")).decode()


def scan_mcap(path: Path) -> Scan:
    scan = Scan()
    data = path.read_bytes()
    if not data.startswith(MAGIC):
        raise BagRepairError(f"{path} is not an MCAP file (no MCAP magic at its start)")
    schemas: dict[int, tuple[str, str, str]] = {}  # id: (name, encoding, text)
    chunks = 0

    def walk(records: Iterator[tuple[int, memoryview, int]], where: str) -> bool:
        """Take in the records; False at the footer."""
        nonlocal chunks
        for op, body, offset in records:
            fields = _Fields(body)
            try:
                if op == OP_FOOTER and where == "file":
                    extra = len(data) - (offset + 9 + len(body) + len(MAGIC))
                    if extra > 0:
                        scan.problems.append(f"{extra} bytes after the end of the MCAP data ignored")
                    return False
                if op == OP_SCHEMA:
                    sid = fields.take("<H")
                    schemas[sid] = (fields.string(), fields.string(), fields.raw(fields.take("<I")).decode())
                elif op == OP_CHANNEL:
                    cid, sid = fields.take("<H"), fields.take("<H")
                    topic, encoding = fields.string(), fields.string()
                    metadata = fields.raw(fields.take("<I"))
                    name, schema_encoding, text = schemas.get(sid, ("", "", ""))
                    if not name:
                        scan.problems.append(f"channel {topic}: no schema {sid}")
                        continue
                    if encoding != "cdr":
                        scan.problems.append(f"channel {topic}: encoding {encoding!r}, not cdr")
                        continue
                    scan.topics.setdefault(cid, Topic(topic, name, text, schema_encoding, get_qos(metadata)))
                elif op == OP_MESSAGE:
                    cid, _sequence, log_time, _publish_time = struct.unpack_from("<HIQQ", body)
                    scan.messages.append((cid, log_time, bytes(body[22:])))
                elif op == OP_CHUNK:
                    fields.take("<Q"), fields.take("<Q")
                    size, crc = fields.take("<Q"), fields.take("<I")
                    compression = fields.string()
                    compressed = fields.raw(fields.take("<Q"))
                    try:
                        inner = decompress(compressed, compression, size, crc)
                    except Exception as error:
                        scan.problems.append(f"chunk at byte {offset} skipped: {' '.join(str(error).split())}")
                        continue
                    chunks += 1
                    try:
                        walk(_records(inner, 0, f"chunk at byte {offset}"), "chunk")
                    except _Cut as cut:
                        scan.problems.append(str(cut))
            except (struct.error, UnicodeDecodeError) as error:
                raise _Cut(f"{where}: record at byte {offset} is malformed ({error})") from None
        return True

    try:
        if walk(_records(data, len(MAGIC), "file"), "file"):
            scan.problems.append("no footer (the recording did not end with close())")
    except _Cut as cut:
        scan.problems.append(str(cut))
    return scan


def scan_sqlite3(path: Path) -> Scan:
    scan = Scan()
    try:
        connection = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            columns = {row[1] for row in connection.execute("PRAGMA table_info(topics)")}
            qos_column = "offered_qos_profiles" if "offered_qos_profiles" in columns else "''"
            for tid, name, msgtype, qos in connection.execute(f"SELECT id, name, type, {qos_column} FROM topics"):
                scan.topics[tid] = Topic(name, msgtype, "", "", parse_qos(qos) if qos else [])
            for tid, stamp, data in connection.execute("SELECT topic_id, timestamp, data FROM messages"):
                scan.messages.append((tid, stamp, bytes(data)))
        finally:
            connection.close()
    except sqlite3.DatabaseError as error:
        if not scan.topics:
            raise BagRepairError(f"{path} is not a readable sqlite3 bag: {error}") from error
        scan.problems.append(f"{path.name}: read stopped: {error}")
    return scan


def _register(typestore: Any, topic: Topic) -> str | None:
    """Make the typestore know topic's type (from the bag's definition if needed); why not, or None."""
    if topic.msgtype in typestore.types:
        return None
    if not topic.msgdef:
        return f"{topic.msgtype} is unknown and the bag has no definition of it"
    try:
        if topic.encoding == "ros2msg":
            types = get_types_from_msg(topic.msgdef, topic.msgtype)
        else:
            types = get_types_from_idl(topic.msgdef)
        typestore.register(types)
    except Exception as error:
        return f"{topic.msgtype}: its definition in the bag does not parse ({' '.join(str(error).split())})"
    return None if topic.msgtype in typestore.types else f"{topic.msgtype} is not in its own definition"


def find_storage(bag: Path) -> Path:
    if not bag.exists():
        raise BagRepairError(f"{bag} does not exist")
    if bag.is_file():
        return bag
    files = sorted(bag.glob("*.mcap")) + sorted(bag.glob("*.db3"))
    if not files:
        raise BagRepairError(f"{bag} holds no .mcap or .db3 file")
    if len(files) > 1:
        raise BagRepairError(f"{bag} holds several storage files ({', '.join(f.name for f in files)}); give one")
    return files[0]


@dataclass
class RepairReport:
    recovered: int
    topics: dict[str, int]
    dropped: int
    problems: list[str]
    output: Path

    def text(self) -> str:
        lines = [
            f"recovered {self.recovered} messages on {len(self.topics)} topics into {self.output}"
            + (f"; {self.dropped} unreadable messages left out" if self.dropped else "")
        ]
        lines += [f"  {topic}: {count}" for topic, count in sorted(self.topics.items())]
        lines += [f"  note: {problem}" for problem in self.problems]
        return "\n".join(lines)


def repair(bag: str | Path, output: str | Path, storage: str = "mcap") -> RepairReport:
    """Write every readable message of `bag` (a directory or its .mcap/.db3) into the new bag `output`."""
    source, target = find_storage(Path(bag)), Path(output)
    if target.exists():
        raise BagRepairError(f"{target} exists already; give a new bag directory")
    if source.suffix == ".db3":
        scan = scan_sqlite3(source)
    else:
        try:
            scan = scan_mcap(source)
        except OSError as error:
            raise BagRepairError(f"cannot read {source}: {error}") from error
    typestore = jazzy_typestore()
    unusable: dict[int, str] = {}
    for tid, topic in scan.topics.items():
        why = _register(typestore, topic)
        if why is not None:
            unusable[tid] = why
            scan.problems.append(f"{topic.name} left out: {why}")
    scan.messages.sort(key=lambda message: message[1])
    writer = Writer(target, version=9, storage_plugin=STORAGE_PLUGINS[storage])
    try:
        writer.open()
    except (WriterError, OSError) as error:
        raise BagRepairError(f"cannot create {target}: {error}") from error
    connections: dict[int, Any] = {}
    counts: dict[str, int] = {}
    dropped = 0
    try:
        for tid, stamp, data in scan.messages:
            topic = scan.topics.get(tid)
            if topic is None or tid in unusable:
                dropped += 1
                continue
            try:
                typestore.deserialize_cdr(data, topic.msgtype)
            except Exception:
                dropped += 1
                continue
            if tid not in connections:
                connections[tid] = writer.add_connection(
                    topic.name, topic.msgtype, typestore=typestore, offered_qos_profiles=topic.qos
                )
            writer.write(connections[tid], stamp, data)
            counts[topic.name] = counts.get(topic.name, 0) + 1
    finally:
        writer.close()
    if dropped:
        scan.problems.append(f"{dropped} messages did not deserialize or had no usable channel")
    return RepairReport(sum(counts.values()), counts, dropped, scan.problems, target)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bag_repair", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", help="the broken bag (its directory, or its .mcap / .db3 file)")
    parser.add_argument("output", help="the new bag directory (must not exist)")
    parser.add_argument("--storage", choices=sorted(STORAGE_PLUGINS), default="mcap", help="storage of the new bag")
    arguments = parser.parse_args(argv)
    try:
        report = repair(arguments.bag, arguments.output, arguments.storage)
    except BagRepairError as error:
        print(f"bag_repair: error: {' '.join(str(error).split())}", file=sys.stderr)
        return 2
    print(report.text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
