"""bag_record's throughput: the highest rate of the KR5's joint_states it records without a drop.

The real `bag_record` executable runs in its own process (graph_tools.processes,
log in results/bag_record_throughput/), recording into an mcap bag one topic per rate,
`/throughput_<rate>`. This process publishes sensor_msgs/JointState of the KR5 (6 joints:
name, position, velocity, effort; about 300 bytes of CDR) on them, one rate after the
other, PHASE seconds each, paced by the wall clock (a burst every ~0.5 ms of what is due).
Each message is the serialized template with header.stamp = its index, published as bytes
(no serialization while publishing).

QoS, so that drops show up as messages missing from the bag and not as a slower
publisher: reliable, volatile, keep last DEPTH (1000), the default of bag_record's own
subscription (which follows the offered reliability). A reliable keep-last writer does not
block: when the recorder falls DEPTH messages behind, the oldest unacknowledged samples are
overwritten and never reach it (as with a sensor driver); the subscription's own queue of
1000 drops the same way when the recorder does not take them in time.

After the last rate the recorder's /diagnostics counts are awaited (all in, or unchanged
for two reports), then SIGINT closes the bag; the bag is read with rosbags and each topic's
distinct stamps are counted. Drops = sent - recorded.

Run alone: python -m benchmarks.bag_record_throughput
"""

from __future__ import annotations

import shutil
import signal
import struct
import time
from pathlib import Path
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.experimental import EventsExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import JointState

import benchmarks  # noqa: F401 - isolates ROS before rclpy is initialized and the processes start
from benchmarks.report import collector_off, render
from graph_tools.processes import Process, ros_args, stop

RATES = (100, 500, 1000, 2000, 5000, 10000, 20000, 30000, 40000, 50000)  # messages per second
PHASE = 1.5  # s per rate
GAP = 0.3  # s between rates
DEPTH = 1000
STARTUP_TIMEOUT = 20.0
DRAIN_TIMEOUT = 5.0
STOP_WAIT = 5.0
KR5_JOINTS = [f"joint_a{i}" for i in range(1, 7)]
LOG_DIRECTORY = Path("results/bag_record_throughput")
PUBLISHER_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
STAMP = struct.Struct("<iI")  # header.stamp right after the 4-byte CDR encapsulation header

COLUMNS = [
    ("rate", "rate msg/s"),
    ("achieved", "sent msg/s"),
    ("sent", "sent"),
    ("recorded", "in the bag"),
    ("drops", "drops"),
    ("drop_percent", "drops %"),
]


def joint_state_template() -> bytes:
    """A KR5 joint_states message (6 joints, position, velocity, effort), serialized."""
    message = JointState(
        name=KR5_JOINTS,
        position=[0.1, -0.5, 1.2, 0.0, 0.7, -0.3],
        velocity=[0.01, 0.02, -0.03, 0.0, 0.05, 0.06],
        effort=[1.5, 80.2, 30.1, 2.2, 3.3, 0.4],
    )
    message.header.frame_id = "base_link"
    return bytes(serialize_message(message))


def stamped(template: bytes, sec: int, nanosec: int) -> bytes:
    return template[:4] + STAMP.pack(sec, nanosec) + template[12:]


def stamp_of(data: bytes) -> tuple[int, int]:
    return STAMP.unpack_from(data, 4)


def topic_of(rate: int) -> str:
    return f"/throughput_{rate}"


def publish_paced(publisher: Any, messages: list[bytes], rate: float) -> float:
    """Publish `messages` at `rate` per wall second; the wall seconds it took."""
    start = time.perf_counter()
    sent = 0
    count = len(messages)
    while sent < count:
        due = min(count, int((time.perf_counter() - start) * rate) + 1)
        while sent < due:
            publisher.publish(messages[sent])
            sent += 1
        time.sleep(0.0005)
    return time.perf_counter() - start


def recorder_counts(array: DiagnosticArray) -> dict[str, int] | None:
    for status in array.status:
        if status.name.startswith("bag_record"):
            values = [kv for kv in status.values if kv.key.startswith("messages ")]
            return {kv.key.removeprefix("messages "): int(kv.value) for kv in values}
    return None


def count_bag(bag: Path) -> dict[str, int]:
    """Distinct stamps (messages) per topic in the bag."""
    stamps: dict[str, set[tuple[int, int]]] = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, _, data in reader.messages():
            stamps.setdefault(connection.topic, set()).add(stamp_of(bytes(data)))
    return {topic: len(values) for topic, values in stamps.items()}


def record(rates: tuple[int, ...], phase: float) -> tuple[dict[int, dict[str, Any]], dict[str, Any]]:
    LOG_DIRECTORY.mkdir(parents=True, exist_ok=True)
    bag = LOG_DIRECTORY / "bag"
    shutil.rmtree(bag, ignore_errors=True)
    previous_handler = signal.signal(signal.SIGINT, signal.default_int_handler)
    context = rclpy.Context()
    rclpy.init(context=context, args=["--ros-args", "--log-level", "error"])
    executor = EventsExecutor(context=context)
    node = rclpy.create_node("bag_throughput_publisher", context=context)
    executor.add_node(node)
    reports: list[dict[str, int]] = []

    def on_diagnostics(array: DiagnosticArray) -> None:
        counts = recorder_counts(array)
        if counts is not None:
            reports.append(counts)

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
    publishers = {rate: node.create_publisher(JointState, topic_of(rate), PUBLISHER_QOS) for rate in rates}
    template = joint_state_template()
    phases: dict[int, dict[str, Any]] = {}
    run: dict[str, Any] = {"message_bytes": len(template)}
    process = None
    try:
        started = time.monotonic()
        topics = "[" + ", ".join(topic_of(rate) for rate in rates) + "]"
        process = Process("bag_record", ros_args(output=str(bag), topics=topics), LOG_DIRECTORY)
        deadline = started + STARTUP_TIMEOUT
        while not all(p.get_subscription_count() > 0 for p in publishers.values()):
            if process.exited() is not None:
                raise RuntimeError(f"bag_record exited with {process.exited()}:\n{process.tail()}")
            if time.monotonic() > deadline:
                raise RuntimeError(f"bag_record did not subscribe to every topic in {STARTUP_TIMEOUT:g} s")
            executor.spin_once(timeout_sec=0.05)
        run["startup_s"] = time.monotonic() - started
        with collector_off():
            for rate in rates:
                count = round(rate * phase)
                messages = [stamped(template, index // 1_000_000_000, index % 1_000_000_000) for index in range(count)]
                wall = publish_paced(publishers[rate], messages, rate)
                phases[rate] = {"sent": count, "wall_s": wall}
                end = time.monotonic() + GAP
                while time.monotonic() < end:
                    executor.spin_once(timeout_sec=0.02)
        # the recorder's counts: every message in, or the same in two reports (1 Hz)
        deadline = time.monotonic() + DRAIN_TIMEOUT
        sent = {topic_of(rate): phases[rate]["sent"] for rate in rates}
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
            if reports and reports[-1] == sent:
                break
            if len(reports) >= 2 and reports[-1] == reports[-2] and reports[-1].keys() >= sent.keys():
                break
    finally:
        killed = stop([process], STOP_WAIT) if process is not None else []
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
        signal.signal(signal.SIGINT, previous_handler)
    run["killed"] = killed
    counts = count_bag(bag)
    for rate in rates:
        phases[rate]["recorded"] = counts.get(topic_of(rate), 0)
    run["diagnostics_counts"] = reports[-1] if reports else None
    run["bag_bytes"] = sum(f.stat().st_size for f in bag.iterdir())
    shutil.rmtree(bag, ignore_errors=True)
    return phases, run


def run(rates: tuple[int, ...] = RATES, phase: float = PHASE) -> dict[str, Any]:
    phases, process_run = record(rates, phase)
    rows = []
    for rate, result in phases.items():
        drops = result["sent"] - result["recorded"]
        rows.append(
            {
                "rate": rate,
                "achieved": result["sent"] / result["wall_s"],
                "sent": result["sent"],
                "recorded": result["recorded"],
                "drops": drops,
                "drop_percent": 100.0 * drops / result["sent"],
            }
        )
    clean = [row["rate"] for row in rows if row["drops"] == 0]
    highest = max((rate for rate in clean if all(r["drops"] == 0 for r in rows if r["rate"] <= rate)), default=0)
    notes = [
        f"highest rate with zero drops (and none below it): {highest} msg/s",
        f"sensor_msgs/JointState of the KR5, {process_run['message_bytes']} bytes of CDR, published as bytes "
        f"from this process, {phase:g} s per rate; the real bag_record executable (mcap, flush_period 1 s) in its "
        f"own process, one topic per rate; bag_record started and subscribed in {process_run['startup_s']:.1f} s.",
        f"QoS: reliable, volatile, keep last {DEPTH} on both sides (a reliable keep-last writer overwrites what "
        "the reader has not acknowledged: drops are messages missing from the bag, the publisher never blocks).",
        "sent msg/s is what this publisher achieved; the machine's 2 cores serve the publisher, the recorder and "
        "their DDS threads.",
    ]
    if process_run["killed"]:
        notes.append(f"bag_record did not exit within {STOP_WAIT:g} s of SIGINT and was killed")
    return {
        "name": "bag_record_throughput",
        "title": "bag_record throughput: KR5 joint_states into mcap, messages per second without drops",
        "columns": COLUMNS,
        "rows": rows,
        "targets": [],
        "notes": notes,
        "highest_zero_drop_rate": highest,
        "process_run": process_run,
    }


def main() -> int:
    print(render(run()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
