"""OMPL planning of the two-link arm around the notes' obstacle, against a ground truth: the
C-space on a 0.5 deg grid from the closed-form clearance, its connected regions by flood fill
(wrapping along continuous joints). Every pair the grid connects is solved within the 1 s time
limit, every pair it does not is reported as no path, and every returned path keeps the margin
when checked in closed form at 0.1 deg steps. (The full 200 pairs per planner: benchmarks/planning.py.)"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from control_core.model.robot_model import RobotModel
from control_core.model.two_link import TwoLinkArm
from control_core.planning.collision import CollisionChecker
from control_core.planning.cspace_grid import GridCSpace, connected_regions
from control_core.planning.planner import PLANNERS, JointSpacePlanner, PlanningError
from control_core.world.description import shipped_world
from graph_tools.examples import example1_goal_positions

CENTRE = np.array([-1.0, 1.0])
LINK_RADIUS, MASS_RADIUS = 0.04, 0.08
MARGIN = 0.01
GRID_STEP = math.radians(0.5)
CHECK_STEP = math.radians(0.1)
TIME_LIMIT = 1.0
SEED = 20261217
WORLDS = {0.5: "two_link_notes", 0.4: "two_link_notes_r04"}


def ground_truth(radius: float, padding: float, wraps: tuple[bool, bool]) -> GridCSpace:
    """The grid C-space of the two-link arm and the notes' disc, with the planner's free-space rule."""

    def clearance(q: np.ndarray) -> np.ndarray:
        return TwoLinkArm().circle_clearance(q, CENTRE, radius, LINK_RADIUS, MASS_RADIUS)

    return GridCSpace(clearance, [-math.pi] * 2, [math.pi] * 2, GRID_STEP, wraps, MARGIN + padding)


@pytest.fixture(scope="module")
def two_link():
    return RobotModel.shipped("two_link_planar")


def _check_answers(planner, truth, pairs, connected):
    solved, failures = 0, []
    for start, goal in pairs:
        result = planner.plan(start, goal, TIME_LIMIT)
        if result.success:
            assert connected, f"{planner.name} found a path the grid says does not exist: {start} -> {goal}"
            assert np.allclose(result.path[0], start) and np.allclose(
                (result.path[-1] - goal + math.pi) % (2 * math.pi) - math.pi, 0.0, atol=1e-9
            )
            clearance = truth.smallest_clearance_along(result.path, CHECK_STEP)
            assert clearance >= MARGIN, f"{planner.name}: path comes {clearance:.4g} m from the obstacle"
            solved += 1
        else:
            assert result.path.shape == (0, 2) and result.reason
            failures.append(result.reason)
    return solved, failures


@pytest.mark.parametrize("radius", [0.5, 0.4])
@pytest.mark.parametrize("name", list(PLANNERS))
def test_every_connected_pair_is_solved_with_a_path_that_keeps_the_margin(two_link, name, radius):
    """On the notes' torus: both joints wrap."""
    checker = CollisionChecker(two_link, shipped_world(WORLDS[radius]), margin=MARGIN)
    planner = JointSpacePlanner(checker, name, continuous_joints=two_link.joint_names, seed=SEED)
    truth = ground_truth(radius, planner.padding, (True, True))
    pairs = truth.random_pairs(10, True, np.random.default_rng(SEED))
    solved, failures = _check_answers(planner, truth, pairs, connected=True)
    assert solved >= 0.99 * len(pairs), f"{name} solved {solved} of {len(pairs)}: {failures}"


@pytest.mark.parametrize("name", list(PLANNERS))
def test_bounded_joints_pairs_in_separate_regions_get_no_path(two_link, name):
    """With the joints bounded to [-pi, pi] (no wrap) the r = 0.5 C-space falls into three regions."""
    checker = CollisionChecker(two_link, shipped_world("two_link_notes"), margin=MARGIN)
    planner = JointSpacePlanner(checker, name, seed=SEED)  # bounded: the joints' limits
    truth = ground_truth(0.5, planner.padding, (False, False))
    assert truth.labels.max() == 3
    rng = np.random.default_rng(SEED + 1)
    solved, _ = _check_answers(planner, truth, truth.random_pairs(3, True, rng), connected=True)
    assert solved == 3
    solved, reasons = _check_answers(planner, truth, truth.random_pairs(1, False, rng), connected=False)
    assert solved == 0 and reasons[0].startswith(f"no path found within {TIME_LIMIT:g} s"), reasons


def test_the_prm_roadmap_is_reused_across_queries(two_link):
    checker = CollisionChecker(two_link, shipped_world("two_link_notes"), margin=MARGIN)
    planner = JointSpacePlanner(checker, "PRM", continuous_joints=two_link.joint_names, seed=SEED)
    truth = ground_truth(0.5, planner.padding, (True, True))
    grown = planner.grow_roadmap(0.2)
    assert grown == len(planner.graph().vertices) > 0
    (first_start, first_goal), (second_start, second_goal) = truth.random_pairs(2, True, np.random.default_rng(3))
    assert planner.plan(first_start, first_goal).success
    first = planner.graph().vertices
    assert len(first) >= grown
    assert planner.plan(second_start, second_goal).success
    second = planner.graph().vertices
    assert len(second) >= len(first) and all(np.any(np.all(second == v, axis=1)) for v in first)


@pytest.mark.parametrize(
    ("start", "goal", "reason"),
    [
        ([0.0, 0.0], [math.pi / 2, math.pi / 2], "the goal is in collision: link_2"),
        ([0.0, float("nan")], [1.0, 0.0], "the start is not finite"),
        ([0.0, 0.0, 0.0], [1.0, 0.0], "the start has 3 values, robot 'two_link_planar' has 2 joints"),
    ],
)
def test_bad_queries_are_refused_with_the_reason(two_link, start, goal, reason):
    checker = CollisionChecker(two_link, shipped_world("two_link_notes"), margin=MARGIN)
    result = JointSpacePlanner(checker, "RRTConnect").plan(np.array(start), np.array(goal))
    assert not result.success and result.reason.startswith(reason), result.reason


def test_limits_of_bounded_joints_and_bad_setups_are_refused(two_link):
    checker = CollisionChecker(two_link, shipped_world("two_link_notes"), margin=MARGIN)
    planner = JointSpacePlanner(checker, "RRT", continuous_joints=["joint_2"])
    result = planner.plan(np.array([3.5, 0.0]), np.array([0.0, 0.0]))
    assert result.reason == "the start is outside the joint limits: joint_1 = 3.5"
    with pytest.raises(PlanningError, match="unknown planner 'AStar'; the planners are PRM, RRT"):
        JointSpacePlanner(checker, "AStar")
    with pytest.raises(PlanningError, match="has no joint"):
        JointSpacePlanner(checker, "RRT", continuous_joints=["elbow"])
    with pytest.raises(PlanningError, match="only PRM keeps a roadmap to grow, this planner is RRT"):
        planner.grow_roadmap(0.1)


def test_regions_join_across_a_wrapping_axis():
    """A wall across the middle of axis 0 splits a bounded grid in two; wrapping axis 0 joins the halves."""
    free = np.ones((8, 5), dtype=bool)
    free[4, :] = False
    assert connected_regions(free, (False, False)).max() == 2
    assert connected_regions(free, (True, False)).max() == 1
    assert connected_regions(free, (False, True)).max() == 2
    assert set(np.unique(connected_regions(free, (True, True)))) == {0, 1}


def test_the_kr5_plans_around_the_box_on_the_table():
    robot = RobotModel.shipped("kuka_kr5")
    checker = CollisionChecker(robot, shipped_world("kr5_table"), margin=0.02)
    start, goal = robot.initial_positions, example1_goal_positions(robot)
    planner = JointSpacePlanner(checker, "RRTConnect", seed=SEED)
    assert not checker.motion_is_free(start, goal, planner.resolution), "the straight motion must hit the box"
    result = planner.plan(start, goal, 2.0)
    assert result.success, result.reason
    path = result.path
    assert np.all((path >= robot.lower) & (path <= robot.upper))
    dense = []
    for a, b in itertools.pairwise(path):
        count = max(1, math.ceil(np.max(np.abs(b - a)) / CHECK_STEP))
        dense += list(a + np.linspace(0.0, 1.0, count + 1)[:, None] * (b - a))
    clearance = min(checker.clearance(q) for q in dense[::2])
    assert clearance >= checker.margin, f"the path comes {clearance:.4g} m from the table or the box"
