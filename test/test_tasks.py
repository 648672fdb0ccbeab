"""Every task's Jacobian and feedforward against finite differences, on every robot."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from finite_differences import numeric_feedforward, numeric_jacobian

from control_core.control.configuration import make_task
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.references.trajectories import Circle
from control_core.tasks import PoseTask


class MovingPose:
    """s_d(t) = s_0 + v t + a t^2 / 2, R_d(t) = exp(S(w) t) R_0: a reference with exact derivatives."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.s0, self.v, self.a = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        self.w = rng.normal(size=3)
        self.R0 = pin.exp3(rng.normal(size=3))

    def sample(self, t: float) -> PoseReference:
        return PoseReference(
            position=self.s0 + self.v * t + 0.5 * self.a * t**2,
            rotation=pin.exp3(self.w * t) @ self.R0,
            linear_velocity=self.v + self.a * t,
            angular_velocity=self.w,
        )


TASK_CHOICES = [
    ("xyz", "xyz"),
    ("xyz", ""),
    ("xyz", "z"),
    ("xyz", "x"),
    ("", "y"),
    ("xz", "yz"),
]


@pytest.mark.parametrize("robot_name", ["kuka_kr5", "two_link_planar"])
@pytest.mark.parametrize(("position", "axes"), TASK_CHOICES)
def test_pose_task_jacobian_and_feedforward_equal_finite_differences(robot_name, position, axes):
    robot = RobotModel.shipped(robot_name)
    task = PoseTask(robot, robot.default_end_effector, position, axes)
    kinematics = Kinematics(robot)
    rng = np.random.default_rng(11)
    for _ in range(10):
        q = rng.uniform(robot.lower, robot.upper)
        trajectory = MovingPose(rng)
        t = rng.uniform(0, 2)
        kinematics.update(q)
        evaluation = task.evaluate(kinematics, trajectory.sample(t))
        assert evaluation.value.shape == (task.dimension,)
        numeric = numeric_jacobian(task, kinematics, q, trajectory.sample(t))
        numeric_rate = numeric_feedforward(task, kinematics, q, trajectory.sample, t)
        np.testing.assert_allclose(evaluation.jacobian, numeric, atol=1e-7)
        np.testing.assert_allclose(evaluation.feedforward, numeric_rate, atol=1e-7)


def test_example_2_feedforward_from_the_circle_equals_finite_differences():
    robot = RobotModel.shipped("kuka_kr5")
    task = make_task(robot, "position_and_axis", "tool0", "z")
    circle = Circle(0.2, [0.0, 0.6, 0.6], np.pi / 2)
    kinematics = Kinematics(robot)
    q = robot.initial_positions
    for t in np.linspace(0.0, 4.0, 9):
        kinematics.update(q)
        feedforward = task.evaluate(kinematics, circle.sample(t)).feedforward
        numeric = numeric_feedforward(task, kinematics, q, circle.sample, t)
        np.testing.assert_allclose(feedforward, numeric, atol=1e-8)
        np.testing.assert_allclose(feedforward[:3], -circle.sample(t).linear_velocity)


def test_pose_task_is_zero_exactly_at_the_target_pose():
    robot = RobotModel.shipped("kuka_kr5")
    kinematics = Kinematics(robot)
    q = np.random.default_rng(5).uniform(robot.lower, robot.upper)
    kinematics.update(q)
    pose = kinematics.pose(robot.frame_id("tool0"))
    value = PoseTask(robot, "tool0").evaluate(kinematics, PoseReference(pose.position, pose.rotation)).value
    np.testing.assert_allclose(value, np.zeros(6), atol=1e-14)  # 1 - x.x of unit axes: rounding only


def test_task_names_its_components_and_refuses_bad_choices():
    robot = RobotModel.shipped("kuka_kr5")
    task = make_task(robot, "position_and_axis", "tool0", "z")
    assert task.component_names == ("position_x", "position_y", "position_z", "axis_z")
    assert "tool0" in repr(task)
    with pytest.raises(ValueError, match="distinct letters"):
        PoseTask(robot, "tool0", "xxz")
    with pytest.raises(ValueError, match="at least one"):
        PoseTask(robot, "tool0", "", "")
    with pytest.raises(ValueError, match="task must be one of"):
        make_task(robot, "orientation", "tool0")
    with pytest.raises(ValueError, match="no frame 'hand'"):
        make_task(robot, "pose", "hand")
