"""The servo core (control_core.control.servo): FramePoseTask against finite differences and
pinocchio, the moving targets, and MoveIt Servo's status codes."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from finite_differences import numeric_feedforward, numeric_jacobian
from test_tasks import MovingPose

from control_core.control.servo import (
    FramePoseTask,
    JogTarget,
    ServoStatus,
    TwistTarget,
    cycle_status,
    singularity_status,
    twist_in_world,
)
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference


@pytest.mark.parametrize("robot", ["kuka_kr5", "darwin_mini_arms"])
def test_frame_pose_task_jacobian_and_feedforward_match_finite_differences(robot):
    model = RobotModel.shipped(robot)
    task = FramePoseTask(model, model.default_end_effector)
    kinematics = Kinematics(model)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-1.0, 1.0, model.nq)
        reference = MovingPose(rng)
        kinematics.update(q)
        evaluation = task.evaluate(kinematics, reference.sample(0.3))
        np.testing.assert_allclose(
            evaluation.jacobian, numeric_jacobian(task, kinematics, q, reference.sample(0.3)), atol=1e-6
        )
        kinematics.update(q)
        np.testing.assert_allclose(
            evaluation.feedforward, numeric_feedforward(task, kinematics, q, reference.sample, 0.3), atol=1e-6
        )


def test_at_its_goal_the_frame_pose_task_is_the_frame_jacobian_and_the_servo_command():
    """r = 0: J_r = pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian, dr/dt = -[v_d; w_d]."""
    model = RobotModel.shipped("kuka_kr5")
    frame = model.frame_id(model.default_end_effector)
    q = model.initial_positions + 0.3
    data = model.model.createData()
    pin.forwardKinematics(model.model, data, q)
    pin.updateFramePlacements(model.model, data)
    expected = pin.computeFrameJacobian(model.model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
    placement = data.oMf[frame]
    kinematics = Kinematics(model)
    kinematics.update(q)
    v, w = np.array([0.1, -0.2, 0.3]), np.array([0.4, 0.0, -0.5])
    evaluation = FramePoseTask(model, model.default_end_effector).evaluate(
        kinematics, PoseReference(placement.translation, placement.rotation, v, w)
    )
    np.testing.assert_allclose(evaluation.value, 0.0, atol=1e-12)
    np.testing.assert_allclose(evaluation.jacobian, expected, atol=1e-12)
    np.testing.assert_allclose(evaluation.feedforward, -np.concatenate((v, w)), atol=1e-12)


def test_a_twist_in_another_frame_is_rotated_into_world_axes():
    rotation = pin.exp3(np.array([0.0, 0.0, np.pi / 2]))  # x of the frame is y of the world
    linear, angular = twist_in_world(rotation, np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 2.0]))
    np.testing.assert_allclose(linear, [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(angular, [0.0, 0.0, 2.0], atol=1e-15)


def test_the_twist_target_moves_by_the_twist_and_never_leads_by_more_than_the_horizon():
    start = pin.SE3(pin.exp3(np.array([0.1, 0.2, 0.3])), np.array([0.5, 0.0, 0.4]))
    target = TwistTarget(start.translation, start.rotation)
    v, w = np.array([0.1, 0.0, 0.0]), np.array([0.0, 0.0, 0.5])
    first = target.advance(v, w, 0.0, start, horizon=0.1, slack=1e-3)  # the first sample: where the robot is
    np.testing.assert_array_equal(first.position, start.translation)
    for _ in range(10):  # the robot follows: the measured pose is the target; each step moves by the last V
        measured = pin.SE3(target.rotation, target.position)
        sample = target.advance(v, w, 0.01, measured, horizon=0.1, slack=1e-3)
    np.testing.assert_allclose(sample.position, start.translation + 10 * 0.01 * v, atol=1e-15)
    np.testing.assert_allclose(sample.rotation, pin.exp3(w * 0.1) @ start.rotation, atol=1e-14)
    np.testing.assert_array_equal(sample.linear_velocity, v)
    for _ in range(100):  # the robot is held back: the lead stays within |v| T + slack
        sample = target.advance(v, w, 0.01, start, horizon=0.1, slack=1e-3)
    lead = np.linalg.norm(sample.position - start.translation)
    assert lead == pytest.approx(0.1 * 0.1 + 1e-3, rel=1e-12)
    assert np.linalg.norm(pin.log3(sample.rotation @ start.rotation.T)) == pytest.approx(0.5 * 0.1 + 1e-3, rel=1e-9)
    held = target.hold()
    np.testing.assert_array_equal(held.linear_velocity, 0.0)


def test_the_jog_target_moves_the_named_joints_holds_the_others_and_stops_at_a_limit():
    lower, upper = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    target = JogTarget(np.array([0.95, 0.2]), lower, upper)
    sample = target.advance(np.array([1.0, 0.0]), 0.0, np.array([0.95, 0.2]), horizon=0.1, slack=1e-3)
    np.testing.assert_array_equal(sample.positions, [0.95, 0.2])
    np.testing.assert_array_equal(sample.velocities, [1.0, 0.0])
    sample = target.advance(np.array([1.0, 0.0]), 0.01, np.array([0.95, 0.2]), horizon=0.1, slack=1e-3)
    np.testing.assert_allclose(sample.positions, [0.96, 0.2])
    assert not target.at_bound
    for _ in range(10):
        sample = target.advance(np.array([1.0, 0.0]), 0.01, sample.positions, horizon=0.1, slack=1e-3)
    np.testing.assert_allclose(sample.positions, [1.0, 0.2])
    assert target.at_bound and sample.velocities[0] == 0.0


def test_the_status_codes_are_moveit_servos():
    """moveit_servo/utils/datatypes.hpp (Jazzy): enum class StatusCode : int8_t."""
    assert {code.name: int(code) for code in ServoStatus} == {
        "INVALID": -1,
        "NO_WARNING": 0,
        "DECELERATE_FOR_APPROACHING_SINGULARITY": 1,
        "HALT_FOR_SINGULARITY": 2,
        "DECELERATE_FOR_LEAVING_SINGULARITY": 3,
        "DECELERATE_FOR_COLLISION": 4,
        "HALT_FOR_COLLISION": 5,
        "JOINT_BOUND": 6,
        "POSE_ACHIEVED": 7,
    }
    assert ServoStatus.HALT_FOR_COLLISION.words == "Collision detected, emergency stop"


def test_singularity_and_cycle_status():
    assert singularity_status(0.2, 1e-3, 0.05, None) == ServoStatus.NO_WARNING
    assert singularity_status(0.04, 1e-3, 0.05, 0.045) == ServoStatus.DECELERATE_FOR_APPROACHING_SINGULARITY
    assert singularity_status(0.04, 1e-3, 0.05, 0.035) == ServoStatus.DECELERATE_FOR_LEAVING_SINGULARITY
    # sigma^2 / (sigma^2 + eps) = 1e-4 / 1.1e-3 < 0.1
    assert singularity_status(0.01, 1e-3, 0.05, 0.02) == ServoStatus.HALT_FOR_SINGULARITY
    joint = "stop: joint_1 would be 0.01 rad from its lower limit -1 rad (margin 0.05 rad; now 0.02 rad)"
    obstacle = "stop: tool0 would be 0.04 m from obstacle_1 (safety distance 0.05 m; now 0.06 m)"
    ok = ServoStatus.NO_WARNING
    assert cycle_status(False, joint, 1.0, False, ok) == ServoStatus.JOINT_BOUND
    assert cycle_status(False, f"{joint}; {obstacle}", 1.0, False, ok) == ServoStatus.HALT_FOR_COLLISION
    assert cycle_status(True, "", 0.5, False, ok) == ServoStatus.JOINT_BOUND
    assert cycle_status(None, "", 1.0, True, ok) == ServoStatus.JOINT_BOUND
    assert cycle_status(None, "", 1.0, False, ok) == ServoStatus.NO_WARNING
