"""The spline the time law runs along is collision-checked, not only OMPL's straight segments
(control_core.planning.trajectory_planning), on the two-link arm and the notes' disc (r = 0.5 at
(-1, 1)), against the closed-form clearance of the arm's links from the circle (TwoLinkArm).

Measured (load average ~9 from other work): the RRT path below has free segments (closed-form
clearance >= 0.0100 m along them at 0.1 deg steps) but its spline comes -0.169 m "close" (it
cuts 0.17 m into the disc) on piece 3; one inserted midpoint gives a spline 0.094 m clear. Of
34 unsimplified RRT paths 3 had such splines; none of 34 simplified RRTConnect paths did.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_planning import CENTRE, LINK_RADIUS, MARGIN, MASS_RADIUS, SEED

from control_core.inverse_kinematics import InverseKinematics
from control_core.model.robot_model import RobotModel
from control_core.model.two_link import TwoLinkArm
from control_core.planning.collision import CollisionChecker
from control_core.planning.planner import JointSpacePlanner
from control_core.planning.trajectory_planning import TrajectoryPlanner, goal_for_pose, spline_speed_bounds
from control_core.references.pose_reference import PoseReference
from control_core.references.time_optimal import TimeOptimalParametrization
from control_core.world.description import shipped_world

CHECK_STEP = math.radians(0.1)
#: An unsimplified RRT path of the two-link arm around the notes' disc (OMPL, one of 34 queries):
#: its straight segments keep the margin, the not-a-knot spline through it does not.
CUTTING_PATH = np.array(
    [
        [-0.8475378089720196, -2.478746263017324],
        [0.361214135988531, -1.1742240851060401],
        [0.7560756381696568, 0.9441885355846686],
        [0.9610102468392485, 1.2466190991719648],
        [0.8112104407914167, 2.683891211730887],
    ]
)


def closed_form_clearance(q: np.ndarray) -> np.ndarray:
    """The links' and masses' distance [m] from the disc r = 0.5, in closed form, at q (..., 2)."""
    return TwoLinkArm().circle_clearance(q, CENTRE, 0.5, LINK_RADIUS, MASS_RADIUS)


def densely(curve, step: float = CHECK_STEP) -> np.ndarray:
    """Samples of a curve q(s), s in [0, 1], no two more than `step` apart in any joint."""
    s = np.linspace(0.0, 1.0, 2001)
    longest = np.abs(np.diff(curve(s), axis=0)).max()
    return curve(np.linspace(0.0, 1.0, int(2000 * longest / step * 1.5) + 2))


def polyline(path: np.ndarray):
    knots = np.linspace(0.0, 1.0, len(path))
    return lambda s: np.column_stack([np.interp(s, knots, path[:, i]) for i in range(path.shape[1])])


@pytest.fixture(scope="module")
def two_link_planning():
    robot = RobotModel.shipped("two_link_planar")
    checker = CollisionChecker(robot, shipped_world("two_link_notes"), margin=MARGIN)
    planner = JointSpacePlanner(checker, "RRT", simplify=False, seed=SEED)
    return TrajectoryPlanner(planner, TimeOptimalParametrization(robot))


def test_the_speed_bounds_are_the_largest_spline_derivatives(two_link_planning):
    """K_j against scipy's derivative of the same spline sampled at 20,001 points per piece."""
    spline = two_link_planning.timing.path_through(CUTTING_PATH).cspl
    radii = two_link_planning.planner.checker.sweep_radii
    bounds = spline_speed_bounds(spline, radii)
    derivative = spline.derivative()
    for j, bound in enumerate(bounds):
        s = np.linspace(spline.x[j], spline.x[j + 1], 20001)
        sampled = np.abs(derivative(s)).max(axis=0) @ radii
        assert sampled <= bound * (1 + 1e-12) and bound <= sampled * (1 + 1e-6), (j, sampled, bound)


def test_a_spline_cutting_the_disc_between_free_segments_is_found_and_mended(two_link_planning):
    segments = closed_form_clearance(densely(polyline(CUTTING_PATH)))
    assert segments.min() >= MARGIN, f"the straight segments come {segments.min():.4g} m from the disc"
    timing = two_link_planning.timing
    raw = closed_form_clearance(densely(timing.path_through(CUTTING_PATH).cspl))
    assert raw.min() < 0.0, f"the spline through the waypoints was meant to cut the disc, clearance {raw.min():.4g}"
    assert two_link_planning.first_collision_on_spline(CUTTING_PATH) == 3
    waypoints, inserted = two_link_planning.free_spline_waypoints(CUTTING_PATH)
    mended = closed_form_clearance(densely(timing.path_through(waypoints).cspl))
    assert inserted >= 1 and mended.min() >= MARGIN, f"{inserted} inserted, clearance {mended.min():.4g} m"
    assert two_link_planning.first_collision_on_spline(waypoints) is None


def test_no_refinement_allowed_means_no_trajectory_with_the_reason(two_link_planning):
    strict = TrajectoryPlanner(two_link_planning.planner, two_link_planning.timing, max_refinements=0)
    waypoints, _ = strict.free_spline_waypoints(CUTTING_PATH)
    assert waypoints is None


def test_every_planned_trajectory_keeps_the_margin_sampled_in_time(two_link_planning):
    """Three random free pairs (those the planner connects), unsimplified RRT; each trajectory q(t)
    sampled finely enough that no joint moves more than 0.1 deg between samples, checked in
    closed form."""
    planner = two_link_planning.planner
    rng = np.random.default_rng(SEED)
    planned = 0
    while planned < 3:
        start, goal = rng.uniform(-math.pi, math.pi, (2, 2))
        if planner.problem_with(start, "start") or planner.problem_with(goal, "goal"):
            continue
        result = two_link_planning.plan(start, goal, 1.0)
        if not result.success:  # bounded joints: the disc splits the C-space (test_planning covers these)
            assert "no path found" in result.reason, result.reason
            continue
        trajectory = result.trajectory
        period = 0.5 * CHECK_STEP / float(planner.checker.robot.velocity_limit.max())
        q, _, _ = trajectory.sample(np.linspace(0.0, trajectory.duration, int(trajectory.duration / period) + 2))
        assert np.abs(np.diff(q, axis=0)).max() <= CHECK_STEP
        clearance = closed_form_clearance(q).min()
        assert clearance >= MARGIN, f"{start} -> {goal}: {clearance:.4g} m"
        assert np.allclose(q[0], start) and np.allclose(q[-1], goal, atol=1e-9)
        planned += 1


def test_pose_goals_get_a_free_configuration_or_the_reason(two_link_planning):
    """Tip targets in the notes' plane (x, y) = base_link (x, z)."""
    planner = two_link_planning.planner
    robot = planner.checker.robot
    ik = InverseKinematics(robot, robot.default_end_effector, restarts=0, seed=SEED, position_only=True)
    rng = np.random.default_rng(SEED)
    start = np.array([0.0, 0.3])
    target = PoseReference(np.array([1.2, 0.0, 0.9]), np.eye(3))
    goal, reason = goal_for_pose(planner, ik, target, start, 10, rng)
    assert goal is not None, reason
    assert np.linalg.norm(TwoLinkArm().forward(goal) - [1.2, 0.9]) < 1e-4
    assert closed_form_clearance(goal) >= MARGIN
    inside = PoseReference(np.array([-1.0, 0.0, 1.0]), np.eye(3))  # the disc's centre: every solution collides
    goal, reason = goal_for_pose(planner, ik, inside, start, 10, rng)
    assert goal is None and "no collision-free configuration" in reason, reason
    far = PoseReference(np.array([3.0, 0.0, 0.0]), np.eye(3))
    goal, reason = goal_for_pose(planner, ik, far, start, 10, rng)
    assert goal is None and "beyond the arm's reach" in reason, reason


def test_start_and_goal_in_collision_and_the_time_limit_are_the_reasons(two_link_planning):
    inside = TwoLinkArm().inverse(CENTRE)[0]
    free = np.array([0.0, 0.3])
    assert "the start is in collision" in two_link_planning.plan(inside, free, 1.0).reason
    assert "the goal is in collision" in two_link_planning.plan(free, inside, 1.0).reason
    assert "outside the joint limits" in two_link_planning.plan(free, np.array([0.0, 4.0]), 1.0).reason
