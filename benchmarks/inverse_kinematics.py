"""Inverse kinematics on the KR5: solve time, iterations and success over random reachable poses.

The poses are the forward kinematics of tool0 at random q uniform within the joint limits; each
is solved from the robot's start configuration, as the sim's pose interface solves from its
current q. Each solve is timed alone with perf_counter_ns, the garbage collector off.

The first row is control_core.inverse_kinematics as built. The others solve the same poses with
one choice changed (the control function F, its linear zone w_tol, the step, the doubled
rate of the axis terms, the damping eps), which is what the defaults were chosen from.

Run alone: python -m benchmarks.inverse_kinematics
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

import benchmarks  # noqa: F401 - isolates ROS before anything starts it
from benchmarks.report import collector_off, render, target
from control_core import inverse_kinematics
from control_core.control.control_functions import ControlFunction, LinearControl, SaturatedLinearControl
from control_core.control.control_law import KinematicControlLaw
from control_core.inverse_kinematics import InverseKinematics
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference

POSES = 200
SEED = 20261214
SOLVER_SEED = 1
TARGET_SUCCESS_PERCENT = 99.0
TARGET_MEDIAN_MS = 5.0

COLUMNS = [
    ("label", "solver (200 random reachable KR5 poses)"),
    ("success_percent", "solved %"),
    ("seed_success_percent", "no restart %"),
    ("median_iterations", "median iter"),
    ("mean_restarts", "mean restarts"),
    ("median_ms", "median ms"),
    ("p90_ms", "p90 ms"),
    ("max_ms", "max ms"),
]


def random_poses(robot: RobotModel, frame: str, count: int = POSES, seed: int = SEED) -> list[PoseReference]:
    """FK of `frame` at count configurations uniform within the joint limits."""
    kinematics, frame_id = Kinematics(robot), robot.frame_id(frame)
    poses = []
    for q in np.random.default_rng(seed).uniform(robot.lower, robot.upper, size=(count, robot.nq)):
        kinematics.update(q)
        placement = kinematics.placement(frame_id)
        poses.append(PoseReference(placement.translation.copy(), placement.rotation.copy()))
    return poses


def measure(label: str, solver: InverseKinematics, poses: list[PoseReference]) -> dict[str, Any]:
    """Solve every pose from the robot's start configuration; the row of figures."""
    seed_positions = solver.robot.initial_positions
    solver.solve(poses[0], seed_positions)  # warm-up
    results, times = [], np.empty(len(poses), dtype=np.int64)
    clock = time.perf_counter_ns
    with collector_off():
        for index, pose in enumerate(poses):
            start = clock()
            results.append(solver.solve(pose, seed_positions))
            times[index] = clock() - start
    milliseconds = times / 1e6
    return {
        "label": label,
        "success_percent": 100.0 * sum(r.success for r in results) / len(results),
        "seed_success_percent": 100.0 * sum(r.success and r.restarts == 0 for r in results) / len(results),
        "median_iterations": float(np.median([r.iterations for r in results])),
        "mean_restarts": float(np.mean([r.restarts for r in results])),
        "median_ms": float(np.median(milliseconds)),
        "p90_ms": float(np.percentile(milliseconds, 90)),
        "max_ms": float(milliseconds.max()),
    }


def with_law(
    solver: InverseKinematics, control_function: ControlFunction, damping: float = inverse_kinematics.DAMPING
) -> InverseKinematics:
    """The solver with another F or eps on the same full-pose task."""
    solver.law = KinematicControlLaw(solver.law.task, control_function, damping)
    return solver


def run() -> dict[str, Any]:
    robot = RobotModel.shipped("kuka_kr5")
    poses = random_poses(robot, "tool0")
    zone, gain = inverse_kinematics.LINEAR_ZONE, inverse_kinematics.GAIN
    doubled = np.array([1.0, 1.0, 1.0, *[inverse_kinematics.AXIS_RATE] * 3])

    def solver(**arguments: Any) -> InverseKinematics:
        return InverseKinematics(robot, "tool0", seed=SOLVER_SEED, **arguments)

    default = solver()
    ours = measure(
        f"ours: saturated-linear F, w_tol {zone}, K h {gain * default.step:g}, axis rate x2, "
        f"eps {inverse_kinematics.DAMPING:g}",
        default,
        poses,
    )
    rows = [
        ours,
        measure("  linear F = -K r (same K, no saturation)", with_law(solver(), LinearControl(gain * doubled)), poses),
        measure(
            "  saturated, w_tol 0.1",
            with_law(solver(), SaturatedLinearControl(gain * 0.1 * doubled, 0.1)),
            poses,
        ),
        measure("  saturated, K h 1 (step 0.1 s)", solver(step=0.1), poses),
        measure(
            "  axis terms at the position rate (x1)",
            with_law(solver(), SaturatedLinearControl(gain * zone, zone)),
            poses,
        ),
        measure(
            "  eps 1e-6",
            with_law(solver(), SaturatedLinearControl(gain * zone * doubled, zone), 1e-6),
            poses,
        ),
        measure(
            "  eps 1e-3 (the controller's), 2 restarts",
            with_law(solver(restarts=2), SaturatedLinearControl(gain * zone * doubled, zone), 1e-3),
            poses,
        ),
    ]
    notes = [
        f"{POSES} poses: FK of tool0 at q uniform within the joint limits (seed {SEED}), each solved from the "
        f"KR5's start configuration {robot.initial_positions.tolist()}; tolerances 1e-4 m, 1e-3 rad; solver seed "
        f"{SOLVER_SEED}; gc off while timing.",
        "Rows below the first change one choice each; 'no restart' is solved by the attempt from the seed alone.",
    ]
    return {
        "name": "inverse_kinematics",
        "title": "inverse kinematics: KR5 full pose, the kinematic controller run on the model",
        "columns": COLUMNS,
        "rows": rows,
        "targets": [
            target("solved, of random reachable poses", ours["success_percent"], TARGET_SUCCESS_PERCENT, "%", False),
            target("solve time, median", ours["median_ms"], TARGET_MEDIAN_MS, "ms", at_most=True),
        ],
        "notes": notes,
    }


def main() -> int:
    print(render(run()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
