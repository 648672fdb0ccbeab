"""bag_play's timing error: when its messages arrive against the bag's own schedule.

For each playback rate, a bag is written with rosbags' writer (mcap) holding two streams at
known bag times: `/replay_1khz`, sensor_msgs/JointState of the KR5 at 1 kHz, and
`/replay_100hz`, trajectory_msgs/MultiDOFJointTrajectory (a reference sample) at 100 Hz,
each message's header.stamp its bag time. The bag opens with a lead-in of LEAD wall seconds
(LEAD x rate bag seconds) that covers discovery: a new process's publishers can take
seconds to match this process's subscriber, and what is published before that is lost to
it. Then come MEASURED bag seconds, the window measured.

The real `bag_play` executable plays it (its own process; rate 1, 2; default tick_period
2 ms; log in results/bag_replay_timing/), and this process receives it with raw reliable
subscriptions (depth 1000) on an EventsExecutor spun from the main thread, taking the
arrival time (perf_counter_ns) and the stamp of each message. Per stream, in the window:

    error_i = (t_arrival_i - t_arrival_0) - (t_bag_i - t_bag_0) / rate

with 0 the window's first message received; median, p99 and max of |error|, and the
messages lost (in the window after its first message, never received).

Run alone: python -m benchmarks.bag_replay_timing
"""

from __future__ import annotations

import shutil
import signal
import struct
import time
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

import benchmarks  # noqa: F401 - isolates ROS before rclpy is initialized and the processes start
from benchmarks.report import collector_off, render
from graph_tools.processes import Process, ros_args, stop

RATES = (1.0, 2.0)  # playback rates
LEAD = 3.5  # wall seconds of lead-in before the measured window
MEASURED = 3.0  # bag seconds measured
BAG_START_NS = 1_000_000_000_000
STOP_WAIT = 3.0
DEPTH = 1000
LOG_DIRECTORY = Path("results/bag_replay_timing")
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
STAMP = struct.Struct("<iI")  # header.stamp right after the 4-byte CDR encapsulation header
KR5_JOINTS = [f"joint_a{i}" for i in range(1, 7)]
#: topic: (type, rclpy class, period [ns])
STREAMS = {
    "/replay_1khz": ("sensor_msgs/msg/JointState", JointState, 1_000_000),
    "/replay_100hz": ("trajectory_msgs/msg/MultiDOFJointTrajectory", MultiDOFJointTrajectory, 10_000_000),
}

COLUMNS = [
    ("stream", "stream"),
    ("rate", "rate"),
    ("expected", "expected"),
    ("received", "received"),
    ("lost", "lost"),
    ("median_ms", "|error| median ms"),
    ("p99_ms", "p99 ms"),
    ("max_ms", "max ms"),
    ("signed_median_ms", "error median ms"),
]


def template(type_name: str) -> bytes:
    """A message of the type, serialized by rosbags (the stamp is patched in per message)."""
    types = TYPESTORE.types
    header = types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="")
    if type_name == "sensor_msgs/msg/JointState":
        message = types[type_name](
            header=header,
            name=KR5_JOINTS,
            position=np.array([0.1, -0.5, 1.2, 0.0, 0.7, -0.3]),
            velocity=np.zeros(6),
            effort=np.zeros(6),
        )
    else:
        vector = types["geometry_msgs/msg/Vector3"]
        transform = types["geometry_msgs/msg/Transform"](
            translation=vector(x=0.4, y=0.1, z=0.6), rotation=types["geometry_msgs/msg/Quaternion"](x=0, y=0, z=0, w=1)
        )
        twist = types["geometry_msgs/msg/Twist"](linear=vector(x=0, y=0, z=0), angular=vector(x=0, y=0, z=0))
        point = types["trajectory_msgs/msg/MultiDOFJointTrajectoryPoint"](
            transforms=[transform],
            velocities=[twist],
            accelerations=[twist],
            time_from_start=types["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
        )
        message = types[type_name](header=header, joint_names=["tool0"], points=[point])
    return bytes(TYPESTORE.serialize_cdr(message, type_name))


def write_bag(path: Path, rate: float) -> int:
    """The lead-in and the measured window of every stream; the window's first bag time [ns]."""
    window_ns = BAG_START_NS + round(LEAD * rate * 1e9)
    end_ns = window_ns + round(MEASURED * 1e9)
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        streams = []
        for topic, (type_name, _, period) in STREAMS.items():
            connection = writer.add_connection(topic, type_name, typestore=TYPESTORE)
            streams.append((connection, template(type_name), period))
        events = sorted(
            (t, index) for index, (_, _, period) in enumerate(streams) for t in range(BAG_START_NS, end_ns, period)
        )
        for t, index in events:
            connection, data, _ = streams[index]
            writer.write(connection, t, data[:4] + STAMP.pack(t // 1_000_000_000, t % 1_000_000_000) + data[12:])
    return window_ns


def play(rate: float) -> tuple[dict[str, np.ndarray], int, dict[str, Any]]:
    """Play a fresh bag at `rate` with bag_play; per stream [(arrival ns, bag ns)], the window start."""
    LOG_DIRECTORY.mkdir(parents=True, exist_ok=True)
    bag = LOG_DIRECTORY / f"bag_rate_{rate:g}"
    shutil.rmtree(bag, ignore_errors=True)
    window_ns = write_bag(bag, rate)
    log_directory = LOG_DIRECTORY / f"rate_{rate:g}"
    log_directory.mkdir(exist_ok=True)
    capacity = {topic: int((LEAD * rate + MEASURED) * 1e9 / period) + 10 for topic, (_, _, period) in STREAMS.items()}
    arrivals = {topic: np.zeros((n, 2), dtype=np.int64) for topic, n in capacity.items()}
    counts = dict.fromkeys(STREAMS, 0)
    previous_handler = signal.signal(signal.SIGINT, signal.default_int_handler)
    context = rclpy.Context()
    rclpy.init(context=context, args=["--ros-args", "--log-level", "error"])
    executor = EventsExecutor(context=context)
    node = rclpy.create_node("bag_replay_listener", context=context)
    executor.add_node(node)

    def on_message(topic: str, data: bytes) -> None:
        arrived = time.perf_counter_ns()
        index = counts[topic]
        if index < capacity[topic]:
            sec, nanosec = STAMP.unpack_from(data, 4)
            arrivals[topic][index] = (arrived, sec * 1_000_000_000 + nanosec)
            counts[topic] = index + 1

    qos = QoSProfile(depth=DEPTH, reliability=ReliabilityPolicy.RELIABLE)
    for topic, (_, cls, _) in STREAMS.items():
        node.create_subscription(cls, topic, lambda data, t=topic: on_message(t, data), qos, raw=True)
    run: dict[str, Any] = {}
    process = None
    try:
        with collector_off():
            started = time.monotonic()
            process = Process("bag_play", ros_args(bag=str(bag), rate=rate), log_directory)
            deadline = started + LEAD + MEASURED / rate + 20.0
            while process.exited() is None:
                if time.monotonic() > deadline:
                    raise RuntimeError(f"bag_play did not finish the bag in time:\n{process.tail()}")
                executor.spin_once(timeout_sec=0.01)
            end = time.monotonic() + 0.2
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.01)
            run["wall_s"] = time.monotonic() - started
            run["exit_code"] = process.exited()
    finally:
        run["killed"] = stop([process], STOP_WAIT) if process is not None else []
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
        signal.signal(signal.SIGINT, previous_handler)
    shutil.rmtree(bag, ignore_errors=True)
    return {topic: arrivals[topic][: counts[topic]] for topic in STREAMS}, window_ns, run


def timing_row(topic: str, rate: float, received: np.ndarray, window_ns: int) -> dict[str, Any]:
    """The window's timing error and losses for one stream."""
    period = STREAMS[topic][2]
    expected_times = np.arange(window_ns, window_ns + round(MEASURED * 1e9), period)
    in_window = received[received[:, 1] >= window_ns]
    row: dict[str, Any] = {"stream": topic, "rate": rate, "expected": int(expected_times.size)}
    lead_expected = int((window_ns - BAG_START_NS) // period)
    row["lead_in_received"] = int(np.sum(received[:, 1] < window_ns))
    row["lead_in_expected"] = lead_expected
    if in_window.size == 0:
        return {**row, "received": 0, "lost": int(expected_times.size)}
    arrival, bag = in_window[:, 0], in_window[:, 1]
    distinct = np.unique(bag)
    row["received"] = int(distinct.size)
    row["lost"] = int(np.sum(expected_times >= bag[0]) - distinct.size)
    row["missed_before_first"] = int(np.sum(expected_times < bag[0]))
    row["out_of_order"] = int(np.sum(np.diff(bag) <= 0))
    error = (arrival - arrival[0]) - (bag - bag[0]) / rate
    magnitude = np.abs(error) / 1e6
    row.update(
        median_ms=float(np.median(magnitude)),
        p99_ms=float(np.percentile(magnitude, 99)),
        max_ms=float(magnitude.max()),
        signed_median_ms=float(np.median(error) / 1e6),
    )
    return row


def run(rates: tuple[float, ...] = RATES) -> dict[str, Any]:
    rows = []
    plays = {}
    for rate in rates:
        received, window_ns, play_run = play(rate)
        plays[f"{rate:g}"] = play_run
        rows += [timing_row(topic, rate, received[topic], window_ns) for topic in STREAMS]
    notes = [
        "|error| = |(t_arrival - t_arrival_0) - (t_bag - t_bag_0) / rate| over the window's messages, 0 = the "
        f"window's first received; {MEASURED:g} bag seconds measured after a {LEAD:g} s lead-in (discovery).",
        "the real bag_play executable (default tick_period 2 ms: a message goes out at the first tick at or after "
        "its time, so errors up to ~2 ms are the tick) in its own process; this process receives with raw "
        "reliable subscriptions (depth 1000) on an EventsExecutor; /replay_1khz is KR5 joint_states at 1 kHz and "
        "/replay_100hz a reference (MultiDOFJointTrajectory) at 100 Hz, both in one bag.",
        "lead-in received (discovery takes the first): "
        + ", ".join(f"{r['stream']} x{r['rate']:g}: {r['lead_in_received']} of {r['lead_in_expected']}" for r in rows),
        "bag_play wall time per rate (start to exit): "
        + ", ".join(f"rate {rate}: {p.get('wall_s', float('nan')):.1f} s" for rate, p in plays.items()),
    ]
    if any(r.get("missed_before_first") for r in rows):
        notes.append("discovery outlasted the lead-in: the window began before the first message arrived")
    if any(r.get("out_of_order") for r in rows):
        notes.append("some messages arrived out of bag order: " + str([r.get("out_of_order") for r in rows]))
    killed = [rate for rate, p in plays.items() if p["killed"]]
    if killed:
        notes.append(f"bag_play had to be killed at rate(s) {', '.join(killed)}")
    return {
        "name": "bag_replay_timing",
        "title": "bag_play timing: arrival times against the bag's schedule, KR5 joint_states 1 kHz + reference 100 Hz",
        "columns": COLUMNS,
        "rows": rows,
        "targets": [],
        "notes": notes,
        "plays": plays,
    }


def main() -> int:
    print(render(run()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
