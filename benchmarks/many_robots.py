"""N KR5 robots at 100 Hz in real time, as separate processes and in one node_container.

Robot i (/arm1 ... /armN) is robot_sim (realtime, dt 0.01 s, no /tf) + kinematic_controller
(position_and_axis, saturated F) + lemniscate_publisher (a figure every 8 s), each in its own
namespace: 3N processes, or one node_container process with the 3N nodes (its YAML file is
written to the log folder). A monitor in this process takes every robot's joint_states and
task_error raw (the codecs decode the stamp and r, so it stays cheap at N x 200 messages/s).
Once every robot's controller is commanding it, the first lap (8 s) is left out, then for
`--duration` seconds it records, per robot:
- the fraction of sim periods on time: the gaps between consecutive joint_states stamps (the
  sim's wall time at each step) of at most 15 ms;
- the tracking error: the largest |s_e - s_d| (r's first three rows) over the window;
and for the whole set the CPU (user + system, as a fraction of one core) and the resident
memory (VmRSS) of its processes, divided by N.

A robot count N passes when every robot keeps >= 99 % of its periods on time and tracks
within 1 cm. `--sweep` doubles N from 1 while it passes (each mode), and reports the largest.

`--thread-priority P` gives every sim and controller thread_priority P (SCHED_FIFO): in the
container that is the whole process. On a shared machine keep it for a small N: FIFO threads
that want more than the CPUs starve every other process.

Run alone: python -m benchmarks.many_robots [--robots 4] [--mode processes|container|both]
[--duration 10] [--sweep] [--thread-priority P]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
import yaml
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

import benchmarks  # noqa: F401 - isolates ROS before rclpy is initialized and the processes start
from benchmarks.report import render, target
from graph_tools.processes import Process, ros_args, stop
from ros_adapters.codecs import JointStateDecoder, decode_float64_multi_array

LAP = 8.0  # [s] the lemniscate's period at its default angular speed pi/4
ON_TIME = 0.015  # [s] a sim period at most this long is on time (dt 0.01 s)
TRACKING = 0.01  # [m]
SHARE_ON_TIME = 0.99
LOG_DIRECTORY = Path("results/many_robots")
SIM = {"robot": "kuka_kr5", "mode": "realtime", "dt": 0.01, "publish_tf": False}
CONTROLLER = {"robot": "kuka_kr5", "task": "position_and_axis", "control_function": "saturated"}
PUBLISHER: dict[str, Any] = {}
NODES = (("robot_sim", SIM), ("kinematic_controller", CONTROLLER), ("lemniscate_publisher", PUBLISHER))
COLUMNS = [
    ("mode", "mode"),
    ("robots", "N"),
    ("worst_on_time_percent", "worst robot on time %"),
    ("worst_gap_ms", "worst gap ms"),
    ("worst_tracking_mm", "worst tracking mm"),
    ("median_tracking_mm", "median tracking mm"),
    ("cpu_per_robot_percent", "CPU/robot % core"),
    ("rss_per_robot_mb", "RSS/robot MB"),
    ("passed", "passed"),
]


def namespace(index: int) -> str:
    return f"/arm{index + 1}"


class Monitor(Node):
    """Every robot's sim stamps and task errors, from raw subscriptions."""

    def __init__(self, robots: int, **kwargs: Any) -> None:
        super().__init__("many_robots_monitor", **kwargs)
        self.recording = False
        self.decoder = JointStateDecoder()
        self.stamps: list[list[int]] = [[] for _ in range(robots)]
        self.errors: list[list[float]] = [[] for _ in range(robots)]
        self.commanding = [False] * robots
        depth = QoSProfile(depth=1000)
        for index in range(robots):
            self.create_subscription(
                JointState,
                f"{namespace(index)}/joint_states",
                lambda data, i=index: self.on_state(i, data),
                depth,
                raw=True,
            )
            self.create_subscription(
                Float64MultiArray,
                f"{namespace(index)}/task_error",
                lambda data, i=index: self.on_error(i, data),
                depth,
                raw=True,
            )

    def on_state(self, index: int, data: bytes) -> None:
        if self.recording:
            stamp = self.decoder.decode(data).stamp
            self.stamps[index].append(stamp.sec * 1_000_000_000 + stamp.nanosec)

    def on_error(self, index: int, data: bytes) -> None:
        self.commanding[index] = True
        if self.recording:
            self.errors[index].append(float(np.linalg.norm(decode_float64_multi_array(data).data[:3])))


def node_parameters(priority: int) -> list[tuple[str, dict[str, Any]]]:
    """Each node's executable and parameters; a priority goes to the sim and the controller."""
    realtime = {"thread_priority": priority} if priority else {}
    return [(name, {**values, **realtime} if name != "lemniscate_publisher" else values) for name, values in NODES]


def container_file(robots: int, folder: Path, priority: int) -> Path:
    """The node_container file of `robots` robots, one namespace each."""
    nodes = [
        {"executable": executable, "namespace": namespace(index), "parameters": parameters}
        for index in range(robots)
        for executable, parameters in node_parameters(priority)
    ]
    path = folder / f"container_{robots}.yaml"
    path.write_text(yaml.safe_dump({"nodes": nodes}))
    return path


def start(mode: str, robots: int, folder: Path, priority: int) -> list[Process]:
    if mode == "container":
        return [Process("node_container", [str(container_file(robots, folder, priority))], folder)]
    processes = []
    for index in range(robots):
        robot_folder = folder / namespace(index).strip("/")
        robot_folder.mkdir(parents=True, exist_ok=True)
        for executable, parameters in node_parameters(priority):
            arguments = ros_args(**parameters) + ["-r", f"__ns:={namespace(index)}"]
            processes.append(Process(executable, arguments, robot_folder))
    return processes


def cpu_seconds_and_rss(processes: list[Process]) -> tuple[float, float]:
    """User + system CPU seconds and resident memory [MB] of the processes, summed (/proc)."""
    ticks, rss_kb = 0, 0
    for process in processes:
        pid = process.popen.pid
        with open(f"/proc/{pid}/stat") as stat:
            fields = stat.read().rsplit(")", 1)[1].split()
        ticks += int(fields[11]) + int(fields[12])  # utime, stime (fields 14 and 15 of proc(5))
        with open(f"/proc/{pid}/status") as status:
            rss_kb += next(int(line.split()[1]) for line in status if line.startswith("VmRSS:"))
    return ticks / os.sysconf("SC_CLK_TCK"), rss_kb / 1024


def measure(mode: str, robots: int, duration: float, priority: int = 0) -> dict[str, Any]:
    """One run of `robots` robots in `mode` (processes or container), at a SCHED_FIFO `priority` (0: none)."""
    folder = LOG_DIRECTORY / f"{mode}_{robots}"
    folder.mkdir(parents=True, exist_ok=True)
    context = rclpy.Context()
    rclpy.init(context=context)
    monitor = Monitor(robots, context=context)
    executor = EventsExecutor(context=context)
    executor.add_node(monitor)
    processes = start(mode, robots, folder, priority)
    row: dict[str, Any] = {"mode": mode + (f" FIFO {priority}" if priority else ""), "robots": robots}
    try:
        deadline = time.monotonic() + 30.0 + 3.0 * robots
        while not all(monitor.commanding):
            if time.monotonic() > deadline or any(p.exited() is not None for p in processes):
                waiting = [namespace(i) for i, ok in enumerate(monitor.commanding) if not ok]
                row.update(passed=False, failure=f"not commanding after start-up: {waiting[:5]}...")
                return row
            executor.spin_once(timeout_sec=0.05)
        row["startup_s"] = time.monotonic() - deadline + 30.0 + 3.0 * robots
        end = time.monotonic() + LAP
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        cpu_before, _ = cpu_seconds_and_rss(processes)
        started = time.monotonic()
        monitor.recording = True
        while time.monotonic() < started + duration:
            executor.spin_once(timeout_sec=0.05)
        monitor.recording = False
        cpu_after, rss_mb = cpu_seconds_and_rss(processes)
        window = time.monotonic() - started
    finally:
        stop(processes, wait=10.0)
        executor.shutdown()
        monitor.destroy_node()
        rclpy.shutdown(context=context)
    on_time, worst_gap, tracking = [], 0.0, []
    for stamps, errors in zip(monitor.stamps, monitor.errors, strict=True):
        gaps = np.diff(np.asarray(stamps, dtype=float)) / 1e9
        on_time.append(float(np.mean(gaps <= ON_TIME)) if gaps.size else 0.0)
        worst_gap = max(worst_gap, float(gaps.max()) if gaps.size else float("inf"))
        tracking.append(max(errors) if errors else float("inf"))
    row.update(
        worst_on_time_percent=100 * min(on_time),
        mean_on_time_percent=100 * float(np.mean(on_time)),
        worst_gap_ms=1e3 * worst_gap,
        worst_tracking_mm=1e3 * max(tracking),
        median_tracking_mm=1e3 * float(np.median([e for errors in monitor.errors for e in errors] or [np.inf])),
        cpu_per_robot_percent=100 * (cpu_after - cpu_before) / window / robots,
        rss_per_robot_mb=rss_mb / robots,
        load_average_1min=os.getloadavg()[0],
    )
    row["passed"] = min(on_time) >= SHARE_ON_TIME and max(tracking) <= TRACKING
    return row


def sweep(mode: str, duration: float, largest: int) -> tuple[list[dict[str, Any]], int]:
    """Double N from 1 while it passes (up to `largest`); the rows and the largest N that passed."""
    rows, best, robots = [], 0, 1
    while robots <= largest:
        row = measure(mode, robots, duration)
        rows.append(row)
        print(render({"title": f"many_robots {mode} N={robots}", "rows": [row], "columns": COLUMNS}), flush=True)
        if not row["passed"]:
            break
        best, robots = robots, robots * 2
    return rows, best


def run(
    duration: float = 10.0, modes: tuple[str, ...] = ("processes", "container"), robots: int = 0, priority: int = 0
) -> dict[str, Any]:
    """`robots` robots in each mode, or (robots 0) the sweep with the issue's targets (no priority)."""
    rows: list[dict[str, Any]] = []
    targets = []
    for mode in modes:
        if robots:
            rows.append(measure(mode, robots, duration, priority))
            continue
        mode_rows, best = sweep(mode, duration, 64)
        rows += mode_rows
        targets.append(target(f"robots at 100 Hz, {mode}", best, 16 if mode == "processes" else 32, "", False))
        if mode == "container":
            # at the largest N that passed (the N = 32 when met), else at the largest N run
            largest = max(
                (row for row in mode_rows if row["passed"]), key=lambda row: row["robots"], default=mode_rows[-1]
            )
            rss = largest.get("rss_per_robot_mb", float("inf"))
            targets.append(target("RSS per robot in the container", rss, 60.0, "MB", True))
    return {
        "title": "many_robots (KR5 + controller + lemniscate per namespace, 100 Hz)",
        "rows": rows,
        "columns": COLUMNS,
        "targets": targets,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.many_robots", description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=0, help="robots per run (default 0: the sweep)")
    parser.add_argument("--mode", choices=("processes", "container", "both"), default="both")
    parser.add_argument("--duration", type=float, default=10.0, help="seconds recorded after the first lap")
    parser.add_argument("--sweep", action="store_true", help="double N from 1 while every robot passes")
    parser.add_argument(
        "--thread-priority",
        type=int,
        default=0,
        help="thread_priority of every sim and controller (SCHED_FIFO; on a shared machine only for a small N: "
        "FIFO threads that want more than the CPUs starve every other process)",
    )
    arguments = parser.parse_args(argv)
    modes = ("processes", "container") if arguments.mode == "both" else (arguments.mode,)
    robots = 0 if arguments.sweep else (arguments.robots or 2)
    print(f"load average {os.getloadavg()[0]:.2f}", flush=True)
    print(render(run(arguments.duration, modes, robots, arguments.thread_priority)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
