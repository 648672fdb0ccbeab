"""Soak: a million lockstep steps through the in-process graph, memory and step time over the run.

One process, one rclpy Context, one EventsExecutor spun from the main thread (lockstep_graph's
LockstepGraph): robot_sim (lockstep, KR5, dt 1 ms) + kinematic_controller (Example 2's
position-and-axis law, sim time) + lemniscate_publisher (its defaults: a figure eight every
8 s, sim time). 1,000,000 steps are 1000 s of sim time, 125 figures.

After WARMUP_STEPS steps (discovery, start-up, the first figure's transients) the start-up
objects are frozen out of the collector (as run_node does) and the resident set size (RSS,
/proc/self/statm) is read; then every step's wall time is stamped into a preallocated array
(touched before the first RSS reading, so its pages are not counted as growth) and the RSS
is read again at every tenth of the run. The three nodes share the process, so its RSS
growth bounds each node's: the target (RSS growth <= 5 MB per process, issue 10) is held
by all three together. Step time: the median step of the last tenth against the first tenth
(wall time, so a change of the machine's load shows as drift too: the process's CPU time per
step of each tenth is reported beside it).

Run alone: python -m benchmarks.soak [--steps 1000000]
"""

from __future__ import annotations

import argparse
import gc
import os
import time
from typing import Any

import numpy as np

from benchmarks.lockstep_graph import EXAMPLE, SPIN_ONCE_TIMEOUT, LockstepGraph, TimedSim
from benchmarks.report import render, target
from kinematic_controller.node import KinematicControllerNode
from task_publishers.lemniscate import LemniscatePublisherNode

STEPS = 1_000_000
DT = 0.001  # [s]
WARMUP_STEPS = 2000
SAMPLES = 10  # RSS readings over the run, and the tenths compared
RSS_GROWTH_LIMIT_MB = 5.0
STEP_TIME_DRIFT_LIMIT = 0.10  # last tenth's median within 10 % of the first tenth's
STALL_TIMEOUT = 30.0  # [s] without a step: the graph is stuck

COLUMNS = [
    ("label", "after"),
    ("steps", "steps"),
    ("wall_s", "wall s"),
    ("rss_mb", "RSS MB"),
    ("growth_mb", "growth MB"),
    ("step_median_us", "step med us (this tenth)"),
    ("cpu_us_per_step", "CPU us/step (this tenth)"),
    ("max_abs_task_error", "max |r_i|"),
]


def rss_mb() -> float:
    """This process's resident set size [MB]."""
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


class SoakGraph(LockstepGraph):
    """robot_sim + kinematic_controller + lemniscate_publisher at dt 1 ms."""

    def _build(self) -> None:
        self.sim: TimedSim = self._add(TimedSim, mode="lockstep", robot="kuka_kr5", dt=DT)
        self.controller: KinematicControllerNode = self._add(
            KinematicControllerNode, use_sim_time=True, **EXAMPLE.controller
        )
        self._add(LemniscatePublisherNode, use_sim_time=True)


def _spin_to(graph: SoakGraph, goal: int) -> None:
    """Spin until the sim has made `goal` steps; RuntimeError if it stops stepping."""
    executor, sim = graph.executor, graph.sim.sim
    last_steps, last_progress = sim.steps, time.monotonic()
    while sim.steps < goal:
        executor.spin_once(timeout_sec=SPIN_ONCE_TIMEOUT)
        if sim.steps != last_steps:
            last_steps, last_progress = sim.steps, time.monotonic()
        elif time.monotonic() - last_progress > STALL_TIMEOUT:
            raise RuntimeError(f"soak: no lockstep step for {STALL_TIMEOUT} s at step {sim.steps}")


def _max_task_error(graph: SoakGraph) -> float:
    last = graph.controller.last_cycle
    return float(np.max(np.abs(last.task_value))) if last is not None else float("nan")


def run(steps: int = STEPS) -> dict[str, Any]:
    tenth = steps // SAMPLES
    with SoakGraph("soak") as graph:
        graph.start()
        _spin_to(graph, WARMUP_STEPS)
        graph.sim.arm(steps)
        graph.sim.stamps[1:] = -1  # touch every page now: the array is not growth
        first_step = graph.sim.first
        gc.collect()
        gc.freeze()
        try:
            baseline = rss_mb()
            started = time.perf_counter()
            cpu = time.process_time()
            rows = []
            for sample in range(1, SAMPLES + 1):
                _spin_to(graph, first_step + sample * tenth)
                wall = time.perf_counter() - started
                stamps = graph.sim.stamps[(sample - 1) * tenth : sample * tenth + 1]
                rss = rss_mb()
                cpu, cpu_before = time.process_time(), cpu
                rows.append(
                    {
                        "label": f"{sample}/{SAMPLES}",
                        "steps": sample * tenth,
                        "wall_s": wall,
                        "rss_mb": rss,
                        "growth_mb": rss - baseline,
                        "step_median_us": float(np.median(np.diff(stamps))) / 1e3,
                        "cpu_us_per_step": (cpu - cpu_before) / tenth * 1e6,
                        "max_abs_task_error": _max_task_error(graph),
                    }
                )
            gc.collect()
            growth = rss_mb() - baseline
        finally:
            gc.unfreeze()
    first, last = rows[0]["step_median_us"], rows[-1]["step_median_us"]
    drift = last / first - 1.0
    targets = [
        target("RSS growth of the process (sim + controller + publisher)", growth, RSS_GROWTH_LIMIT_MB, "MB", True),
        target(
            "|median step, last tenth / first tenth - 1|", 100.0 * abs(drift), 100 * STEP_TIME_DRIFT_LIMIT, "%", True
        ),
    ]
    return {
        "name": "soak",
        "title": f"soak: {steps} lockstep steps (dt {DT} s, lemniscate), one process graph",
        "columns": COLUMNS,
        "rows": rows,
        "targets": targets,
        "notes": [
            f"RSS before the timed steps {baseline:.1f} MB (after {WARMUP_STEPS} warm-up steps and "
            "gc.freeze()); growth at the end, after gc.collect(): "
            f"{growth:+.2f} MB; step medians: first tenth {first:.1f} us, last tenth {last:.1f} us "
            f"({100 * drift:+.1f} %); {rows[-1]['wall_s']:.0f} s wall, load average {os.getloadavg()[0]:.2f}.",
        ],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.soak", description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=STEPS, help="lockstep steps timed (default %(default)s)")
    arguments = parser.parse_args(argv)
    if arguments.steps < SAMPLES * 10:
        parser.error(f"--steps must be at least {SAMPLES * 10}")
    print(render(run(arguments.steps)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
