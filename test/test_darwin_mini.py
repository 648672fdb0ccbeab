"""darwin_mini_arms against UAIBot's Darwin Mini, and the notes' Example 3 (000) against UAIBot's run."""

from __future__ import annotations

import numpy as np
import pytest
import uaibot as ub
import uaibot_reference

from control_core.closed_loop import ClosedLoopRun, run_closed_loop
from control_core.control.control_functions import LinearControl
from control_core.control.control_law import KinematicControlLaw
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.trajectories import Circle
from control_core.simulation.simulator import SimulatedRobot
from control_core.tasks import MidpointTask, RelativePositionTask, StackedTask
from graph_tools.examples import settle_time

LEFT_START = [2.63894549, -0.12686379, -0.0784082]  # the course's left_arm, E
RIGHT_START = [0.50289982, -0.12686379, -0.0784082]  # the course's right_arm, D
DT, CYCLES = 0.01, 1200


@pytest.fixture(scope="module")
def arms() -> RobotModel:
    return RobotModel.shipped("darwin_mini_arms")


def uaibot_arms() -> dict[str, ub.Robot]:
    """The course's naming: left (E) is uaibot's list_of_objects[1], right (D) list_of_objects[0]."""
    darwin = ub.Robot.create_darwin_mini()
    return {"left": darwin.list_of_objects[1], "right": darwin.list_of_objects[0]}


def test_joint_order_is_left_arm_then_right_arm_so_q_is_q_E_then_q_D(arms):
    assert arms.joint_names == [f"{side}_joint_{i}" for side in ("left", "right") for i in (1, 2, 3)]
    assert arms.base_frame == "base_link"
    assert {"left_hand", "right_hand", "left_arm_base", "right_arm_base"} <= set(arms.frame_names)


def test_hands_forward_kinematics_and_jacobians_equal_uaibot_at_200_random_configurations(arms):
    reference = uaibot_arms()
    kinematics = Kinematics(arms)
    rng = np.random.default_rng(20260101)
    worst = {"pose": 0.0, "jacobian": 0.0}
    for _ in range(200):
        q = rng.uniform(arms.lower, arms.upper)
        kinematics.update(q)
        for side, joints in (("left", slice(0, 3)), ("right", slice(3, 6))):
            q_arm = np.matrix(q[joints]).T
            htm_ub = np.asarray(reference[side].fkm(q_arm, mode="python"))
            jacobian_ub = np.asarray(reference[side].jac_geo(q_arm, mode="python")[0])
            hand = arms.frame_id(f"{side}_hand")
            pose, jacobian = kinematics.pose(hand), kinematics.jacobian(hand)
            worst["pose"] = max(
                worst["pose"],
                np.abs(pose.rotation - htm_ub[:3, :3]).max(),
                np.abs(pose.position - htm_ub[:3, 3]).max(),
            )
            own, other = jacobian[:, joints], np.delete(jacobian, np.arange(6)[joints], axis=1)
            worst["jacobian"] = max(worst["jacobian"], np.abs(own - jacobian_ub).max())
            assert not other.any(), f"{side}_hand's Jacobian has non-zero columns for the other arm's joints"
    assert worst["pose"] <= 1e-9, f"hand poses differ from uaibot's fkm by {worst['pose']:.3g}"
    assert worst["jacobian"] <= 1e-9, f"hand Jacobians differ from uaibot's jac_geo by {worst['jacobian']:.3g}"


def test_limits_bases_and_start_configuration_are_uaibots_and_example_3s(arms):
    reference = uaibot_arms()
    for side, joints in (("left", slice(0, 3)), ("right", slice(3, 6))):
        limits = np.asarray(reference[side].joint_limit)
        np.testing.assert_allclose(arms.lower[joints], limits[:, 0], atol=1e-12)
        np.testing.assert_allclose(arms.upper[joints], limits[:, 1], atol=1e-12)
    np.testing.assert_array_equal(arms.initial_positions, LEFT_START + RIGHT_START)
    kinematics = Kinematics(arms)
    kinematics.update(arms.initial_positions)
    reference["left"].add_ani_frame(0, q=LEFT_START)
    reference["right"].add_ani_frame(0, q=RIGHT_START)
    for side in ("left", "right"):
        base = kinematics.placement(arms.frame_id(f"{side}_arm_base")).homogeneous
        np.testing.assert_allclose(base, np.asarray(reference[side].htm), atol=1e-12, err_msg=f"{side} arm base")
        hand = kinematics.placement(arms.frame_id(f"{side}_hand")).homogeneous
        np.testing.assert_allclose(hand, np.asarray(reference[side].fkm(mode="python")), atol=1e-12)
    # the ball's width: the hands start about 0.30 m apart along y
    s_ED0 = RelativePositionTask.from_configuration(arms, "left_hand", "right_hand").offset
    np.testing.assert_allclose(s_ED0, [-0.000185, -0.301669, 0.000100], atol=1e-6)


# Example 3 -------------------------------------------------------------------------------


def example_3_in_core(robot: RobotModel, enforce_limits: bool = False) -> ClosedLoopRun:
    """The notes' Example 3 on the core loop: r = [r_A; r_B], F(r) = -5 r, eps = 1e-3, 12 s.

    s_bd(t) = [0.35, R cos(w t), 0.6 + R sin(w t)], R = 0.05 m, w = 2 pi / 3 rad/s: a circle in
    the yz plane about [0.35, 0, 0.6]. s_ED0 is the hands' offset at the start.
    """
    sim = SimulatedRobot(robot, DT, enforce_limits=enforce_limits)
    task = StackedTask(
        [
            RelativePositionTask.from_configuration(robot, "left_hand", "right_hand", sim.q),
            MidpointTask(robot, "left_hand", "right_hand"),
        ]
    )
    law = KinematicControlLaw(task, LinearControl(5.0), damping=1e-3)
    ball = Circle(radius=0.05, center=[0.35, 0.0, 0.6], angular_speed=2 * np.pi / 3, plane="yz")
    return run_closed_loop(law, sim, ball.sample, CYCLES)


@pytest.fixture(scope="module")
def example_3(arms) -> ClosedLoopRun:
    return example_3_in_core(arms)


def test_example_3_core_loop_equals_uaibot_at_every_step(example_3):
    expected = uaibot_reference.example_3(lambda r: uaibot_reference.linear_F(r, K=5.0))
    assert example_3.positions.shape == expected.shape == (CYCLES + 1, 6)
    deviation = np.max(np.abs(example_3.positions - expected), axis=1)
    worst_step = int(np.argmax(deviation))
    assert deviation.max() <= 1e-6, f"|q - q_uaibot| = {deviation.max():.3g} at step {worst_step}"


def test_example_3_ripples_with_the_circle_and_never_settles_below_1e_3(example_3):
    """As ROBOTS.md says: not every |r_i| stays below 1e-3. After the first lap the error repeats
    with the circle's period (3 s), peaking near 3 mm each lap; the hands keep the ball."""
    assert settle_time(example_3) is None
    magnitude = np.abs(example_3.task_values)
    lap = 300  # 3 s
    peaks = [magnitude[k * lap : (k + 1) * lap].max() for k in range(1, CYCLES // lap)]
    assert min(peaks) > 1e-3, f"the ripple's peaks per lap are {peaks}"
    np.testing.assert_allclose(peaks, peaks[0], rtol=1e-3, err_msg="the ripple is not periodic")
    np.testing.assert_allclose(
        magnitude[2 * lap : 3 * lap], magnitude[3 * lap : 4 * lap], atol=1e-8, err_msg="lap 3 differs from lap 4"
    )
    assert magnitude[lap:, :3].max() < 2e-3, "the hands' offset drifts more than 2 mm: the ball would fall"


def test_example_3_stays_within_the_velocity_and_position_limits(arms, example_3):
    """Limits never bite: with enforce_limits the run is the same."""
    assert np.all(np.abs(example_3.commands) < arms.velocity_limit)
    assert np.all((example_3.positions > arms.lower) & (example_3.positions < arms.upper))
    np.testing.assert_array_equal(example_3_in_core(arms, enforce_limits=True).positions, example_3.positions)
