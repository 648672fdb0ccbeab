"""path_planner's work per goal, without ROS: OMPL's query, the spline check (and its inserted
midpoints) and toppra, as `TrajectoryPlanner.plan` times them (the node calls the same).

Two scenes: the two-link arm in the notes' world (the disc r = 0.5 at (-1, 1), margin 0.01 m,
the node's defaults otherwise) and the KR5 in kr5_table (the table and the box, margin 0.02 m),
each with GOALS goals from the robot's initial configuration: configurations uniform within
the joint limits (seed fixed) that the planner accepts as goals (limits, clearance). The
limits of the time law are the node's defaults: the URDF's velocities and effort limits.

Run alone: python -m benchmarks.path_planner [goals]
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

import benchmarks  # noqa: F401 - isolates ROS before anything starts it
from benchmarks.report import render
from control_core.model.robot_model import RobotModel
from control_core.planning.collision import CollisionChecker
from control_core.planning.planner import JointSpacePlanner
from control_core.planning.trajectory_planning import TrajectoryPlanner
from control_core.references.time_optimal import TimeOptimalParametrization
from control_core.world.description import shipped_world

GOALS = 20
SEED = 20261217
PLANNER = "RRTConnect"
#: (label, robot, world, margin [m], OMPL time limit [s])
SCENES = [
    ("two-link, two_link_notes", "two_link_planar", "two_link_notes", 0.01, 1.0),
    ("KR5, kr5_table", "kuka_kr5", "kr5_table", 0.02, 5.0),
]
COLUMNS = [
    ("label", "scene"),
    ("solved", "solved"),
    ("plan_ms", "OMPL median ms"),
    ("check_ms", "spline check median ms"),
    ("toppra_ms", "toppra median ms"),
    ("total_ms", "total median ms"),
    ("total_p90_ms", "total p90 ms"),
    ("inserted", "midpoints inserted (mean)"),
    ("duration_s", "T median s"),
]


def free_goals(planner: JointSpacePlanner, count: int, rng: np.random.Generator) -> list[np.ndarray]:
    """`count` configurations uniform within the limits that the planner accepts as goals."""
    robot, goals = planner.checker.robot, []
    while len(goals) < count:
        q = rng.uniform(robot.lower, robot.upper)
        if not planner.problem_with(q, "goal"):
            goals.append(q)
    return goals


def scene_row(label: str, robot_name: str, world: str, margin: float, time_limit: float, goals: int) -> dict:
    robot = RobotModel.shipped(robot_name)
    planner = JointSpacePlanner(CollisionChecker(robot, shipped_world(world), margin), PLANNER, seed=SEED)
    trajectory_planner = TrajectoryPlanner(planner, TimeOptimalParametrization(robot))
    rng = np.random.default_rng(SEED)
    results = [
        trajectory_planner.plan(robot.initial_positions, goal, time_limit) for goal in free_goals(planner, goals, rng)
    ]
    solved = [r for r in results if r.success]
    total = [1e3 * (r.planning_time + r.check_time + r.parametrization_time) for r in solved]
    return {
        "label": label,
        "solved": f"{len(solved)}/{len(results)}",
        "plan_ms": float(np.median([1e3 * r.planning_time for r in solved])),
        "check_ms": float(np.median([1e3 * r.check_time for r in solved])),
        "toppra_ms": float(np.median([1e3 * r.parametrization_time for r in solved])),
        "total_ms": float(np.median(total)),
        "total_p90_ms": float(np.percentile(total, 90)),
        "inserted": float(np.mean([r.inserted_waypoints for r in solved])),
        "duration_s": float(np.median([r.trajectory.duration for r in solved])),
        "failures": sorted({r.reason.split(" (")[0] for r in results if not r.success}),
    }


def run(goals: int = GOALS) -> dict[str, Any]:
    rows = [scene_row(*scene, goals) for scene in SCENES]
    notes = [
        f"{goals} free goals per scene from the initial configuration (seed {SEED}), {PLANNER}; times of solved goals.",
    ]
    notes += [f"{row['label']}: unsolved because {', '.join(row['failures'])}" for row in rows if row["failures"]]
    return {
        "name": "path_planner",
        "title": "path_planner per goal: OMPL + spline check + toppra",
        "columns": COLUMNS,
        "rows": rows,
        "notes": notes,
    }


def main() -> int:
    print(render(run(int(sys.argv[1]) if len(sys.argv) > 1 else GOALS)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
