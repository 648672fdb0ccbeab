"""Run every benchmark, print the report and write results/bench.json.

    python -m benchmarks [--output results/bench.json] [name ...]

Names: control_cycle, lockstep_graph, lockstep_processes, realtime_jitter, inverse_kinematics,
sim_step, realtime_loop_1khz, bag_record_throughput, bag_replay_timing, planning, time_optimal,
fuzz_ros, acrobot_realtime, message_codecs, executor_loops, force_cycle, many_robots, soak,
path_planner (default: all). Long ones: the 1 kHz loop records 60 s twice (its bare rclpy floor,
then ours; about 3 min), the acrobot 60 s, the two bag benchmarks about 35 s together, planning
about 6 min, fuzz_ros about 1 min, executor_loops about 2 min, lockstep_processes about 3 min,
the soak's million lockstep steps 5-10 min,
many_robots' sweep of N = 1, 2, 4, ... in both modes about 30 s per N plus the start-up,
path_planner a few seconds.
The figures are speeds on this machine at this moment: the report records the load
average, since other processes on the machine slow every figure down.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import benchmarks
from benchmarks import (
    acrobot_realtime,
    bag_record_throughput,
    bag_replay_timing,
    control_cycle,
    executor_loops,
    force_cycle,
    fuzz_ros,
    inverse_kinematics,
    lockstep_graph,
    lockstep_processes,
    many_robots,
    message_codecs,
    path_planner,
    planning,
    realtime_jitter,
    realtime_loop_1khz,
    sim_step,
    soak,
    time_optimal,
)
from benchmarks.report import machine, render, write_json

BENCHMARKS = {
    "control_cycle": control_cycle,
    "lockstep_graph": lockstep_graph,
    "lockstep_processes": lockstep_processes,
    "realtime_jitter": realtime_jitter,
    "inverse_kinematics": inverse_kinematics,
    "sim_step": sim_step,
    "realtime_loop_1khz": realtime_loop_1khz,
    "bag_record_throughput": bag_record_throughput,
    "bag_replay_timing": bag_replay_timing,
    "planning": planning,
    "time_optimal": time_optimal,
    "fuzz_ros": fuzz_ros,
    "acrobot_realtime": acrobot_realtime,
    "message_codecs": message_codecs,
    "executor_loops": executor_loops,
    "force_cycle": force_cycle,
    "many_robots": many_robots,
    "soak": soak,
    "path_planner": path_planner,
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help=f"benchmarks to run, among {', '.join(BENCHMARKS)} (default: all)")
    parser.add_argument("--output", type=Path, default=Path("results/bench.json"), help="the JSON file written")
    arguments = parser.parse_args(argv)
    names = arguments.names or list(BENCHMARKS)
    unknown = [name for name in names if name not in BENCHMARKS]
    if unknown:
        parser.error(f"unknown benchmark(s) {', '.join(unknown)}; there are {', '.join(BENCHMARKS)}")
    context = machine()
    context["ros_domain_id"] = benchmarks.DOMAIN_ID
    print(
        f"benchmarks on {context['cpus']} CPUs, load average {context['load_average_1min']:.2f}, "
        f"commit {context['git_commit'] or '?'}, ROS_DOMAIN_ID {benchmarks.DOMAIN_ID}"
    )
    if context["load_average_1min"] > 0.5:
        print("  (the machine is busy: other processes slow these figures down)")
    print()
    results: dict[str, object] = {"machine": context, "benchmarks": {}}
    targets = []
    for name in names:
        started = time.monotonic()
        section = BENCHMARKS[name].run()
        section["duration_s"] = time.monotonic() - started
        results["benchmarks"][name] = section
        targets += section.get("targets", [])
        print(render(section))
        if name == "lockstep_graph":
            print()
            print(lockstep_graph.render_details(section))
        print(f"  ({section['duration_s']:.1f} s)")
        print()
    context["load_average_1min_after"] = os.getloadavg()[0]
    met = sum(t["met"] for t in targets)
    print(f"targets met: {met} of {len(targets)}")
    write_json(arguments.output, results)
    print(f"wrote {arguments.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
