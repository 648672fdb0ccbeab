"""Lockstep Example 2 through three processes, seen from outside, against a cross-process floor.

The processes are the README's lockstep command lines with Example 2's parameters.

Cases, each a fresh set of processes (graph_tools.processes, logs in results/lockstep_processes/):
- full: robot_sim (mode lockstep, Example 2's KR5 at dt 0.01 s, limits off as in
  lockstep_graph) + kinematic_controller (use_sim_time, Example 2's law) + circle_publisher
  (use_sim_time, Example 2's circle), points_per_message 1;
- full10: the same with points_per_message 10;
- floor: robot_sim + a trivial responder in another process (executor_loops' codec responder
  on an EventsExecutor: one state out, one command back per step), rclpy + DDS + robot_sim
  and nothing of the controller or the publisher.
Seen from outside: this process listens to /diagnostics only and reads robot_sim's own
report (sim_time, steps) once a second. After WARMUP_S of stepping, the real-time factor is
the sim time made between two of its reports DURATION apart over the wall time between their
receptions; the CPU of each process over the same window (/proc/<pid>/stat, utime + stime)
per step. Cases interleaved, REPETITIONS of each; the median is reported.

Run alone: python -m benchmarks.lockstep_processes [--duration 10] [--repetitions 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.experimental import EventsExecutor

import benchmarks  # noqa: F401 - isolates ROS before rclpy is initialized and the processes start
from benchmarks import executor_loops
from benchmarks.lockstep_graph import EXAMPLE
from benchmarks.report import render, target
from graph_tools.processes import Process, ros_args, stop

DURATION = 10.0  # [s] of wall time measured per run
WARMUP_S = 3.0  # [s] of stepping before the window opens
REPETITIONS = 3
STARTUP_TIMEOUT = 60.0
TARGET_RTF = 30.0
TARGET_FLOOR_RATIO = 1.3
LOG_DIR = Path("results/lockstep_processes")
CASES = {"full": 1, "full10": 10, "floor": 0}
LABELS = {
    "full": "robot_sim + kinematic_controller + circle_publisher",
    "full10": "the same, points_per_message 10",
    "floor": "floor: robot_sim + a trivial responder process",
}
COLUMNS = [
    ("label", "processes (lockstep, Example 2)"),
    ("rtf", "RTF x"),
    ("us_per_step", "us/step"),
    ("floor_ratio", "x floor"),
    ("cpu", "CPU us/step per process"),
    ("runs", "runs"),
]


def cpu_seconds(pid: int) -> float:
    """utime + stime [s] of a process so far."""
    with open(f"/proc/{pid}/stat") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class SimReports:
    """robot_sim's /diagnostics reports: (reception monotonic [s], sim_time [s], steps)."""

    def __init__(self, context: rclpy.Context) -> None:
        self.node = rclpy.create_node("lockstep_watcher", context=context)
        self.reports: list[tuple[float, float, int]] = []
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self.on_diagnostics, 100)

    def on_diagnostics(self, message: DiagnosticArray) -> None:
        for status in message.status:
            values = {pair.key: pair.value for pair in status.values}
            if "sim_time" in values and "steps" in values:
                self.reports.append((time.monotonic(), float(values["sim_time"]), int(values["steps"])))


def _start(case: str, log_dir: Path) -> tuple[list[Process], subprocess.Popen | None]:
    """The case's package processes, and the floor's responder (None in the other cases)."""
    sim = Process("robot_sim", ros_args(mode="lockstep", enforce_joint_limits=False, **EXAMPLE.sim), log_dir / case)
    if case == "floor":
        responder = subprocess.Popen(
            [sys.executable, executor_loops.__file__, "--responder", "events", "codecs"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        return [sim], responder
    controller = Process("kinematic_controller", ros_args(use_sim_time=True, **EXAMPLE.controller), log_dir / case)
    publisher = Process(
        "circle_publisher",
        ros_args(use_sim_time=True, points_per_message=CASES[case], **EXAMPLE.publisher_parameters),
        log_dir / case,
    )
    return [sim, controller, publisher], None


def one_run(case: str, duration: float) -> dict[str, Any]:
    (LOG_DIR / case).mkdir(parents=True, exist_ok=True)
    context = rclpy.Context()
    rclpy.init(context=context, args=["--ros-args", "--log-level", "error"])
    executor = EventsExecutor(context=context)
    watcher = SimReports(context)
    executor.add_node(watcher.node)
    processes, responder = _start(case, LOG_DIR)
    try:
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while not watcher.reports or watcher.reports[-1][2] < 10:  # stepping
            if time.monotonic() > deadline:
                raise RuntimeError(f"{case}: robot_sim did not step in {STARTUP_TIMEOUT} s")
            executor.spin_once(timeout_sec=0.1)
        warm = time.monotonic() + WARMUP_S
        while time.monotonic() < warm:
            executor.spin_once(timeout_sec=0.1)
        pids = {process.name: process.popen.pid for process in processes}
        if responder is not None:
            pids["responder"] = responder.pid
        count = len(watcher.reports)
        while len(watcher.reports) == count:
            executor.spin_once(timeout_sec=0.1)
        first = watcher.reports[-1]
        cpu = {name: cpu_seconds(pid) for name, pid in pids.items()}
        end = first[0] + duration
        while not watcher.reports or watcher.reports[-1][0] < end:
            executor.spin_once(timeout_sec=0.1)
        last = watcher.reports[-1]
        cpu = {name: cpu_seconds(pid) - cpu[name] for name, pid in pids.items()}
    finally:
        stop(processes)
        if responder is not None:
            responder.terminate()
            responder.wait(timeout=5.0)
        executor.shutdown()
        watcher.node.destroy_node()
        rclpy.shutdown(context=context)
    wall, sim_time, steps = last[0] - first[0], last[1] - first[1], last[2] - first[2]
    return {
        "rtf": sim_time / wall,
        "us_per_step": wall / steps * 1e6,
        "cpu_us_per_step": {name: seconds / steps * 1e6 for name, seconds in cpu.items()},
    }


def run(duration: float = DURATION, repetitions: int = REPETITIONS) -> dict[str, Any]:
    runs: dict[str, list[dict[str, Any]]] = {case: [] for case in CASES}
    for _ in range(repetitions):  # interleaved: a slow spell of the machine hits every case alike
        for case in CASES:
            runs[case].append(one_run(case, duration))
    floor = statistics.median(run["us_per_step"] for run in runs["floor"])
    rows = []
    for case, case_runs in runs.items():
        us_per_step = statistics.median(run["us_per_step"] for run in case_runs)
        names = case_runs[0]["cpu_us_per_step"]
        rows.append(
            {
                "label": LABELS[case],
                "case": case,
                "rtf": statistics.median(run["rtf"] for run in case_runs),
                "us_per_step": us_per_step,
                "floor_ratio": us_per_step / floor,
                "cpu": ", ".join(
                    f"{name} {statistics.median(run['cpu_us_per_step'][name] for run in case_runs):.0f}"
                    for name in names
                ),
                "runs": len(case_runs),
                "rtfs": [run["rtf"] for run in case_runs],
            }
        )
    by = {row["case"]: row for row in rows}
    targets = []
    for case in ("full", "full10"):
        targets.append(
            target(f"{case}: real-time factor through three processes", by[case]["rtf"], TARGET_RTF, "x", False)
        )
        targets.append(
            target(f"{case}: us/step against the floor", by[case]["floor_ratio"], TARGET_FLOOR_RATIO, "x", True)
        )
    return {
        "name": "lockstep_processes",
        "title": f"lockstep Example 2 through processes, seen from /diagnostics, {duration:.0f} s windows",
        "columns": COLUMNS,
        "rows": rows,
        "targets": targets,
        "notes": [
            f"median of {repetitions} fresh process sets per case, cases interleaved, after {WARMUP_S:.0f} s of "
            f"stepping; load average at the end {os.getloadavg()[0]:.2f}."
        ],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.lockstep_processes", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "--duration", type=float, default=DURATION, help="seconds measured per run (default %(default)s)"
    )
    parser.add_argument("--repetitions", type=int, default=REPETITIONS, help="runs per case (default %(default)s)")
    arguments = parser.parse_args(argv)
    print(render(run(arguments.duration, arguments.repetitions)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
