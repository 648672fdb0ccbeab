"""The acrobot balanced in real time at 1 kHz by separate processes: does the loop hold?

Starts, with graph_tools.processes.Process (logs in results/acrobot_realtime/):
- robot_sim: acrobot_spong, mode realtime, dt 1 ms, from (pi/2 + 0.05, 0.05) (held still on the
  idle velocity interface until the first effort command comes);
- lqr_controller: acrobot_spong, Drake's weights, wall time;
and, in this process (the third), a monitor node recording every joint_states and
effort_commands for `--duration` seconds once commands flow. Reports the state period from
the sim's stamps (median, p99, max, ticks missed: gaps > 1.5 dt), the commands per state, the
largest |theta_i - theta_i*| over the run, |x - x*| at the end and the largest |tau_2|.
With --swing-up the sim starts hanging 0.1 rad off straight down and the controller swings it
up first (the time to |x - x*| < 1e-3 is reported).

Run alone: python -m benchmarks.acrobot_realtime [--duration 60] [--swing-up]
"""

from __future__ import annotations

import argparse
import gc
import time
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

import benchmarks  # noqa: F401 - isolates ROS before rclpy is initialized and the processes start
from benchmarks.report import target
from graph_tools.processes import Process, ros_args, stop

UPRIGHT = np.array([np.pi / 2, 0.0])
DT = 0.001
STARTUP_TIMEOUT = 30.0
LOG_DIRECTORY = Path("results/acrobot_realtime")


class Monitor(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("acrobot_realtime_monitor", **kwargs)
        self.recording = False
        self.stamps: list[int] = []
        self.states: list[list[float]] = []
        self.torques: list[list[float]] = []
        self.commands_seen = 0
        depth = QoSProfile(depth=1000)
        self.create_subscription(JointState, "joint_states", self.on_state, depth)
        self.create_subscription(Float64MultiArray, "effort_commands", self.on_command, depth)

    def on_state(self, message: JointState) -> None:
        if self.recording:
            stamp = message.header.stamp
            self.stamps.append(stamp.sec * 1_000_000_000 + stamp.nanosec)
            self.states.append([*message.position, *message.velocity])

    def on_command(self, message: Float64MultiArray) -> None:
        self.commands_seen += 1
        if self.recording:
            self.torques.append(list(message.data))


def measure(duration: float, swing_up: bool) -> dict[str, Any]:
    start = [-np.pi / 2 + 0.1, -0.1] if swing_up else (UPRIGHT + 0.05).tolist()
    LOG_DIRECTORY.mkdir(parents=True, exist_ok=True)
    processes = [
        Process(
            "robot_sim",
            ros_args(robot="acrobot_spong", mode="realtime", dt=DT, initial_positions=start, publish_tf=False),
            LOG_DIRECTORY,
        ),
        Process("lqr_controller", ros_args(robot="acrobot_spong", swing_up=swing_up), LOG_DIRECTORY),
    ]
    context = rclpy.Context()
    rclpy.init(context=context)
    monitor = Monitor(context=context)
    executor = EventsExecutor(context=context)
    executor.add_node(monitor)
    try:
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while monitor.commands_seen < 10:
            if time.monotonic() > deadline:
                raise RuntimeError("no effort_commands within the start-up timeout:\n" + processes[1].tail())
            executor.spin_once(timeout_sec=0.05)
        gc.freeze()
        monitor.recording = True
        end = time.monotonic() + duration
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        monitor.recording = False
    finally:
        executor.shutdown()
        monitor.destroy_node()
        rclpy.shutdown(context=context)
        killed = stop(processes)
    stamps = np.array(monitor.stamps)
    states = np.array(monitor.states)
    torques = np.array(monitor.torques)
    periods = np.diff(stamps) / 1e6
    errors = states[:, :2] - UPRIGHT
    errors = (errors + np.pi) % (2 * np.pi) - np.pi
    distance = np.linalg.norm(np.hstack([errors, states[:, 2:]]), axis=1)
    outside = np.flatnonzero(distance >= 1e-3)
    return {
        "states": stamps.size,
        "commands": torques.shape[0],
        "period_median_ms": float(np.median(periods)),
        "period_p99_ms": float(np.percentile(periods, 99)),
        "period_max_ms": float(periods.max()),
        "missed_ticks": int(np.sum(periods > 1.5 * DT * 1e3)),
        "sim_seconds": float((stamps[-1] - stamps[0]) / 1e9),
        "max_angle_error_rad": float(np.abs(errors).max()),
        "final_distance": float(distance[-1]),
        "within_1e-3_from_s": float((stamps[outside[-1] + 1] - stamps[0]) / 1e9) if outside.size else 0.0,
        "max_abs_tau_2": float(np.abs(torques[:, 1]).max()),
        "max_abs_tau_1": float(np.abs(torques[:, 0]).max()),
        "killed": killed,
    }


COLUMNS = [
    ("states", "states"),
    ("period_median_ms", "period median ms"),
    ("period_p99_ms", "p99 ms"),
    ("period_max_ms", "max ms"),
    ("missed_ticks", "missed (> 1.5 dt)"),
    ("max_angle_error_rad", "max |theta - theta*| rad"),
    ("final_distance", "|x - x*| at the end"),
    ("max_abs_tau_2", "max |tau_2| N m"),
]


def run(duration: float = 60.0) -> dict[str, Any]:
    """The `python -m benchmarks` section: the balance run (no swing-up)."""
    result = measure(duration, swing_up=False)
    return {
        "title": f"acrobot_spong balanced by lqr_controller in real time at 1 kHz, {duration:.0f} s, 3 processes",
        "rows": [result],
        "columns": COLUMNS,
        "targets": [
            target("ticks missed", result["missed_ticks"], 0, "", at_most=True),
            target("largest angle error (stays up)", result["max_angle_error_rad"], np.pi / 2, "rad", at_most=True),
            target("|x - x*| at the end", result["final_distance"], 1e-3, "", at_most=True),
        ],
        "notes": [f"within 1e-3 of upright from {result['within_1e-3_from_s']:.2f} s"],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--swing-up", action="store_true")
    options = parser.parse_args(argv)
    for key, value in measure(options.duration, options.swing_up).items():
        print(f"{key}: {value:.6g}" if isinstance(value, float) else f"{key}: {value}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
