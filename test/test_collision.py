"""Collision checking against the world (pinocchio + coal), checked against the closed form of
notes 003's two-link arm and its circular obstacle on a grid of configurations."""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
import pytest

from control_core.model import robots
from control_core.model.robot_model import RobotModel
from control_core.model.two_link import TwoLinkArm
from control_core.planning.collision import CollisionChecker, CollisionModelError
from control_core.world.description import World, parse_world, shipped_world

NOTES_CENTRE = np.array([-1.0, 1.0])
LINK_RADIUS, MASS_RADIUS = 0.04, 0.08  # two_link_planar.urdf's <collision> rod and balls
MARGIN = 0.01
GRID_STEP_DEG = 2.0


@pytest.fixture(scope="module")
def two_link():
    return RobotModel.shipped("two_link_planar")


@pytest.mark.parametrize("name", ["two_link_planar", "kuka_kr5", "darwin_mini_arms"])
def test_collision_elements_leave_the_model_unchanged(name):
    urdf = robots.urdf_path(name).read_text()
    assert "<collision>" in urdf
    bare = re.sub(r"<collision>.*?</collision>", "", urdf, flags=re.DOTALL)
    assert pin.buildModelFromXML(urdf) == pin.buildModelFromXML(bare)
    collision = pin.buildGeomFromUrdfString(pin.buildModelFromXML(urdf), urdf, pin.GeometryType.COLLISION)
    visual = pin.buildGeomFromUrdfString(pin.buildModelFromXML(urdf), urdf, pin.GeometryType.VISUAL)
    assert collision.ngeoms == visual.ngeoms  # every visual primitive has its collision twin


def _grid(step_deg: float) -> np.ndarray:
    angles = np.radians(np.arange(-180.0, 180.0, step_deg))
    return np.stack(np.meshgrid(angles, angles, indexing="ij"), axis=-1).reshape(-1, 2)


@pytest.mark.parametrize(("world_name", "radius"), [("two_link_notes", 0.5), ("two_link_notes_r04", 0.4)])
def test_two_link_verdicts_match_the_segment_to_circle_closed_form(two_link, world_name, radius):
    checker = CollisionChecker(two_link, shipped_world(world_name), margin=MARGIN)
    grid = _grid(GRID_STEP_DEG)
    expected = TwoLinkArm().circle_clearance(grid, NOTES_CENTRE, radius, LINK_RADIUS, MASS_RADIUS)
    verdicts = np.array([checker.is_free(q) for q in grid])
    disagree = np.flatnonzero(verdicts != (expected >= MARGIN))
    assert disagree.size == 0, (
        f"{disagree.size} of {grid.shape[0]} verdicts differ, e.g. q = {grid[disagree[:3]].tolist()}"
    )
    assert 0.1 < verdicts.mean() < 0.95, "the grid must see both free and colliding configurations"
    # clearances where the bodies are apart and near (the base end of link 1 is a flat cylinder
    # end in the URDF and a round one in the closed form; it is never the nearest part there)
    near = np.flatnonzero((expected > 0.0) & (expected < 0.4))[::7]
    clearances = np.array([checker.clearance(q) for q in grid[near]])
    assert np.max(np.abs(clearances - expected[near])) < 1e-5


def test_closest_pair_names_the_robot_body_and_the_object(two_link):
    checker = CollisionChecker(two_link, shipped_world("two_link_notes"))
    # theta_1 = 90 deg, theta_2 = 90 deg: link 2 runs from (0, 1) to (-1, 1), through the centre
    body, item, distance = checker.closest_pair(np.radians([90.0, 90.0]))
    assert body.startswith("link_2") and item == "notes_obstacle" and distance < 0.0


def test_edge_checks_keep_the_margin_between_their_points(two_link):
    """A motion `motion_is_free` accepts keeps clearance >= margin at every point of it
    (closed form at 0.01 deg steps); the padding is (h / 2) sum_i R_i, R = (2.08, 1.08) m."""
    checker = CollisionChecker(two_link, shipped_world("two_link_notes"), margin=MARGIN)
    resolution = np.radians(2.0)  # coarse, so the padding matters
    assert checker.sweep_radii == pytest.approx([1.0 + 1.0 + MASS_RADIUS, 1.0 + MASS_RADIUS])
    assert checker.edge_padding(resolution) == pytest.approx(0.5 * resolution * 3.16)
    rng = np.random.default_rng(7)
    arm, accepted = TwoLinkArm(), 0
    for _ in range(300):
        start = rng.uniform(-np.pi, np.pi, 2)
        end = start + rng.uniform(-0.6, 0.6, 2)
        if not checker.motion_is_free(start, end, resolution):
            continue
        accepted += 1
        fine = start + np.linspace(0.0, 1.0, int(np.max(np.abs(end - start)) / np.radians(0.01)) + 2)[:, None] * (
            end - start
        )
        assert arm.circle_clearance(fine, NOTES_CENTRE, 0.5, LINK_RADIUS, MASS_RADIUS).min() >= MARGIN
    assert accepted > 50


def test_the_kr5_at_home_is_clear_of_the_table_and_the_floor():
    robot = RobotModel.shipped("kuka_kr5")
    for name in ("kr5_table", "wall"):
        checker = CollisionChecker(robot, shipped_world(name), margin=0.02)
        assert checker.is_free(robot.initial_positions), checker.closest_pair(robot.initial_positions)
    # the tool pushed down into the table top (z = 0.39 m) collides
    table = CollisionChecker(robot, shipped_world("kr5_table"))
    body, item, distance = table.closest_pair(np.array([1.57, -0.5, 0.6, 0.0, 1.0, 0.0]))
    assert distance < 0.0 and item in ("table", "box"), (body, item, distance)


def test_an_empty_world_is_free_everywhere_and_bad_margins_are_refused(two_link):
    checker = CollisionChecker(two_link, World())
    assert checker.is_free(np.zeros(2)) and checker.clearance(np.zeros(2)) == np.inf
    for margin in (-0.1, float("nan")):
        with pytest.raises(CollisionModelError, match="margin must be"):
            CollisionChecker(two_link, World(), margin=margin)
    bare = RobotModel(re.sub(r"<collision>.*?</collision>", "", two_link.urdf, flags=re.DOTALL))
    with pytest.raises(CollisionModelError, match="no <collision> element"):
        CollisionChecker(bare, parse_world({"objects": [{"name": "b", "shape": "sphere", "radius": 1.0}]}))


@pytest.mark.parametrize(("name", "world_name"), [("kuka_kr5", "kr5_table"), ("darwin_mini_arms", "wall")])
def test_the_sweep_radii_bound_how_fast_the_clearance_changes(name, world_name):
    """|c(q + dq) - c(q)| <= sum_i R_i |dq_i| (no point of the robot moves farther), where both
    clearances are separations; R_i from the URDF's geometry, checked on random small steps."""
    robot = RobotModel.shipped(name)
    checker = CollisionChecker(robot, shipped_world(world_name))
    assert np.all(checker.sweep_radii > 0.0)
    rng, checked, tightest = np.random.default_rng(11), 0, 0.0
    for q in rng.uniform(robot.lower, robot.upper, (300, robot.nq)):
        step = rng.uniform(-0.05, 0.05, robot.nq)
        before, after = checker.clearance(q), checker.clearance(q + step)
        if min(before, after) <= 0.0:
            continue
        bound = float(checker.sweep_radii @ np.abs(step))
        assert abs(after - before) <= bound + 1e-9, (q.tolist(), step.tolist())
        tightest, checked = max(tightest, abs(after - before) / bound), checked + 1
    assert checked > 100 and tightest > 0.2, (checked, tightest)  # the bound is used, not vacuous
