"""Time-optimal parametrization of KR5 paths: toppra's time, and the duration it reaches against
the fastest constant-speed parametrization of the same path.

PATHS random paths of WAYPOINTS configurations each (uniform within the joint limits, seed
fixed), a cubic spline through them; limits: the URDF's velocities and peak torques and
ACCELERATION rad/s^2 per joint. The constant-speed law runs the whole path at the largest
s' = c that every limit allows with s'' = 0 (velocity |f'| c <= qd_max, acceleration
|f''| c^2 <= qdd_max, torque |(H f'' + C(f, f') f') c^2 + G| <= tau_max on the same grid), so
T_const = 1 / c; it ignores the starts and stops, which only favours it.

Run alone: python -m benchmarks.time_optimal
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import pinocchio as pin

import benchmarks  # noqa: F401 - isolates ROS before anything starts it
from benchmarks.report import collector_off, render
from control_core.model.robot_model import RobotModel
from control_core.references.time_optimal import ParametrizationError, TimeOptimalParametrization

PATHS = 20
WAYPOINTS = 10
ACCELERATION = 20.0
SEED = 20261217
COLUMNS = [
    ("label", "KR5, 10-waypoint paths"),
    ("count", "paths"),
    ("median_ms", "median ms"),
    ("p90_ms", "p90 ms"),
    ("median_duration_s", "T median s"),
    ("median_constant_speed_s", "T const median s"),
    ("median_ratio", "T / T const median"),
    ("max_ratio", "T / T const max"),
]


def constant_speed_duration(problem: TimeOptimalParametrization, path, grid: np.ndarray) -> float:
    """1 / c for the largest c = s' every limit allows at s'' = 0 on the grid."""
    model, data = problem.dynamics.model, problem.dynamics.data
    q, dq, ddq = path(grid), path(grid, 1), path(grid, 2)
    zero = np.zeros(q.shape[1])
    gravity = np.array([pin.rnea(model, data, a, zero, zero) for a in q])
    quadratic = np.array([pin.rnea(model, data, a, b, c) for a, b, c in zip(q, dq, ddq, strict=True)]) - gravity
    with np.errstate(divide="ignore"):
        bounds = [
            (problem.velocity_limit / np.abs(dq)) ** 2,
            problem.acceleration_limit / np.abs(ddq),
            # |quadratic b + gravity| <= tau: b <= (tau - sign(quadratic) gravity) / |quadratic|
            (problem.torque_limit - np.sign(quadratic) * gravity) / np.abs(quadratic),
        ]
    squared_speed = min(float(np.min(bound)) for bound in bounds)
    return 1.0 / np.sqrt(squared_speed)


def run() -> dict[str, Any]:
    robot = RobotModel.shipped("kuka_kr5")
    problem = TimeOptimalParametrization(robot, acceleration_limit=np.full(robot.nq, ACCELERATION))
    rng = np.random.default_rng(SEED)
    times, durations, constant, infeasible = [], [], [], 0
    problem.parametrize(rng.uniform(robot.lower, robot.upper, (WAYPOINTS, robot.nq)))  # warm-up
    for _ in range(PATHS):
        waypoints = rng.uniform(robot.lower, robot.upper, (WAYPOINTS, robot.nq))
        with collector_off():
            started = time.perf_counter()
            try:
                trajectory = problem.parametrize(waypoints)
            except ParametrizationError:
                infeasible += 1
                continue
            times.append((time.perf_counter() - started) * 1e3)
        durations.append(trajectory.duration)
        constant.append(constant_speed_duration(problem, trajectory.path, trajectory.grid))
    ratios = np.array(durations) / np.array(constant)
    row = {
        "label": f"v, a {ACCELERATION:g} rad/s^2, torque; {problem.grid_intervals} grid intervals",
        "count": len(times),
        "median_ms": float(np.median(times)),
        "p90_ms": float(np.percentile(times, 90)),
        "median_duration_s": float(np.median(durations)),
        "median_constant_speed_s": float(np.median(constant)),
        "median_ratio": float(np.median(ratios)),
        "max_ratio": float(np.max(ratios)),
    }
    notes = [
        f"{PATHS} paths of {WAYPOINTS} waypoints uniform within the KR5's limits (seed {SEED}); "
        f"{infeasible} had no feasible parametrization.",
        "T const: the fastest constant path speed within the same limits (its starts and stops ignored).",
    ]
    return {
        "name": "time_optimal",
        "title": "time-optimal parametrization (toppra): time per path, duration against constant speed",
        "columns": COLUMNS,
        "rows": [row],
        "notes": notes,
    }


def main() -> int:
    print(render(run()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
