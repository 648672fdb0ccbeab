"""The shipped models against UAIBot's, and the model's Jacobian convention."""

from __future__ import annotations

import numpy as np
import pytest
import uaibot as ub

from control_core.model import robots
from control_core.model.robot_model import Kinematics, RobotModel, RobotModelError, UnknownFrame


@pytest.fixture(scope="module")
def kr5() -> RobotModel:
    return RobotModel.shipped("kuka_kr5")


def test_kr5_forward_kinematics_and_jacobian_equal_uaibot_at_200_random_configurations(kr5):
    reference = ub.Robot.create_kuka_kr5()
    kinematics = Kinematics(kr5)
    tool = kr5.frame_id("tool0")
    rng = np.random.default_rng(20261214)
    worst_pose = worst_jacobian = 0.0
    for _ in range(200):
        q = rng.uniform(kr5.lower, kr5.upper)
        kinematics.update(q)
        jacobian_ub, htm_ub = reference.jac_geo(np.matrix(q).T, mode="python")
        pose = kinematics.pose(tool)
        worst_pose = max(
            worst_pose,
            np.abs(pose.rotation - np.asarray(htm_ub)[:3, :3]).max(),
            np.abs(pose.position - np.asarray(htm_ub)[:3, 3]).max(),
        )
        worst_jacobian = max(worst_jacobian, np.abs(kinematics.jacobian(tool) - np.asarray(jacobian_ub)).max())
    assert worst_pose <= 1e-9, f"FK differs from uaibot by {worst_pose}"
    assert worst_jacobian <= 1e-9, f"Jacobian differs from uaibot by {worst_jacobian}"


def test_kr5_limits_and_start_configuration_are_uaibots(kr5):
    reference = ub.Robot.create_kuka_kr5()
    limits = np.asarray(reference.joint_limit)
    np.testing.assert_allclose(kr5.lower, limits[:, 0], atol=1e-12)
    np.testing.assert_allclose(kr5.upper, limits[:, 1], atol=1e-12)
    np.testing.assert_array_equal(kr5.initial_positions, np.asarray(reference.q0).ravel())
    assert kr5.joint_names == [f"joint_a{i}" for i in range(1, 7)]
    assert kr5.default_end_effector == "tool0" and kr5.base_frame == "base_link"


def test_kr5_end_effector_starts_where_the_notes_say(kr5):
    kinematics = Kinematics(kr5)
    kinematics.update(kr5.initial_positions)
    np.testing.assert_allclose(
        kinematics.pose(kr5.frame_id("tool0")).position, [0.001067, 0.560361, 0.789613], atol=1e-6
    )


def test_two_link_planar_matches_the_cmu_notes_forward_kinematics():
    arm = RobotModel.shipped("two_link_planar")
    kinematics = Kinematics(arm)
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.uniform(arm.lower, arm.upper)
        kinematics.update(q)
        tip = kinematics.pose(arm.frame_id("tip")).position
        # the notes' plane (x, y) stands upright as world (x, z)
        x = np.cos(q[0]) + np.cos(q[0] + q[1])
        y = np.sin(q[0]) + np.sin(q[0] + q[1])
        np.testing.assert_allclose(tip, [x, 0.0, y], atol=1e-12)


@pytest.mark.parametrize("name", ["kuka_kr5", "two_link_planar"])
def test_jacobian_is_world_aligned_v_omega_at_the_frame_origin(name):
    """Column j of J times a small joint step equals the frame's motion: rows [v; omega]."""
    robot = RobotModel.shipped(name)
    kinematics = Kinematics(robot)
    frame = robot.frame_id(robot.default_end_effector)
    rng = np.random.default_rng(7)
    q = rng.uniform(robot.lower, robot.upper) * 0.5
    kinematics.update(q)
    jacobian, start = kinematics.jacobian(frame), kinematics.pose(frame)
    h = 1e-7
    for j in range(robot.nq):
        dq = np.zeros(robot.nq)
        dq[j] = h
        kinematics.update(q + dq)
        moved = kinematics.pose(frame)
        velocity = (moved.position - start.position) / h
        rotation_rate = (moved.rotation - start.rotation) / h @ start.rotation.T  # S(omega)
        omega = np.array([rotation_rate[2, 1], rotation_rate[0, 2], rotation_rate[1, 0]])
        np.testing.assert_allclose(jacobian[:3, j], velocity, atol=1e-6)
        np.testing.assert_allclose(jacobian[3:, j], omega, atol=1e-6)


def test_a_urdf_string_loads_and_unknown_names_are_refused_with_the_choices(kr5):
    same = RobotModel(kr5.urdf)
    assert same.joint_names == kr5.joint_names
    np.testing.assert_array_equal(same.initial_positions, np.zeros(6))  # no SRDF: zero, within limits
    with pytest.raises(UnknownFrame, match="tool0"):
        kr5.frame_id("gripper")
    with pytest.raises(ValueError, match="kuka_kr5"):
        robots.urdf_path("no_such_robot")
    with pytest.raises(RobotModelError, match="cannot parse"):
        RobotModel("<robot name='broken'><link name='a'></robot>")
    with pytest.raises(RobotModelError, match="cannot read"):
        RobotModel.from_file("/nonexistent/robot.urdf")
