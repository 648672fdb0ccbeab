"""Example 2's graph in real time, in one process: how regular the sim's 100 Hz steps are.

robot_sim (realtime mode, dt = 0.01 s, limits off) + kinematic_controller + circle_publisher
(both on wall time, the publisher at 100 Hz) in one Context with one EventsExecutor spun
from the main thread with spin_once(timeout_sec=0.05). After start-up (the first command
reached the sim) and gc.freeze() (as run_node does), it runs DURATION seconds and reports:
- the sim's step period (wall time between realtime_step calls): median, p99, worst, and
  the late ticks (period > 1.5 dt);
- the command latency: from the sim publishing joint_states to the controller's command
  for it arriving back at the sim (the newest state at the command's arrival).

Run alone: python -m benchmarks.realtime_jitter
"""

from __future__ import annotations

import gc
import time
from typing import Any

import numpy as np
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter

import benchmarks  # noqa: F401 - isolates ROS before rclpy is initialized
from benchmarks.report import render, statistics_ms
from graph_tools.examples import EXAMPLES
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from task_publishers.circle import CirclePublisherNode

EXAMPLE = EXAMPLES["example2_linear"]
DURATION = 5.0
STARTUP_TIMEOUT = 30.0

COLUMNS = [
    ("label", "what"),
    ("count", "count"),
    ("median_ms", "median ms"),
    ("p99_ms", "p99 ms"),
    ("max_ms", "worst ms"),
    ("late", "late (> 1.5 dt)"),
]


class StampedSim(RobotSimNode):
    """robot_sim recording when it steps and when commands come back."""

    def __init__(self, **kwargs: Any) -> None:
        self.recording = False
        self.step_times: list[int] = []
        self.latencies: list[int] = []
        self.published_ns = 0
        super().__init__(**kwargs)

    def realtime_step(self) -> None:
        if self.recording:
            self.step_times.append(time.perf_counter_ns())
        super().realtime_step()

    def publish_state(self) -> None:
        super().publish_state()
        self.published_ns = time.perf_counter_ns()

    def on_command(self, interface, setter, values) -> None:
        if self.recording:
            self.latencies.append(time.perf_counter_ns() - self.published_ns)
        super().on_command(interface, setter, values)


def _row(label: str, values_ns: np.ndarray, late: int | str = "") -> dict[str, Any]:
    return {"label": label, **statistics_ms(values_ns), "late": late}


def run(duration: float = DURATION) -> dict[str, Any]:
    context = rclpy.Context()
    rclpy.init(context=context, args=["--ros-args", "--log-level", "error"])
    executor = EventsExecutor(context=context)
    nodes = []
    try:

        def add(factory: Any, **values: Any) -> Any:
            node = factory(
                context=context, parameter_overrides=[Parameter(name, value=value) for name, value in values.items()]
            )
            nodes.append(node)
            executor.add_node(node)
            return node

        sim = add(StampedSim, mode="realtime", enforce_joint_limits=False, **EXAMPLE.sim)
        add(KinematicControllerNode, **EXAMPLE.controller)
        add(CirclePublisherNode, publish_rate=100.0, **EXAMPLE.publisher_parameters)
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while sim.sim.counters.accepted == 0:
            if time.monotonic() > deadline:
                raise RuntimeError(f"no velocity command reached the sim in {STARTUP_TIMEOUT} s")
            executor.spin_once(timeout_sec=0.05)
        gc.collect()
        gc.freeze()
        sim.recording = True
        end = time.monotonic() + duration
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        sim.recording = False
        gc.unfreeze()
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.shutdown(context=context)
    dt_ns = sim.sim.dt_ns
    periods = np.diff(np.array(sim.step_times, dtype=float))
    latencies = np.array(sim.latencies, dtype=float)
    expected = int(duration * 1e9 / dt_ns)
    rows = [
        _row(f"sim step period (dt = {dt_ns / 1e6:g} ms)", periods, int(np.sum(periods > 1.5 * dt_ns))),
        _row("command latency: joint_states out -> command in", latencies),
    ]
    return {
        "name": "realtime_jitter",
        "title": f"realtime jitter: Example 2's graph on wall time, one process, {duration:g} s",
        "columns": COLUMNS,
        "rows": rows,
        "targets": [],
        "notes": [
            f"{len(sim.step_times)} sim steps in {duration:g} s (expected {expected}); "
            f"{latencies.size} commands; gc on, start-up objects frozen."
        ],
    }


def main() -> int:
    print(render(run()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
