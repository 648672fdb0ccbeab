"""The joint task r = q - q_d(t): Jacobian and feedforward against finite differences, and the law on it."""

from __future__ import annotations

import numpy as np
import pytest
from finite_differences import numeric_feedforward, numeric_jacobian

from control_core.control.control_functions import LinearControl
from control_core.control.control_law import KinematicControlLaw
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.joint_reference import JointReference
from control_core.references.pose_reference import PoseReference
from control_core.references.trajectories import JointTrajectory
from control_core.tasks import JointTask


@pytest.mark.parametrize("robot_name", ["kuka_kr5", "two_link_planar"])
def test_joint_task_jacobian_and_feedforward_equal_finite_differences(robot_name):
    robot = RobotModel.shipped(robot_name)
    task, kinematics = JointTask(robot), Kinematics(robot)
    rng = np.random.default_rng(3)
    trajectory = JointTrajectory([(t, rng.uniform(robot.lower, robot.upper)) for t in (0.0, 1.0, 2.5)])
    assert task.dimension == robot.nq and task.component_names[0] == f"joint_{robot.joint_names[0]}"
    for t in rng.uniform(0.0, 2.5, size=10):
        q = rng.uniform(robot.lower, robot.upper)
        reference = trajectory.sample(t)
        kinematics.update(q)
        evaluation = task.evaluate(kinematics, reference)
        np.testing.assert_array_equal(evaluation.value, q - reference.positions)
        numeric = numeric_jacobian(task, kinematics, q, reference)
        numeric_rate = numeric_feedforward(task, kinematics, q, trajectory.sample, t)
        np.testing.assert_allclose(evaluation.jacobian, numeric, atol=1e-9)
        np.testing.assert_array_equal(evaluation.jacobian, np.eye(robot.nq))
        np.testing.assert_allclose(evaluation.feedforward, numeric_rate, atol=1e-7)


def test_control_law_on_the_joint_task_tracks_the_trajectory():
    """u = (F(r) + dq_d/dt) / (1 + eps): with the feedforward r' = -K r while q_d moves, so from
    q_d(0) + 0.1 the error is 0.1 exp(-K t) plus the Euler step's lag dt |qdd_d| / (2 K), and 0 once q_d holds."""
    robot = RobotModel.shipped("kuka_kr5")
    kinematics = Kinematics(robot)
    start = robot.initial_positions
    trajectory = JointTrajectory([(0.0, start), (2.0, start + 0.5), (3.0, start - 0.2)])
    gain, dt = 5.0, 1e-3
    law = KinematicControlLaw(JointTask(robot), LinearControl(gain), damping=1e-9)
    peak_acceleration = 10 / np.sqrt(3) * 0.7 / 1.0**2  # the quintic's peak |s''| is 10 / sqrt(3) / T^2
    lag = dt * peak_acceleration / gain  # twice the steady Euler lag
    q = start + 0.1
    for k in range(6000):
        t = k * dt
        kinematics.update(q)
        step = law.compute(kinematics, trajectory.sample(t))
        if t <= 3.0:
            worst = np.max(np.abs(step.task_value))
            bound = 0.1 * np.exp(-gain * t) + lag
            assert worst <= bound, f"|r| = {worst} at t = {t}, expected <= 0.1 exp(-{gain} t) + {lag} = {bound}"
        q = q + dt * step.command
    np.testing.assert_allclose(q, start - 0.2, atol=1e-9)


def test_joint_task_refuses_a_reference_of_the_wrong_kind_or_size():
    robot = RobotModel.shipped("kuka_kr5")
    task, kinematics = JointTask(robot), Kinematics(robot)
    with pytest.raises(TypeError, match="JointReference"):
        task.evaluate(kinematics, PoseReference(np.zeros(3)))
    with pytest.raises(ValueError, match="2 joints, the task 6"):
        task.evaluate(kinematics, JointReference(np.zeros(2), np.zeros(2), np.zeros(2)))
    assert repr(task) == "JointTask(robot='kuka_kr5', joints=6)"
