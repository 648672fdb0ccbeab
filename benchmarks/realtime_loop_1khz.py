"""Example 1's closed loop at 1 kHz through separate processes, against a bare rclpy floor.

Two loops in turn, the floor first, each with the machine to itself (logs in
results/realtime_loop_1khz/):
- the floor: a bare rclpy 1 kHz ping-pong between two processes (rclpy_pingpong.py, run by
  file path; nothing of this package): a "sim" wall timer publishing a KR5-sized JointState
  built from message objects, a "controller" answering each with a 6-value Float64MultiArray;
- ours: the three processes below.
Both are measured by the same monitor and analysis (below), and the report sets each figure
of ours beside the floor's with the ratio ours/floor (a table, and on each target line).

Ours starts, with graph_tools.processes.Process:
- robot_sim: mode realtime, dt 1 ms (the KR5, ideal velocity interface, limits enforced);
- kinematic_controller: EXAMPLES['example1_linear'].controller, command_period 1 ms (wall time);
- constant_pose_publisher: Example 1's parameters (the start pose offset by [-0.3, 0.2, -0.3]).
This process runs a monitor node (its own Context, an EventsExecutor spun with
spin_once(timeout_sec=...) from the main thread) subscribed to joint_states,
velocity_commands and reference, and, beside it, raw subscriptions to the first two on a node
no executor spins, drained after every spin_once, for the rmw message info (DDS source and
reception timestamps, one system clock for all processes, and publication sequence numbers;
this rclpy's EventsExecutor fails on callbacks that take the message info). Once commands
flow it freezes the start-up objects out of the collector (gc.freeze(), as run_node does),
spins SETTLE seconds and records DURATION seconds into preallocated arrays: per message the
monitor's receive time (perf_counter_ns in the callback), the data and the DDS info.
Everything else is computed after the run (for the floor, the controller's u is -q):

- joint_states period from the sim's own header stamps: median, p99, max; missed cycles are
  gaps > 1.5 dt between consecutive stamps, but for gaps across which the publication
  sequence number jumps by more than one (states the monitor lost, not a late tick). As a
  cross-check, a late tick integrates once across the gap (q_next == q_prev + qdot_next dt,
  bit for bit).
- latency, monitor view (the target's): receive time of each command minus receive time of
  the joint_states received last before it.
- which state a command answers, exactly: the monitor recomputes the controller's u for every
  state received (the same law, the reference sample received, limit_velocity) and matches
  the commands' data bit for bit. The match is unique as long as q changes, which it does for
  the whole minute: the damped pseudoinverse makes the last of the orientation error decay
  slowly, so the robot still creeps (|u| ~ 5e-4 rad/s at 20 s). A u that repeats within
  MATCH_WINDOW would be counted ambiguous and left out. For the matched commands: the
  monitor's receive times, the DDS view (the controller publishing the command, and the command
  reaching the monitor's reader, minus the state's source timestamp) and the sim's view: the
  first later joint_states whose velocity is the command's (the ideal velocity interface
  reports the command it integrated), i.e. how many ticks after the state the sim used it.
  (The monitor view's "state received last" is not always the one answered: the controller
  answers every queued state, so after a stall it publishes answers to old states.)
- CPU per sim cycle of each process: its CPU time (utime + stime, /proc) while recording over
  the joint_states recorded.

Run alone: python -m benchmarks.realtime_loop_1khz [--duration 60]
"""

from __future__ import annotations

import argparse
import gc
import os
import re
import resource
import signal
import struct
import subprocess
import sys
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import MultiDOFJointTrajectory

import benchmarks  # noqa: F401 - isolates ROS before rclpy is initialized and the processes start
from benchmarks.report import render, statistics_ms, target
from control_core.control.outputs import limit_velocity
from control_core.model.robot_model import Kinematics, RobotModel
from graph_tools.examples import EXAMPLES, controller_for
from graph_tools.processes import Process, ros_args, stop
from ros_adapters.messages import reference_samples

EXAMPLE = EXAMPLES["example1_linear"]
DT = 0.001
DURATION = 60.0
STARTUP_TIMEOUT = 30.0
STARTUP_COMMANDS = 20  # messages each subscription receives before recording starts
SETTLE = 1.0  # s spun after gc.freeze() before recording
SPIN_TIMEOUT = 0.01
STOP_WAIT = 3.0
MONITOR_DEPTH = 1000  # the monitor's queue: it must not drop what it measures
MATCH_WINDOW = 0.2  # s: a command answers a state received at most this long before it
APPLY_WINDOW = 50  # ticks searched after a state for the step that used its command
TARGET_ON_TIME_PERCENT = 99.9  # of the sim's ticks, i.e. at most 1 missed cycle in 1000
TARGET_P99_MS = 1.0
TARGET_CPU_US = 150.0  # CPU per cycle of robot_sim and of the controller
JOINTS = 6  # the KR5's, and the floor's messages have its size
LOG_DIRECTORY = Path("results/realtime_loop_1khz")
FLOOR_SCRIPT = Path(__file__).with_name("rclpy_pingpong.py")
MONITOR = "monitor (this process)"  # cpu_seconds' name for this process
#: The processes of ours and of the floor by their part in the loop, for the comparison.
ROLES = {
    "robot_sim": "sim",
    "floor_sim": "sim",
    "kinematic_controller": "controller",
    "floor_controller": "controller",
    EXAMPLE.publisher: EXAMPLE.publisher,
    MONITOR: "monitor",
}


def processes(thread_priority: int = 0, pinned: bool = False) -> dict[str, list[str]]:
    """Our three processes' command lines; robot_sim and the controller with the real-time options
    `thread_priority` (SCHED_FIFO when > 0) and, if pinned, `cpu_affinity` (the sim on CPU 0, the
    controller on CPU 1)."""
    options = [{"thread_priority": thread_priority} for _ in range(2)]
    if pinned:
        for cpu, option in enumerate(options):
            option["cpu_affinity"] = f"[{cpu}]"
    return {
        "robot_sim": ros_args(mode="realtime", **{**EXAMPLE.sim, "dt": DT}, **options[0]),
        "kinematic_controller": ros_args(**EXAMPLE.controller, command_period=DT, **options[1]),
        EXAMPLE.publisher: ros_args(**EXAMPLE.publisher_parameters),
    }


PERIOD_COLUMNS = [
    ("label", "what"),
    ("count", "count"),
    ("median_ms", "median ms"),
    ("p99_ms", "p99 ms"),
    ("max_ms", "max ms"),
    ("missed", "missed (> 1.5 dt)"),
]
COMPARISON_COLUMNS = [("label", "figure"), ("ours", "ours"), ("floor", "floor"), ("ratio", "ours/floor")]


class ScriptProcess(Process):
    """rclpy_pingpong.py in one role, run by file path (it imports nothing of `benchmarks`,
    whose import would reserve another ROS domain: it inherits this one's ROS_DOMAIN_ID and
    LOCALHOST discovery); its output in log_dir/floor_<role>.log, stopped by stop() like Process."""

    def __init__(self, role: str, log_dir: Path) -> None:
        self.name = f"floor_{role}"
        self.log_path = log_dir / f"{self.name}.log"
        self._log = open(self.log_path, "wb")  # noqa: SIM115 - closed in stop()
        command = [sys.executable, str(FLOOR_SCRIPT), role, "--dt", repr(DT)]
        self.popen = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=self._log, stderr=subprocess.STDOUT)


class LoopMonitor(Node):
    """The EventsExecutor's node: the receive time and data of every joint_states and
    velocity_commands, into preallocated arrays (no garbage while recording)."""

    def __init__(self, capacity: int, joints: int, **kwargs: Any) -> None:
        super().__init__("realtime_loop_monitor", **kwargs)
        self.reference: MultiDOFJointTrajectory | None = None
        self.references_differ = 0
        self.overflow = 0
        self.states = 0
        self.commands = 0
        self.state_stamp = np.zeros(capacity, dtype=np.int64)
        self.state_received = np.zeros(capacity, dtype=np.int64)
        self.state_position = np.zeros((capacity, joints))
        self.state_velocity = np.zeros((capacity, joints))
        self.command_received = np.zeros(capacity, dtype=np.int64)
        self.command_data = np.zeros((capacity, joints))
        depth = QoSProfile(depth=MONITOR_DEPTH)
        self.create_subscription(JointState, "joint_states", self.on_state, depth)
        self.create_subscription(Float64MultiArray, "velocity_commands", self.on_command, depth)
        self.create_subscription(MultiDOFJointTrajectory, "reference", self.on_reference, 10)

    def on_state(self, message: JointState) -> None:
        received = time.perf_counter_ns()
        index = self.states
        if index >= self.state_stamp.size:
            self.overflow += 1
            return
        stamp = message.header.stamp
        self.state_stamp[index] = stamp.sec * 1_000_000_000 + stamp.nanosec
        self.state_received[index] = received
        self.state_position[index] = message.position
        self.state_velocity[index] = message.velocity
        self.states = index + 1

    def on_command(self, message: Float64MultiArray) -> None:
        received = time.perf_counter_ns()
        index = self.commands
        if index >= self.command_received.size:
            self.overflow += 1
            return
        self.command_received[index] = received
        self.command_data[index] = message.data
        self.commands = index + 1

    def on_reference(self, message: MultiDOFJointTrajectory) -> None:
        if self.reference is None:
            self.reference = message
        elif message.points[0].transforms != self.reference.points[0].transforms:
            self.references_differ += 1


class DdsInfo:
    """The rmw message info (DDS source and reception timestamps, publication sequence
    numbers) of the same two topics.

    This rclpy's EventsExecutor fails on callbacks that take the message info (SystemError:
    null argument to internal routine), so these are raw subscriptions of a node no executor
    spins, drained with take_message after every spin_once: no deserialization, only the
    stamp (JointState) and the data (Float64MultiArray, the last 8 n bytes of the CDR) read
    from the bytes.
    """

    def __init__(self, capacity: int, joints: int, context: rclpy.Context) -> None:
        self.node = Node("realtime_loop_dds_info", context=context)
        self.joints = joints
        depth = QoSProfile(depth=MONITOR_DEPTH)
        self.state_subscription = self.node.create_subscription(
            JointState, "joint_states", lambda _: None, depth, raw=True
        )
        self.command_subscription = self.node.create_subscription(
            Float64MultiArray, "velocity_commands", lambda _: None, depth, raw=True
        )
        self.overflow = 0
        self.states = 0
        self.commands = 0
        self.state_stamp = np.zeros(capacity, dtype=np.int64)
        self.state_source = np.zeros(capacity, dtype=np.int64)
        self.state_reception = np.zeros(capacity, dtype=np.int64)
        self.state_sequence = np.zeros(capacity, dtype=np.int64)
        self.command_source = np.zeros(capacity, dtype=np.int64)
        self.command_reception = np.zeros(capacity, dtype=np.int64)
        self.command_sequence = np.zeros(capacity, dtype=np.int64)
        self.command_data = np.zeros((capacity, joints))

    def drain(self) -> None:
        subscription = self.state_subscription
        while True:
            with subscription.handle:
                taken = subscription.handle.take_message(subscription.msg_type, True)
            if taken is None:
                break
            index = self.states
            if index >= self.state_stamp.size:
                self.overflow += 1
                continue
            data, info = taken
            seconds, nanoseconds = struct.unpack_from("<iI", data, 4)  # after the CDR encapsulation header
            self.state_stamp[index] = seconds * 1_000_000_000 + nanoseconds
            self.state_source[index] = info["source_timestamp"]
            self.state_reception[index] = info["received_timestamp"]
            self.state_sequence[index] = info["publication_sequence_number"] or 0
            self.states = index + 1
        subscription = self.command_subscription
        size = 8 * self.joints
        while True:
            with subscription.handle:
                taken = subscription.handle.take_message(subscription.msg_type, True)
            if taken is None:
                break
            index = self.commands
            if index >= self.command_source.size:
                self.overflow += 1
                continue
            data, info = taken
            self.command_data[index] = np.frombuffer(data, dtype="<f8", count=self.joints, offset=len(data) - size)
            self.command_source[index] = info["source_timestamp"]
            self.command_reception[index] = info["received_timestamp"]
            self.command_sequence[index] = info["publication_sequence_number"] or 0
            self.commands = index + 1


def _statistics(label: str, values_ns: np.ndarray, missed: int | str = "") -> dict[str, Any]:
    return {"label": label, **statistics_ms(values_ns), "missed": missed}


def _check_processes(processes: list[Process]) -> None:
    for process in processes:
        if process.exited() is not None:
            raise RuntimeError(
                f"{process.name} exited with code {process.exited()} (see {process.log_path}):\n{process.tail()}"
            )


def record(
    duration: float, starters: list[Callable[[], Process]], wait_for_reference: bool
) -> tuple[LoopMonitor, DdsInfo, dict[str, Any]]:
    """Start the processes (each starter starts one), record `duration` seconds, stop them;
    what was recorded. The loop is closed once states and commands flow (and a reference, if
    `wait_for_reference`)."""
    LOG_DIRECTORY.mkdir(parents=True, exist_ok=True)
    # The processes take SIGINT's disposition from this one; it is "ignored" when this runs
    # in the background of a non-interactive shell, and stop() then could not end them.
    previous_handler = signal.signal(signal.SIGINT, signal.default_int_handler)
    context = rclpy.Context()
    rclpy.init(context=context, args=["--ros-args", "--log-level", "error"])
    executor = EventsExecutor(context=context)
    capacity = int((STARTUP_TIMEOUT + duration + 10.0) / DT * 1.1)
    monitor = LoopMonitor(capacity, JOINTS, context=context)
    dds = DdsInfo(capacity, JOINTS, context)
    executor.add_node(monitor)
    processes: list[Process] = []
    run: dict[str, Any] = {}
    try:
        started = time.monotonic()
        for start in starters:
            processes.append(start())
        deadline = started + STARTUP_TIMEOUT
        # Every subscription hears its publisher: discovery matches each pair on its own, and
        # one pair can take seconds longer than the others.
        while min(monitor.states, monitor.commands, dds.states, dds.commands) < STARTUP_COMMANDS or (
            wait_for_reference and monitor.reference is None
        ):
            if time.monotonic() > deadline:
                raise RuntimeError(
                    f"the loop did not close within {STARTUP_TIMEOUT:g} s: {monitor.states} joint_states and "
                    f"{monitor.commands} commands received ({dds.states} and {dds.commands} raw), reference "
                    f"{'received' if monitor.reference else 'missing'}"
                )
            _check_processes(processes)
            executor.spin_once(timeout_sec=SPIN_TIMEOUT)
            dds.drain()
        run["startup_s"] = time.monotonic() - started
        gc.collect()
        gc.freeze()
        settle = time.monotonic() + SETTLE
        while time.monotonic() < settle:  # the backlog of the collection above is worked off
            executor.spin_once(timeout_sec=SPIN_TIMEOUT)
            dds.drain()
        run["clock_offset_ns"] = clock_offset()
        run["window_start"] = (monitor.states, monitor.commands)
        run["window_start_time_ns"] = time.time_ns()
        cpu_before = cpu_seconds(processes)
        start = time.perf_counter()
        end = start + duration
        next_check = start + 0.5
        while (now := time.perf_counter()) < end:
            executor.spin_once(timeout_sec=SPIN_TIMEOUT)
            dds.drain()
            if now > next_check:
                _check_processes(processes)
                next_check = now + 0.5
        run["window_end"] = (monitor.states, monitor.commands)
        run["window_end_time_ns"] = time.time_ns()
        run["recorded_s"] = time.perf_counter() - start
        run["load_average"] = os.getloadavg()[0]
        cpu_after = cpu_seconds(processes)
        run["cpu_seconds"] = {name: cpu_after[name] - cpu_before[name] for name in cpu_after}
        run["cpu_percent"] = {name: 100.0 * seconds / run["recorded_s"] for name, seconds in run["cpu_seconds"].items()}
        gc.unfreeze()
    finally:
        run["killed"] = stop(processes, STOP_WAIT)
        for _ in range(5):  # what DDS still holds of the window's last messages
            executor.spin_once(timeout_sec=SPIN_TIMEOUT)
            dds.drain()
        executor.shutdown()
        dds.node.destroy_node()
        monitor.destroy_node()
        rclpy.shutdown(context=context)
        signal.signal(signal.SIGINT, previous_handler)
    run["return_codes"] = {process.name: process.popen.returncode for process in processes}
    return monitor, dds, run


def count_watchdog_trips(run: dict[str, Any]) -> None:
    """robot_sim's watchdog trips in its log, all and while recording, into `run`."""
    sim_log = (LOG_DIRECTORY / "robot_sim.log").read_text(errors="replace")
    trips = [float(t) * 1e9 for t in re.findall(r"\[(\d+\.\d+)\] \[robot_sim\]: [^\n]*watchdog stops", sim_log)]
    run["watchdog_trips"] = len(trips)
    run["watchdog_trips_recording"] = sum(
        run.get("window_start_time_ns", 0) <= t <= run.get("window_end_time_ns", 0) for t in trips
    )


def cpu_seconds(processes: list[Process]) -> dict[str, float]:
    """CPU time [s] (user + system) so far of each process and of this one (the monitor)."""
    ticks = os.sysconf("SC_CLK_TCK")
    used = {}
    for process in processes:
        fields = Path(f"/proc/{process.popen.pid}/stat").read_text().rsplit(")", 1)[1].split()
        used[process.name] = (int(fields[11]) + int(fields[12])) / ticks  # utime, stime
    own = resource.getrusage(resource.RUSAGE_SELF)
    used["monitor (this process)"] = own.ru_utime + own.ru_stime
    return used


def clock_offset(samples: int = 101) -> int:
    """time.time_ns() - time.perf_counter_ns() [ns] (the DDS timestamps are system time)."""
    offsets = []
    for _ in range(samples):
        before = time.perf_counter_ns()
        now = time.time_ns()
        after = time.perf_counter_ns()
        offsets.append(now - (before + after) // 2)
    return int(np.median(offsets))


def expected_commands(monitor: LoopMonitor, first: int, last: int, robot: RobotModel) -> np.ndarray:
    """The controller's u for the states first..last-1: the same law, reference and velocity limit."""
    law = controller_for(EXAMPLE, robot, robot.initial_positions).law
    reference = reference_samples(monitor.reference)[0][1]
    kinematics = Kinematics(robot)
    expected = np.empty((last - first, robot.nq))
    for row, index in enumerate(range(first, last)):
        q = monitor.state_position[index]
        if row and np.array_equal(q, monitor.state_position[index - 1]):
            expected[row] = expected[row - 1]
            continue
        kinematics.update(q.copy())
        u, _ = limit_velocity(law.compute(kinematics, reference).command, robot.velocity_limit)
        expected[row] = u
    return expected


def command_offset(monitor: LoopMonitor, dds: DdsInfo, check: int = 200) -> int | None:
    """o with monitor command i == DDS command i + o (both streams in order, from their
    subscriptions' matching on), found on the data; None if there is none."""
    count = min(check, monitor.commands)
    for offset in range(-min(1000, monitor.commands - count), min(1000, dds.commands - count) + 1):
        first = max(0, -offset)
        if first + count > monitor.commands or first + offset + count > dds.commands:
            continue
        if np.array_equal(
            monitor.command_data[first : first + count], dds.command_data[first + offset : first + offset + count]
        ):
            return offset
    return None


def analyse(
    monitor: LoopMonitor, dds: DdsInfo, run: dict[str, Any], answers: Callable[[LoopMonitor, int, int], np.ndarray]
) -> dict[str, Any]:
    """The figures of one recorded run; `answers(monitor, first, last)` is the command the
    controller sends for each state first..last-1 (the exact match of commands to states)."""
    (s0, c0), (s1, c1) = run["window_start"], run["window_end"]
    dt_ns = round(DT * 1e9)
    stamps = monitor.state_stamp[s0:s1]
    received = monitor.state_received[s0:s1]
    position, velocity = monitor.state_position[s0:s1], monitor.state_velocity[s0:s1]
    states = stamps.size
    periods = np.diff(stamps)

    # The DDS record of each state, by its stamp.
    dds_index_of = {int(stamp): index for index, stamp in enumerate(dds.state_stamp[: dds.states])}
    dds_index = np.array([dds_index_of.get(int(stamp), -1) for stamp in stamps])
    joined = dds_index >= 0
    sequence = np.where(joined, dds.state_sequence[np.maximum(dds_index, 0)], -1)
    gaps = np.flatnonzero(periods > 1.5 * dt_ns)
    # A late tick: consecutive publication sequence numbers across the gap. A larger step
    # means states this monitor did not get (not a sim miss); unknown counts as missed.
    sequence_step = [
        int(sequence[i + 1] - sequence[i]) if joined[i] and joined[i + 1] and sequence[i] > 0 else 0 for i in gaps
    ]
    lost_gaps = sum(step > 1 for step in sequence_step)
    missed = len(gaps) - lost_gaps
    known = sequence[sequence > 0]
    dds_lost = int(known[-1] - known[0] + 1 - known.size) if known.size else -1
    # Cross-check on the ideal integrator: across a late tick q moves by one step, q_prev + qdot_next dt.
    one_step = sum(np.array_equal(position[i] + velocity[i + 1] * DT, position[i + 1]) for i in gaps)
    span_ticks = round((stamps[-1] - stamps[0]) / dt_ns) + 1 if states else 0
    reception = np.where(joined, dds.state_reception[np.maximum(dds_index, 0)], 0)[joined]
    source = np.where(joined, dds.state_source[np.maximum(dds_index, 0)], 0)

    # Monitor view: the command's receive time minus that of the state received last before it.
    command_received = monitor.command_received[c0:c1]
    commands = command_received.size
    preceding = np.searchsorted(received, command_received, side="right") - 1
    valid = preceding >= 0
    monitor_latency = command_received[valid] - received[preceding[valid]]

    # Exact correlation: the state whose u each command is, bit for bit.
    expected = answers(monitor, s0, s1)
    by_value: dict[bytes, list[int]] = {}
    for index in range(states):
        by_value.setdefault(expected[index].tobytes(), []).append(index)
    times_of = {key: received[indices] for key, indices in by_value.items()}  # increasing, as received
    window_ns = int(MATCH_WINDOW * 1e9)
    matched = np.full(commands, -1)
    unmatched = ambiguous = 0
    for index in range(commands):
        key = monitor.command_data[c0 + index].tobytes()
        candidates = by_value.get(key)
        if not candidates:
            unmatched += 1
            continue
        when = command_received[index]
        times = times_of[key]
        first, last = np.searchsorted(times, [when - window_ns, when + window_ns], side="left")
        if last - first == 1:
            matched[index] = candidates[first]
        else:
            ambiguous += 1
    exact = np.flatnonzero(matched >= 0)
    answered = matched[exact]
    agreement = float(np.mean(preceding[exact] == answered)) if exact.size else float("nan")
    exact_monitor = command_received[exact] - received[answered]
    answered_late = int(np.sum(preceding[exact] > answered))  # a newer state had arrived already

    # The DDS view of the matched commands.
    offset = command_offset(monitor, dds)
    dds_rows: list[dict[str, Any]] = []
    command_lag = np.zeros(0)
    offset_agreement = float("nan")
    if offset is not None:
        dds_command = c0 + exact + offset
        usable = (dds_command >= 0) & (dds_command < dds.commands) & joined[answered]
        dds_command, answered_usable = dds_command[usable], answered[usable]
        offset_agreement = float(
            np.mean(np.all(dds.command_data[dds_command] == monitor.command_data[c0 + exact[usable]], axis=1))
        )
        state_source = source[answered_usable]
        all_commands = c0 + np.arange(commands) + offset
        all_commands = all_commands[(all_commands >= 0) & (all_commands < dds.commands)]
        callback_time = monitor.command_received[all_commands - offset] + run["clock_offset_ns"]
        command_lag = callback_time - dds.command_reception[all_commands]
        dds_rows = [
            _statistics(
                "  DDS: sim publishes state -> controller publishes command",
                dds.command_source[dds_command] - state_source,
            ),
            _statistics(
                "  DDS: sim publishes state -> command reaches the monitor's reader",
                dds.command_reception[dds_command] - state_source,
            ),
        ]

    # Sim view: the first later state whose velocity (the command the sim integrated) is this command.
    applied_ticks = []
    never_applied = 0
    for command_index, state_index in zip(exact, answered, strict=True):
        data = monitor.command_data[c0 + command_index]
        for later in range(state_index + 1, min(state_index + 1 + APPLY_WINDOW, states)):
            if np.array_equal(velocity[later], data):
                applied_ticks.append(round((stamps[later] - stamps[state_index]) / dt_ns))
                break
        else:
            never_applied += 1
    applied_ticks = np.array(applied_ticks, dtype=int)

    callback_periods = np.diff(received)
    reception_periods = np.diff(reception)
    period_rows = [
        _statistics(f"joint_states period, sim stamps (dt = {DT * 1e3:g} ms)", periods, missed),
        _statistics(
            "  at the monitor's DDS reader (reception timestamps)",
            reception_periods,
            int(np.sum(reception_periods > 1.5 * dt_ns)),
        ),
        _statistics(
            "  at the monitor's callback (EventsExecutor)",
            callback_periods,
            int(np.sum(callback_periods > 1.5 * dt_ns)),
        ),
        _statistics("  DDS transport: sim publishes state -> monitor's reader", (reception - source[joined])),
        _statistics(
            "  monitor's own lag: DDS reception -> state callback",
            received[joined] + run["clock_offset_ns"] - reception,
        ),
        _statistics("  monitor's own lag: DDS reception -> command callback", command_lag),
    ]
    latency_rows = [
        _statistics("latency state -> command, monitor view (all commands)", monitor_latency),
        _statistics("  same, exactly matched: command -> the state it answers", exact_monitor),
        *dds_rows,
    ]
    if applied_ticks.size:
        latency_rows.append(
            _statistics("  sim view: state -> the sim step that used the command", applied_ticks * dt_ns)
        )
    histogram = dict(zip(*np.unique(applied_ticks, return_counts=True), strict=True)) if applied_ticks.size else {}
    return {
        "states": states,
        "commands": commands,
        "stamps_in_order": bool(np.all(periods > 0)),
        "span_ticks": span_ticks,
        "gaps": len(gaps),
        "missed": missed,
        "gaps_lost_by_monitor": lost_gaps,
        "gaps_one_integrator_step": int(one_step),
        "states_joined_to_dds": int(joined.sum()),
        "dds_states_lost": dds_lost,
        "worst_gaps_ms": sorted((periods[gaps] / 1e6).tolist(), reverse=True)[:8],
        "exact_matches": int(exact.size),
        "unmatched": unmatched,
        "ambiguous": ambiguous,
        "heuristic_agreement": agreement,
        "answered_after_newer_state": answered_late,
        "command_offset": offset,
        "command_offset_agreement": offset_agreement,
        "applied_next_tick_percent": 100.0 * float(np.mean(applied_ticks == 1)) if applied_ticks.size else None,
        "applied_ticks_histogram": {int(k): int(v) for k, v in histogram.items()},
        "never_applied": never_applied,
        "cpu_us_per_cycle": {name: 1e6 * seconds / states for name, seconds in run["cpu_seconds"].items()},
        "period_rows": period_rows,
        "latency_rows": latency_rows,
        "monitor_latency_p99_ms": latency_rows[0].get("p99_ms", float("inf")),
        "exact_latency_p99_ms": latency_rows[1].get("p99_ms", float("inf")),
    }


def floor_answers(monitor: LoopMonitor, first: int, last: int) -> np.ndarray:
    """The floor controller's u = -q for the states first..last-1."""
    return -monitor.state_position[first:last]


def measure(
    duration: float,
    starters: list[Callable[[], Process]],
    wait_for_reference: bool,
    answers: Callable[[LoopMonitor, int, int], np.ndarray],
) -> tuple[dict[str, Any], dict[str, Any]]:
    """One loop recorded and analysed: (analyse's figures, record's run)."""
    monitor, dds, process_run = record(duration, starters, wait_for_reference)
    process_run["overflow"] = {
        "monitor": monitor.overflow,
        "dds": dds.overflow,
        "differing_references": monitor.references_differ,
    }
    return analyse(monitor, dds, process_run, answers), process_run


def loop_notes(result: dict[str, Any], process_run: dict[str, Any]) -> list[str]:
    """What the table does not show of one loop's run: counts, the exact match, the sim view, CPU."""
    worst = ", ".join(f"{gap:.2f}" for gap in result["worst_gaps_ms"]) or "none"
    notes = [
        f"{result['states']} joint_states over {result['span_ticks']} ticks of the sim's stamps "
        f"({result['span_ticks'] - result['states']} ticks without a state); recorded "
        f"{process_run['recorded_s']:.1f} s after a {process_run['startup_s']:.1f} s start-up; "
        f"{result['commands']} velocity_commands; stamps strictly increasing: {result['stamps_in_order']}.",
        f"missed cycles: {result['missed']} (gaps > 1.5 dt: {result['gaps']}, of which "
        f"{result['gaps_lost_by_monitor']} only states the monitor did not get; "
        f"{result['gaps_one_integrator_step']} are one integrator step); worst gaps [ms]: {worst}; "
        f"{result['states_joined_to_dds']} states joined to their DDS info, "
        f"{result['dds_states_lost']} publication sequence numbers missing.",
        f"exact match of commands to states: {result['exact_matches']} unique, {result['ambiguous']} ambiguous "
        f"(u repeats within the match window), {result['unmatched']} unmatched; the monitor view's preceding "
        f"state is the answered one for {100 * result['heuristic_agreement']:.1f} % of the unique matches "
        f"({result['answered_after_newer_state']} answered a state older than the newest received).",
    ]
    if result["command_offset"] is None:
        notes.append("the commands' DDS info could not be joined to the monitor's commands: no DDS rows")
    elif result["command_offset_agreement"] < 1.0:
        notes.append(f"DDS join of commands: {100 * result['command_offset_agreement']:.2f} % agree on the data")
    if result["applied_next_tick_percent"] is not None:
        notes.append(
            f"sim view: {result['applied_next_tick_percent']:.2f} % of the matched commands were used at the tick "
            f"after their state (ticks after the state: count {result['applied_ticks_histogram']}); "
            f"{result['never_applied']} never used (a newer command came before the next tick)."
        )
    cpu = ", ".join(
        f"{name} {percent:.0f} % = {result['cpu_us_per_cycle'][name]:.0f} us/cycle"
        for name, percent in process_run["cpu_percent"].items()
    )
    notes.append(
        f"CPU while recording (% of one core, and per sim cycle): {cpu}; load average at the end of the "
        f"recording {process_run['load_average']:.2f}."
    )
    if process_run["killed"]:
        notes.append(f"killed after SIGINT (did not exit within {STOP_WAIT:g} s): {', '.join(process_run['killed'])}")
    if any(process_run["overflow"].values()):
        notes.append(f"overflow or differing references: {process_run['overflow']}")
    return notes


def figures(result: dict[str, Any]) -> dict[str, float]:
    """The figures of one loop that are compared with the floor, by name (unit in the name)."""
    period = result["period_rows"][0]
    named = {
        "missed cycles (gaps > 1.5 dt)": float(result["missed"]),
        "cycles on time [%]": 100.0 * (1.0 - result["missed"] / max(result["span_ticks"], 1)),
        **{
            f"joint_states period, sim stamps: {key[:-3]} [ms]": period[key]
            for key in ("median_ms", "p99_ms", "max_ms")
        },
    }
    for row in result["latency_rows"]:
        for key in ("median_ms", "p99_ms"):
            if key in row:
                named[f"{row['label'].strip()}: {key[:-3]} [ms]"] = row[key]
    for name, us in result["cpu_us_per_cycle"].items():
        named[f"CPU per sim cycle, {ROLES[name]} [us]"] = us
    return named


def ratio(ours: float, floor: float | None) -> float | None:
    """ours / floor; None where there is no floor figure or it is 0."""
    return ours / floor if floor else None


def comparison(ours: dict[str, float], floor: dict[str, float]) -> list[dict[str, Any]]:
    """A row per figure of ours: ours, the floor's (None if it has none) and ours / floor."""
    return [
        {"label": name, "ours": value, "floor": floor.get(name), "ratio": ratio(value, floor.get(name))}
        for name, value in ours.items()
    ]


def _labelled(rows: list[dict[str, Any]], which: str) -> list[dict[str, Any]]:
    """The rows with `which: ` before each top-level label (indented ones stay under theirs)."""
    return [row if row["label"].startswith(" ") else {**row, "label": f"{which}: {row['label']}"} for row in rows]


def run(duration: float = DURATION, thread_priority: int = 0, pinned: bool = False) -> dict[str, Any]:
    """The floor, then ours (with the real-time options given), each with the machine to itself;
    ours beside the floor."""
    floor, floor_run = measure(
        duration, [partial(ScriptProcess, role, LOG_DIRECTORY) for role in ("sim", "controller")], False, floor_answers
    )
    robot = RobotModel.shipped(EXAMPLE.sim["robot"])
    ours, process_run = measure(
        duration,
        [
            partial(Process, name, arguments, LOG_DIRECTORY)
            for name, arguments in processes(thread_priority, pinned).items()
        ],
        True,
        partial(expected_commands, robot=robot),
    )
    count_watchdog_trips(process_run)
    ours_figures, floor_figures = figures(ours), figures(floor)
    rows = _labelled(ours.pop("period_rows") + ours.pop("latency_rows"), "ours")
    rows += _labelled(floor.pop("period_rows") + floor.pop("latency_rows"), "floor")

    def compared(what: str, key: str, limit: float, unit: str, at_most: bool = True) -> dict[str, Any]:
        ours_value, floor_value = ours_figures.get(key, float("inf") if at_most else 0.0), floor_figures.get(key)
        return {
            **target(what, ours_value, limit, unit, at_most=at_most),
            "floor": floor_value,
            "ratio": ratio(ours_value, floor_value),
        }

    notes = [f"ours: {note}" for note in loop_notes(ours, process_run)]
    notes += [
        f"ours: watchdog trips (no command for command_timeout) while recording: "
        f"{process_run['watchdog_trips_recording']} (in the whole log, shutdown included: "
        f"{process_run['watchdog_trips']}).",
        "ours: robot_sim, kinematic_controller, constant_pose_publisher (100 Hz) and this monitor (4 subscriptions "
        "at 1 kHz) compete for the machine's 2 cores, and Fast DDS adds threads to each process.",
    ]
    notes += [f"floor: {note}" for note in loop_notes(floor, floor_run)]
    notes += [
        "floor: bare rclpy, two processes (benchmarks/rclpy_pingpong.py, nothing of this package): a 1 kHz wall "
        "timer publishing a JointState of the KR5's size built from message objects, integrating the velocity "
        "command held last; a controller answering each state with a Float64MultiArray u = -q; EventsExecutor, "
        "gc.freeze() after start-up, QoS depth 10 (1 on the controller's joint_states, as ours in wall time). "
        "Recorded first, with the same monitor and analysis as ours.",
        "CPU per sim cycle: sim = robot_sim / floor_sim, controller = kinematic_controller / floor_controller; "
        "ratio - where the floor has no such figure or it is 0.",
        "monitor view = receive times in the monitor's callbacks, so it includes the monitor's own scheduling; "
        "DDS rows: rmw source/reception timestamps (one system clock), from raw subscriptions drained after each "
        f"spin_once (this EventsExecutor fails on message-info callbacks). Logs: {LOG_DIRECTORY}/.",
    ]
    return {
        "name": "realtime_loop_1khz",
        "title": f"realtime loop 1 kHz: Example 1 through 3 processes + monitor, against a bare rclpy floor, "
        f"{duration:g} s each; ours with thread_priority {thread_priority}, {'pinned' if pinned else 'not pinned'}",
        "columns": PERIOD_COLUMNS,
        "rows": rows,
        "tables": [
            {
                "title": "ours against the floor (same run, same monitor and analysis)",
                "columns": COMPARISON_COLUMNS,
                "rows": comparison(ours_figures, floor_figures),
            }
        ],
        "targets": [
            compared(
                "cycles on time (no gap > 1.5 dt)", "cycles on time [%]", TARGET_ON_TIME_PERCENT, "%", at_most=False
            ),
            compared(
                "latency state -> command p99, monitor view",
                "latency state -> command, monitor view (all commands): p99 [ms]",
                TARGET_P99_MS,
                "ms",
            ),
            compared(
                "latency state -> command p99, exactly matched commands",
                "same, exactly matched: command -> the state it answers: p99 [ms]",
                TARGET_P99_MS,
                "ms",
            ),
            compared("CPU per cycle, robot_sim", "CPU per sim cycle, sim [us]", TARGET_CPU_US, "us"),
            compared("CPU per cycle, kinematic_controller", "CPU per sim cycle, controller [us]", TARGET_CPU_US, "us"),
        ],
        "notes": notes,
        "analysis": ours,
        "process_run": process_run,
        "floor": {"analysis": floor, "process_run": floor_run},
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.realtime_loop_1khz", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--duration", type=float, default=DURATION, help="seconds recorded (default %(default)s)")
    parser.add_argument(
        "--thread-priority",
        type=int,
        default=0,
        help="robot_sim's and the controller's thread_priority (1-99: SCHED_FIFO; default 0, normal)",
    )
    parser.add_argument(
        "--pinned", action="store_true", help="cpu_affinity: robot_sim on CPU 0, the controller on CPU 1"
    )
    arguments = parser.parse_args(argv)
    print(render(run(arguments.duration, arguments.thread_priority, arguments.pinned)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
