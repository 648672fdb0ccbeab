"""The controller's singularity-robust damping, null-space objective and manipulability topic."""

from __future__ import annotations

import numpy as np
import pytest
from graph import parameters
from std_msgs.msg import Float64MultiArray

from kinematic_control.examples import EXAMPLES
from kinematic_control.manipulability import frame_manipulability
from kinematic_control.robot_model import Kinematics, RobotModel
from kinematic_controller.node import KinematicControllerNode
from kinematic_controller.priorities import PrioritizedControlLaw
from kinematic_controller.singularity import AdaptiveDampingLaw
from robot_sim.node import RobotSimNode
from task_publishers.constant_pose import ConstantPosePublisherNode

EXAMPLE = EXAMPLES["example1_linear"]
KR5 = RobotModel.shipped("kuka_kr5")


def run_example_1(graph, cycles: int, **controller):
    sim = graph.add(RobotSimNode, mode="lockstep", **EXAMPLE.sim)
    node = graph.add(KinematicControllerNode, use_sim_time=True, **{**EXAMPLE.controller, **controller})
    graph.add(ConstantPosePublisherNode, use_sim_time=True, **EXAMPLE.publisher_parameters)
    graph.spin_until(lambda: sim.sim.steps >= cycles, 60, f"{cycles} lockstep steps")
    return node, sim


def test_singularity_robust_damping_reports_sigma_min_at_the_kr5s_singular_wrist(graph):
    """UAIBot's q0 has q5 = 0: the wrist is singular and the damping is raised, and said so."""
    controller, _ = run_example_1(graph, 1, singularity_robust=True, damping_threshold=0.05)
    assert isinstance(controller.law, AdaptiveDampingLaw)
    _, message, values = controller.report()
    assert float(values["sigma_min"]) < 0.05 and float(values["damping_used"]) > controller.law.adaptive_damping.eps_0
    assert "singularity" in message, message


def test_singularity_robust_damping_still_reaches_example_1s_position(graph):
    """On the position task; with the axis rows, whose Jacobian vanishes at their goal, the raised
    damping slows the last millimetres (max |r_i| 2.8e-3 after 8 s on the full pose)."""
    controller, _ = run_example_1(graph, 800, task="position", singularity_robust=True)
    assert np.max(np.abs(controller.last_task_value)) < 1e-3


@pytest.mark.parametrize("objective", ["joint_centring", "limit_distance", "manipulability"])
def test_a_null_space_objective_is_chosen_by_parameter_and_the_position_task_still_converges(graph, objective):
    controller, _ = run_example_1(graph, 600, task="position", secondary_objective=objective, secondary_gain=0.3)
    assert isinstance(controller.law, PrioritizedControlLaw)
    assert np.max(np.abs(controller.last_task_value)) < 1e-3


def test_combining_robust_damping_and_an_objective_is_refused_with_a_reason(graph):
    with pytest.raises(ValueError, match="cannot be combined"):
        KinematicControllerNode(
            context=graph.context,
            parameter_overrides=parameters(singularity_robust=True, secondary_objective="joint_centring"),
        )


def test_manipulability_is_published_for_monitoring(graph):
    received: list[np.ndarray] = []
    graph.node("monitor").create_subscription(
        Float64MultiArray, "manipulability", lambda m: received.append(np.array(m.data)), 10
    )
    controller, sim = run_example_1(graph, 100, manipulability_rate=50.0)
    graph.executor.remove_node(sim)  # the robot stands still from here
    graph.spin_for(0.1)
    received.clear()
    graph.spin_until(lambda: received, 5, "a manipulability message")
    kinematics = Kinematics(KR5)
    kinematics.update(controller.kinematics.q)
    expected = frame_manipulability(kinematics, KR5.frame_id("tool0"))
    assert received[-1].shape == (4,)
    np.testing.assert_allclose(received[-1][1:], expected.ellipsoid.semi_axes, atol=1e-12)
    assert received[-1][0] == pytest.approx(expected.measure) and received[-1][0] > 0.0
