"""Planning on the two-link arm around the notes' obstacle: success against the grid ground
truth and planning time per planner.

For each world (r = 0.5 and 0.4 at (-1, 1) with both joints wrapping: the notes' torus; and
r = 0.5 with the joints bounded by their limits [-pi, pi], the planner's default),
200 random start/goal pairs free with the planner's margin + edge padding (seed fixed) are
given to each planner with a 1 s time limit. The ground truth is the 0.5 deg grid's flood fill
of the closed-form clearance: 'solved %' counts the pairs it connects that the planner solved;
'false paths' counts paths between pairs it does not connect or paths coming closer than the
margin (checked in closed form at 0.1 deg steps): it must be 0. Times are wall times of
whole queries (simplification and the final check included) on solved pairs.

The KR5 scene: from the start configuration to Example 1's goal (by IK) in kr5_table, where
the straight motion hits the box on the table; the same query KR5_QUERIES times per planner
(PRM keeps its roadmap between them), margin 0.02 m, time limit KR5_TIME_LIMIT; a path is
false if coal's clearance, sampled at 0.1 deg joint steps, comes below the margin.

Run alone: python -m benchmarks.planning
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

import benchmarks  # noqa: F401 - isolates ROS before anything starts it
from benchmarks.report import render, target
from control_core.model.robot_model import RobotModel
from control_core.model.two_link import TwoLinkArm
from control_core.planning.collision import CollisionChecker
from control_core.planning.cspace_grid import GridCSpace
from control_core.planning.planner import PLANNERS, JointSpacePlanner
from control_core.world.description import shipped_world
from graph_tools.examples import example1_goal_positions

PAIRS = 200
SEED = 20261217
MARGIN = 0.01
TIME_LIMIT = 1.0
GRID_STEP = math.radians(0.5)
CHECK_STEP = math.radians(0.1)
TARGET_SOLVED_PERCENT = 99.0
KR5_QUERIES = 20
KR5_MARGIN = 0.02
KR5_TIME_LIMIT = 2.0
#: (label, world, disc radius [m], joints wrap)
CASES = [
    ("r 0.5, wrapping", "two_link_notes", 0.5, True),
    ("r 0.4, wrapping", "two_link_notes_r04", 0.4, True),
    ("r 0.5, bounded", "two_link_notes", 0.5, False),
]
COLUMNS = [
    ("label", "world, planner"),
    ("connected", "connected"),
    ("solved_percent", "solved %"),
    ("no_path", "no path"),
    ("false_paths", "false paths"),
    ("median_ms", "median ms"),
    ("p90_ms", "p90 ms"),
    ("max_ms", "max ms"),
]


def ground_truth(radius: float, required: float, wraps: bool) -> GridCSpace:
    arm = TwoLinkArm()

    def clearance(q: np.ndarray) -> np.ndarray:
        return arm.circle_clearance(q, np.array([-1.0, 1.0]), radius, 0.04, 0.08)  # the URDF's rod and balls

    return GridCSpace(clearance, [-math.pi] * 2, [math.pi] * 2, GRID_STEP, [wraps] * 2, required)


def random_pairs(truth: GridCSpace, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray, bool]]:
    """PAIRS pairs of free configurations uniform on the grid's bounds, with whether the grid connects them."""
    pairs = []
    while len(pairs) < PAIRS:
        start, goal = rng.uniform(-math.pi, math.pi, (2, 2))
        a, b = truth.region(start), truth.region(goal)
        if a and b:
            pairs.append((start, goal, a == b))
    return pairs


def measure(label: str, planner: JointSpacePlanner, truth: GridCSpace, pairs: list) -> dict[str, Any]:
    times, solved, connected, no_path, false_paths = [], 0, 0, 0, 0
    for start, goal, joined in pairs:
        result = planner.plan(start, goal, TIME_LIMIT)
        connected += joined
        if not result.success:
            no_path += 1
            continue
        if not joined or truth.smallest_clearance_along(result.path, CHECK_STEP) < MARGIN:
            false_paths += 1
            continue
        solved += 1
        times.append(result.planning_time * 1e3)
    return {
        "label": label,
        "connected": connected,
        "solved_percent": 100.0 * solved / max(connected, 1),
        "no_path": no_path,
        "false_paths": false_paths,
        "median_ms": float(np.median(times)) if times else math.nan,
        "p90_ms": float(np.percentile(times, 90)) if times else math.nan,
        "max_ms": float(np.max(times)) if times else math.nan,
    }


def measure_kr5(name: str) -> dict[str, Any]:
    robot = RobotModel.shipped("kuka_kr5")
    checker = CollisionChecker(robot, shipped_world("kr5_table"), margin=KR5_MARGIN)
    planner = JointSpacePlanner(checker, name, seed=SEED)
    start, goal = robot.initial_positions, example1_goal_positions(robot)
    times, solved, no_path, false_paths = [], 0, 0, 0
    for _ in range(KR5_QUERIES):
        result = planner.plan(start, goal, KR5_TIME_LIMIT)
        if not result.success:
            no_path += 1
            continue
        dense = [
            a + t * (b - a)
            for a, b in itertools.pairwise(result.path)
            for t in np.linspace(0.0, 1.0, max(1, math.ceil(np.max(np.abs(b - a)) / CHECK_STEP)) + 1)
        ]
        if min(checker.clearance(q) for q in dense) < KR5_MARGIN:
            false_paths += 1
            continue
        solved += 1
        times.append(result.planning_time * 1e3)
    return {
        "label": f"KR5 table + box, {name}",
        "connected": KR5_QUERIES,
        "solved_percent": 100.0 * solved / KR5_QUERIES,
        "no_path": no_path,
        "false_paths": false_paths,
        "median_ms": float(np.median(times)) if times else math.nan,
        "p90_ms": float(np.percentile(times, 90)) if times else math.nan,
        "max_ms": float(np.max(times)) if times else math.nan,
    }


def run() -> dict[str, Any]:
    robot = RobotModel.shipped("two_link_planar")
    rows, targets = [], []
    for case_label, world, radius, wraps in CASES:
        checker = CollisionChecker(robot, shipped_world(world), margin=MARGIN)
        truth, pairs = None, []
        for name in PLANNERS:
            continuous = robot.joint_names if wraps else ()
            planner = JointSpacePlanner(checker, name, continuous_joints=continuous, seed=SEED)
            if truth is None:
                truth = ground_truth(radius, MARGIN + planner.padding, wraps)
                pairs = random_pairs(truth, np.random.default_rng(SEED))
            row = measure(f"{case_label}, {name}", planner, truth, pairs)
            rows.append(row)
            targets.append(
                target(
                    f"{row['label']}: connected pairs solved", row["solved_percent"], TARGET_SOLVED_PERCENT, "%", False
                )
            )
            targets.append(target(f"{row['label']}: false paths", float(row["false_paths"]), 0.0, "", True))
    for name in PLANNERS:
        row = measure_kr5(name)
        rows.append(row)
        targets.append(target(f"{row['label']}: false paths", float(row["false_paths"]), 0.0, "", True))
    notes = [
        f"{PAIRS} pairs per world (seed {SEED}), margin {MARGIN} m, edge resolution 0.25 deg, time limit "
        f"{TIME_LIMIT:g} s; ground truth: 0.5 deg grid flood fill of the closed-form clearance.",
        "An unconnected pair costs the whole time limit: a sampling planner cannot prove there is no path.",
    ]
    return {
        "name": "planning",
        "title": "planning: two-link arm around the notes' obstacle, OMPL planners against the grid ground truth",
        "columns": COLUMNS,
        "rows": rows,
        "targets": targets,
        "notes": notes,
    }


def main() -> int:
    print(render(run()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
