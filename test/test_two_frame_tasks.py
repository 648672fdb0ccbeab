"""The two-frame tasks (Example 3 of the notes, 000) and their stacking, against finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from finite_differences import numeric_feedforward, numeric_jacobian

from control_core.model.robot_model import Kinematics, RobotModel, UnknownFrame
from control_core.references.pose_reference import PoseReference
from control_core.tasks import MidpointTask, PoseTask, RelativePositionTask, StackedTask

#: (robot, frame_a, frame_b): both hands of the two arms, and two frames on one KR5 chain,
#: where the Jacobians share columns.
FRAME_PAIRS = [
    ("darwin_mini_arms", "left_hand", "right_hand"),
    ("darwin_mini_arms", "right_link_2", "left_hand"),
    ("kuka_kr5", "tool0", "link_3"),
]


class MovingPoint:
    """s_d(t) = s_0 + v t + a t^2 / 2 with its exact velocity; the orientation turns (and is ignored)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.s0, self.v, self.a = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        self.w = rng.normal(size=3)

    def sample(self, t: float) -> PoseReference:
        angle = np.linalg.norm(self.w) * t
        rotation = np.array([[np.cos(angle), -np.sin(angle), 0.0], [np.sin(angle), np.cos(angle), 0.0], [0, 0, 1]])
        return PoseReference(
            position=self.s0 + self.v * t + 0.5 * self.a * t**2,
            rotation=rotation,
            linear_velocity=self.v + self.a * t,
            angular_velocity=np.array([0.0, 0.0, np.linalg.norm(self.w)]),
        )


def make_tasks(robot: RobotModel, frame_a: str, frame_b: str, rng: np.random.Generator) -> dict:
    relative = RelativePositionTask(robot, frame_a, frame_b, rng.normal(size=3))
    midpoint = MidpointTask(robot, frame_a, frame_b)
    return {
        "relative": relative,
        "midpoint": midpoint,
        "stacked": StackedTask([relative, midpoint]),
        "stacked_with_pose": StackedTask({"A": relative, "B": midpoint, "C": PoseTask(robot, frame_a, "xz", "y")}),
    }


@pytest.mark.parametrize(("robot_name", "frame_a", "frame_b"), FRAME_PAIRS)
@pytest.mark.parametrize("which", ["relative", "midpoint", "stacked", "stacked_with_pose"])
def test_jacobian_and_feedforward_equal_finite_differences(robot_name, frame_a, frame_b, which):
    robot = RobotModel.shipped(robot_name)
    rng = np.random.default_rng(5)
    task = make_tasks(robot, frame_a, frame_b, rng)[which]
    kinematics = Kinematics(robot)
    for _ in range(10):
        q = rng.uniform(robot.lower, robot.upper)
        trajectory = MovingPoint(rng)
        t = rng.uniform(0, 2)
        kinematics.update(q)
        evaluation = task.evaluate(kinematics, trajectory.sample(t))
        assert evaluation.value.shape == evaluation.feedforward.shape == (task.dimension,)
        assert evaluation.jacobian.shape == (task.dimension, robot.nq)
        numeric = numeric_jacobian(task, kinematics, q, trajectory.sample(t))
        numeric_rate = numeric_feedforward(task, kinematics, q, trajectory.sample, t)
        np.testing.assert_allclose(evaluation.jacobian, numeric, atol=1e-7)
        np.testing.assert_allclose(evaluation.feedforward, numeric_rate, atol=1e-7)


@pytest.mark.parametrize(("robot_name", "frame_a", "frame_b"), FRAME_PAIRS)
def test_values_are_the_notes_r_A_and_r_B(robot_name, frame_a, frame_b):
    robot = RobotModel.shipped(robot_name)
    rng = np.random.default_rng(8)
    kinematics = Kinematics(robot)
    q = rng.uniform(robot.lower, robot.upper)
    kinematics.update(q)
    s_a = kinematics.pose(robot.frame_id(frame_a)).position
    s_b = kinematics.pose(robot.frame_id(frame_b)).position
    J_a = kinematics.jacobian(robot.frame_id(frame_a))[:3].copy()
    J_b = kinematics.jacobian(robot.frame_id(frame_b))[:3].copy()
    reference = MovingPoint(rng).sample(0.3)
    held = RelativePositionTask.from_configuration(robot, frame_a, frame_b, q)
    np.testing.assert_allclose(held.offset, s_a - s_b, atol=1e-15)
    relative = held.evaluate(kinematics, reference)
    np.testing.assert_allclose(relative.value, 0.0, atol=1e-15)  # r_A(q_0) = 0 by construction
    np.testing.assert_allclose(relative.jacobian, J_a - J_b, atol=1e-15)
    np.testing.assert_array_equal(relative.feedforward, np.zeros(3))
    midpoint = MidpointTask(robot, frame_a, frame_b).evaluate(kinematics, reference)
    np.testing.assert_allclose(midpoint.value, (s_a + s_b) / 2 - reference.position, atol=1e-15)
    np.testing.assert_allclose(midpoint.jacobian, (J_a + J_b) / 2, atol=1e-15)
    np.testing.assert_array_equal(midpoint.feedforward, -reference.linear_velocity)


def test_two_arm_jacobian_has_the_notes_block_structure():
    """J_r = [[J_vE, -J_vD], [J_vE / 2, J_vD / 2]] with q = [q_E; q_D]."""
    robot = RobotModel.shipped("darwin_mini_arms")
    kinematics = Kinematics(robot)
    kinematics.update(robot.initial_positions)
    task = StackedTask(
        [
            RelativePositionTask.from_configuration(robot, "left_hand", "right_hand"),
            MidpointTask(robot, "left_hand", "right_hand"),
        ]
    )
    J_vE = kinematics.jacobian(robot.frame_id("left_hand"))[:3, :3].copy()
    J_vD = kinematics.jacobian(robot.frame_id("right_hand"))[:3, 3:].copy()
    expected = np.block([[J_vE, -J_vD], [J_vE / 2, J_vD / 2]])
    np.testing.assert_allclose(task.evaluate(kinematics, PoseReference(np.zeros(3))).jacobian, expected, atol=1e-15)


def test_stacked_component_names_carry_each_sub_tasks_name():
    robot = RobotModel.shipped("darwin_mini_arms")
    relative = RelativePositionTask.from_configuration(robot, "left_hand", "right_hand")
    midpoint = MidpointTask(robot, "left_hand", "right_hand")
    stacked = StackedTask([relative, midpoint, PoseTask(robot, "left_hand", "z", "")])
    assert stacked.component_names == (
        "relative_position.position_x",
        "relative_position.position_y",
        "relative_position.position_z",
        "midpoint.position_x",
        "midpoint.position_y",
        "midpoint.position_z",
        "pose.position_z",
    )
    assert stacked.dimension == 7
    assert StackedTask({"A": relative, "B": midpoint}).component_names[::3] == ("A.position_x", "B.position_x")
    assert "relative_position=RelativePositionTask(frame_a='left_hand'" in repr(stacked)


def test_misuse_is_refused_with_a_reason():
    robot = RobotModel.shipped("darwin_mini_arms")
    with pytest.raises(ValueError, match="two distinct frames"):
        RelativePositionTask(robot, "left_hand", "left_hand", np.zeros(3))
    with pytest.raises(ValueError, match="offset must be 3 finite numbers"):
        RelativePositionTask(robot, "left_hand", "right_hand", [0.0, np.nan, 0.0])
    with pytest.raises(UnknownFrame, match="left_hand"):
        MidpointTask(robot, "left_hand", "gripper")
    with pytest.raises(ValueError, match="at least one sub-task"):
        StackedTask([])
    with pytest.raises(TypeError, match="not a Task"):
        StackedTask([MidpointTask(robot, "left_hand", "right_hand"), "midpoint"])
    with pytest.raises(ValueError, match=r"\['midpoint'\] repeat; pass a mapping"):
        StackedTask([MidpointTask(robot, "left_hand", "right_hand"), MidpointTask(robot, "left_link_3", "right_hand")])
