"""Inverse kinematics of the two-link arm, closed form (both elbows) and as optimization, each
checked against pinocchio's forward kinematics of two_link_planar.urdf."""

from __future__ import annotations

import math

import numpy as np
import pytest

from control_core.model.robot_model import Kinematics, RobotModel
from control_core.model.two_link import TwoLinkArm, Unreachable, wrap_angle
from control_core.optimization_ik import PositionIk

SEED = 13


@pytest.fixture(scope="module")
def two_link():
    return RobotModel.shipped("two_link_planar")


def tip_in_notes_plane(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    """pinocchio's tip position, in the notes' (x, y) = base_link's (x, z)."""
    kinematics = Kinematics(robot)
    kinematics.update(q)
    position = kinematics.placement(robot.frame_id("tip")).translation
    assert abs(position[1]) < 1e-12
    return position[[0, 2]]


def test_closed_form_gives_both_elbows_and_each_reaches_the_target(two_link):
    arm, rng, worst = TwoLinkArm(), np.random.default_rng(SEED), 0.0
    for q in rng.uniform(-math.pi, math.pi, (300, 2)):
        target = tip_in_notes_plane(two_link, q)
        solutions = arm.inverse(target)
        assert len(solutions) == 2 and solutions[0][1] > 0.0 > solutions[1][1]
        for solution in solutions:
            worst = max(worst, float(np.linalg.norm(tip_in_notes_plane(two_link, solution) - target)))
        # the configuration the target came from is one of the two
        assert min(np.max(np.abs(wrap_angle(s - q))) for s in solutions) < 1e-9
    assert worst < 1e-12


def test_the_stretched_arm_has_one_solution():
    (solution,) = TwoLinkArm().inverse(np.array([0.0, 2.0]))
    assert solution == pytest.approx([math.pi / 2, 0.0])


@pytest.mark.parametrize(
    ("target", "reason"),
    [
        ([1.5, 1.5], "target at 2.12132 m from the base is beyond the reach l1 + l2 = 2 m"),
        ([0.0, 0.0], "target at the base: every theta_1 reaches it"),
        ([float("nan"), 1.0], "target (nan, 1.0) is not finite"),
    ],
)
def test_unreachable_targets_are_refused_with_the_reason(target, reason):
    with pytest.raises(Unreachable) as raised:
        TwoLinkArm().inverse(np.array(target))
    assert str(raised.value).startswith(reason)


def test_inner_reach_of_unequal_links_is_refused():
    with pytest.raises(Unreachable, match=r"inside the inner reach \|l1 - l2\| = 0.5 m"):
        TwoLinkArm(1.0, 0.5).inverse(np.array([0.2, 0.0]))


@pytest.mark.parametrize(("name", "frame"), [("two_link_planar", "tip"), ("kuka_kr5", "tool0")])
def test_optimization_reaches_reachable_targets(name, frame):
    robot = RobotModel.shipped(name)
    solver, kinematics = PositionIk(robot, frame, seed=SEED), Kinematics(robot)
    rng, errors = np.random.default_rng(SEED), []
    for q in rng.uniform(robot.lower, robot.upper, (30, robot.nq)):
        kinematics.update(q)
        target = kinematics.placement(robot.frame_id(frame)).translation.copy()
        result = solver.solve(target)
        kinematics.update(result.q)
        errors.append(float(np.linalg.norm(kinematics.placement(robot.frame_id(frame)).translation - target)))
        assert result.success and errors[-1] == pytest.approx(result.error, abs=1e-12)
        assert np.all(result.q >= robot.lower) and np.all(result.q <= robot.upper)
    assert max(errors) < 1e-6


def test_optimization_reports_an_unreachable_target_as_failed(two_link):
    result = PositionIk(two_link, "tip", restarts=2).solve(np.array([3.0, 0.0, 0.0]))
    assert not result.success and result.error == pytest.approx(1.0, abs=1e-6)  # stretched towards it
