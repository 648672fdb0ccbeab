"""Broken bags: what a kill -9 of bag_record leaves and bag_repair recovers; hand-broken bags give one-line errors."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from mcap.reader import make_reader
from processes import ros_args, running
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from std_msgs.msg import Float64MultiArray

from graph_tools.plots import plot_run
from graph_tools.recording import bag_repair
from graph_tools.recording.bag_play import BagReadError, bag_messages

REPO = Path(__file__).resolve().parents[1]
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
FLOATS = "std_msgs/msg/Float64MultiArray"
MESSAGES, PER_CHUNK, PERIOD_NS, START_NS = 500, 100, 10_000_000, 1_000_000_000
KINDS = ["truncated", "garbage appended", "garbage inside", "unknown type", "no metadata.yaml"]


def sample(i: int) -> bytes:
    layout = TYPESTORE.types["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
    return TYPESTORE.serialize_cdr(TYPESTORE.types[FLOATS](layout=layout, data=np.full(6, float(i))), FLOATS)


def make_bag(path: Path, unknown: bool = False) -> Path:
    """MESSAGES samples on /task_error (data = its index), a chunk every PER_CHUNK; with `unknown`
    a topic of a type nobody knows, whose definition in the bag does not parse. Its .mcap."""
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    connection = writer.add_connection("/task_error", FLOATS, typestore=TYPESTORE)
    mystery = None
    if unknown:
        mystery = writer.add_connection(
            "/mystery", "nope_msgs/msg/Missing", msgdef="int32 x\nbogus_type[ y", rihs01="RIHS01_" + "0" * 64
        )
    for i in range(MESSAGES):
        writer.write(connection, START_NS + i * PERIOD_NS, sample(i))
        if mystery is not None and i % 10 == 0:
            writer.write(mystery, START_NS + i * PERIOD_NS, b"\x00\x01\x00\x00\x05\x00\x00\x00")
        if i % PER_CHUNK == PER_CHUNK - 1:
            writer.storage.close_chunk()
    writer.close()
    return path / f"{path.name}.mcap"


def values(path: Path) -> list[float]:
    """The first value of every /task_error message of a bag, read with rosbags."""
    with AnyReader([path], default_typestore=TYPESTORE) as reader:
        return [reader.deserialize(d, c.msgtype).data[0] for c, _, d in reader.messages() if c.topic == "/task_error"]


def mcap_summary(path: Path) -> tuple[dict[str, str], int]:
    """topic: schema name, and the message count, read with the mcap package."""
    with path.open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        topics = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        return topics, sum(1 for _ in reader.iter_messages())


def chunks_of(mcap: Path) -> list:
    with mcap.open("rb") as stream:
        return make_reader(stream).get_summary().chunk_indexes


def indices(chunks: list) -> set[int]:
    """The samples the chunks hold."""
    return {
        i
        for c in chunks
        for i in range((c.message_start_time - START_NS) // PERIOD_NS, (c.message_end_time - START_NS) // PERIOD_NS + 1)
    }


def break_bag(path: Path, kind: str) -> set[int]:
    """Break the bag as `kind` says; the /task_error samples still readable in it."""
    mcap = path / f"{path.name}.mcap"
    data = mcap.read_bytes()
    chunks = chunks_of(mcap)
    if kind == "truncated":
        cut = len(data) * 2 // 3
        mcap.write_bytes(data[:cut])
        return indices([c for c in chunks if c.chunk_start_offset + c.chunk_length <= cut])
    if kind == "garbage appended":
        mcap.write_bytes(data + b"\xde\xad\xbe\xef" * 50)
    elif kind == "garbage inside":  # in the middle of the file: that chunk's later messages are lost
        middle = len(data) // 2
        mcap.write_bytes(data[:middle] + b"\xff" * 300 + data[middle + 300 :])
        hit = [
            c for c in chunks if c.chunk_start_offset < middle + 300 and middle < c.chunk_start_offset + c.chunk_length
        ]
        return indices([c for c in chunks if c not in hit])
    elif kind == "no metadata.yaml":
        (path / "metadata.yaml").unlink()
    return set(range(MESSAGES))


def assert_one_line_error(text: str, prefix: str) -> None:
    assert text.startswith(prefix) and text.count("\n") == 1, text
    assert "Traceback" not in text


# (c) A normally closed bag ---------------------------------------------------------------
def test_a_closed_bag_reads_back_with_the_mcap_package(tmp_path):
    mcap = make_bag(tmp_path / "bag")
    topics, count = mcap_summary(mcap)
    assert topics == {"/task_error": FLOATS}
    assert count == MESSAGES
    with mcap.open("rb") as stream:
        messages = list(make_reader(stream).iter_messages())
    assert [m.log_time for _, _, m in messages] == [START_NS + i * PERIOD_NS for i in range(MESSAGES)]
    assert all(m.data == sample(i) for i, (_, _, m) in enumerate(messages))
    assert values(tmp_path / "bag") == list(range(MESSAGES))


# (b) Hand-broken bags --------------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_plot_run_and_bag_play_refuse_a_broken_bag_in_one_line(tmp_path, capsys, kind):
    bag = tmp_path / "bag"
    make_bag(bag, unknown=kind == "unknown type")
    break_bag(bag, kind)
    assert plot_run.main([str(bag), "--output", str(tmp_path / "x.png")]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert_one_line_error(captured.err, "plot_run: error: cannot read the bag")
    assert "bag_repair" in captured.err
    assert not (tmp_path / "x.png").exists()
    with pytest.raises(BagReadError) as raised:
        list(bag_messages(bag))
    assert "\n" not in str(raised.value) and "bag_repair" in str(raised.value)


@pytest.mark.parametrize("kind", KINDS)
def test_bag_repair_recovers_what_a_broken_bag_still_holds(tmp_path, capsys, kind):
    bag, repaired = tmp_path / "bag", tmp_path / "repaired"
    make_bag(bag, unknown=kind == "unknown type")
    readable = break_bag(bag, kind)
    assert bag_repair.main([str(bag), str(repaired)]) == 0
    out = capsys.readouterr().out
    recovered = values(repaired)
    assert recovered == sorted(set(recovered)) and set(recovered) <= set(range(MESSAGES))  # in order, none made up
    assert readable <= set(recovered)
    if kind == "garbage inside":
        assert len(readable) < len(recovered) < MESSAGES  # and what came before the garbage in its chunk
    else:
        assert set(recovered) == readable
    assert out.startswith(f"recovered {len(recovered)} messages on 1 topics into {repaired}")
    if kind == "unknown type":
        assert "/mystery left out" in out
    topics, count = mcap_summary(repaired / "repaired.mcap")
    assert topics == {"/task_error": FLOATS} and count == len(recovered)
    with AnyReader([repaired], default_typestore=TYPESTORE) as reader:
        assert reader.connections[0].ext.offered_qos_profiles == []  # as recorded: none offered
    plot_run.read_bag(repaired)  # the repaired bag is a good bag


def test_bag_repair_recovers_an_sqlite3_bag_without_metadata(tmp_path, capsys):
    bag = tmp_path / "bag"
    writer = Writer(bag, version=9, storage_plugin=StoragePlugin.SQLITE3)
    writer.open()
    connection = writer.add_connection("/task_error", FLOATS, typestore=TYPESTORE)
    for i in range(MESSAGES):
        writer.write(connection, START_NS + i * PERIOD_NS, sample(i))
    writer.storage.conn.commit()  # what bag_record's flush does every second
    writer.storage.conn.close()  # and then it is killed: no metadata.yaml
    assert not (bag / "metadata.yaml").exists()
    assert bag_repair.main([str(bag), str(tmp_path / "repaired"), "--storage", "sqlite3"]) == 0
    assert capsys.readouterr().out.startswith(f"recovered {MESSAGES} messages on 1 topics")
    assert values(tmp_path / "repaired") == list(range(MESSAGES))


@pytest.mark.parametrize("kind", ["missing", "not a bag", "output exists", "empty directory"])
def test_bag_repair_refuses_what_it_cannot_repair_in_one_line(tmp_path, capsys, kind):
    bag, output = tmp_path / "bag", tmp_path / "out"
    if kind == "not a bag":
        bag.mkdir()
        (bag / "bag.mcap").write_bytes(b"not a bag\n" * 10)
    elif kind == "output exists":
        make_bag(bag)
        output.mkdir()
    elif kind == "empty directory":
        bag.mkdir()
    assert bag_repair.main([str(bag), str(output)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert_one_line_error(captured.err, "bag_repair: error: ")
    assert kind == "output exists" or not output.exists()


@pytest.mark.process
def test_the_command_lines_exit_2_in_one_line_on_a_broken_bag(tmp_path):
    bag = tmp_path / "bag"
    make_bag(bag)
    break_bag(bag, "truncated")
    commands = {
        "bag_play": [str(REPO / ".venv/bin/bag_play"), *ros_args(bag=str(bag))],
        "plot_run": [sys.executable, "-m", "graph_tools.plots.plot_run", str(bag)],
        "bag_repair": [sys.executable, "-m", "graph_tools.recording.bag_repair", str(tmp_path / "nothing"), "x"],
    }
    for name, command in commands.items():
        if not Path(command[0]).exists():
            command[:1] = [sys.executable, "-m", {"bag_play": "graph_tools.recording.bag_play"}[name]]
        result = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=60)
        assert result.returncode == 2, (name, result.stdout, result.stderr)
        assert "Traceback" not in result.stderr, result.stderr
        assert result.stderr.count("\n") == 1, (name, result.stderr)


# (a) kill -9 of a recording --------------------------------------------------------------
@pytest.mark.process
@pytest.mark.serial  # the states lost are judged against 1 s of a 100 Hz stream in wall time
def test_after_a_kill_9_bag_repair_recovers_all_but_the_last_second(tmp_path):
    bag, repaired = tmp_path / "bag", tmp_path / "repaired"
    rclpy.init()
    try:
        node = rclpy.create_node("samples_publisher")
        publisher = node.create_publisher(Float64MultiArray, "samples", 1000)
        with running({"bag_record": ros_args(output=str(bag), topics="[samples]")}, tmp_path) as processes:
            deadline = time.monotonic() + 20
            while publisher.get_subscription_count() == 0:
                assert time.monotonic() < deadline, "bag_record did not subscribe to samples"
                time.sleep(0.05)
            published, start = 0, time.monotonic()
            while time.monotonic() - start < 3.0:
                publisher.publish(Float64MultiArray(data=[float(published)] * 6))
                published += 1
                time.sleep(max(0.0, start + published * 0.01 - time.monotonic()))
            os.kill(processes["bag_record"].popen.pid, signal.SIGKILL)
            processes["bag_record"].popen.wait(timeout=10)
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    assert 280 <= published <= 301
    assert not (bag / "metadata.yaml").exists()  # what a kill -9 leaves: no metadata, no mcap footer
    with pytest.raises(BagReadError):
        list(bag_messages(bag))
    result = subprocess.run(
        [sys.executable, "-m", "graph_tools.recording.bag_repair", str(bag), str(repaired)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    with AnyReader([repaired], default_typestore=TYPESTORE) as reader:
        recovered = [reader.deserialize(d, c.msgtype).data[0] for c, _, d in reader.messages()]
    assert recovered == list(range(len(recovered)))
    lost = published - len(recovered)
    print(f"published {published}, recovered {len(recovered)}, lost {lost}")
    assert lost <= 110, result.stdout
    assert result.stdout.startswith(f"recovered {len(recovered)} messages on 1 topics")
    topics, count = mcap_summary(repaired / "repaired.mcap")
    assert topics == {"/samples": FLOATS} and count == len(recovered)
