"""The controller's singularity-robust damping, null-space objective and manipulability topic."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from graph import Graph, parameters
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from test_singularity import inward_along_the_lost_directions, straight_elbows

from control_core.control.priorities import JointCentring, PrioritizedControlLaw
from control_core.control.singularity import AdaptiveDampingLaw
from control_core.model.manipulability import frame_manipulability
from control_core.model.robot_model import Kinematics, RobotModel
from graph_tools.examples import EXAMPLES
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.messages import time_ns
from task_publishers.constant_pose import ConstantPosePublisherNode

EXAMPLE = EXAMPLES["example1_linear"]
#: [s] a hang guard on the lockstep runs, not a judgement: 4000 steps took 45 s serially on a
#: loaded machine and 61 s with four xdist workers beside them.
LOCKSTEP_GUARD = 180.0
KR5 = RobotModel.shipped("kuka_kr5")


def run_example_1(graph, cycles: int, sim_dt: float = EXAMPLE.sim["dt"], **controller):
    sim = graph.add(RobotSimNode, mode="lockstep", **{**EXAMPLE.sim, "dt": sim_dt})
    node = graph.add(KinematicControllerNode, use_sim_time=True, **{**EXAMPLE.controller, **controller})
    graph.add(ConstantPosePublisherNode, use_sim_time=True, **EXAMPLE.publisher_parameters)
    graph.spin_until(lambda: sim.sim.steps >= cycles, LOCKSTEP_GUARD, f"{cycles} lockstep steps")
    return node, sim


def test_singularity_robust_damping_reports_sigma_min_at_the_kr5s_singular_wrist(graph):
    """UAIBot's q0 has q5 = 0: the wrist is singular and the damping is raised, and said so."""
    controller, _ = run_example_1(graph, 1, singularity_robust=True, damping_threshold=0.05)
    assert isinstance(controller.law, AdaptiveDampingLaw)
    _, message, values = controller.report()
    assert float(values["sigma_min"]) < 0.05 and float(values["damping_used"]) > controller.law.adaptive_damping.eps_0
    assert "singularity" in message, message


def test_singularity_robust_damping_still_reaches_example_1s_pose(graph):
    """Example 1 itself (full pose, from the singular wrist): every |r_i| < 1e-3 from 3.38 s (the
    constant law: 3.03 s), 2.3e-4 at 8 s. sigma_min is that of the tool's J_geo: measured on J_r,
    whose axis rows vanish at their goal, the raised damping left 2.8e-3 after 8 s."""
    controller, _ = run_example_1(graph, 800, singularity_robust=True)
    assert np.max(np.abs(controller.last_task_value)) < 1e-3
    assert float(controller.report()[2]["damping_used"]) == controller.law.adaptive_damping.eps_0


@pytest.mark.parametrize("objective", ["joint_centring", "limit_distance", "manipulability"])
def test_a_null_space_objective_is_chosen_by_parameter_and_the_position_task_still_converges(graph, objective):
    controller, _ = run_example_1(graph, 600, task="position", secondary_objective=objective, secondary_gain=0.3)
    assert isinstance(controller.law, PrioritizedControlLaw)
    assert np.max(np.abs(controller.last_task_value)) < 1e-3


#: UAIBot's q0 with the wrist turned off centre (as in test_priorities.py): room for the null space.
REACH_START = [1.57, -1.57, 0.0, 1.2, 0.9, 2.0]


def run_recording_joint_states(cycles: int, **controller) -> np.ndarray:
    """Example 1's offset for the position task from REACH_START at 1 kHz in lockstep, in a graph
    of its own: q_k of every joint_states the sim published, shape (cycles + 1, 6), one per stamp:
    the sim repeats q_0 while it waits for the first command (0.25 s, more on a loaded machine)."""
    positions: dict[int, np.ndarray] = {}
    with Graph() as graph:
        graph.node("monitor").create_subscription(
            JointState,
            "joint_states",
            lambda message: positions.setdefault(time_ns(message.header.stamp), np.array(message.position)),
            10000,
        )
        sim = graph.add(RobotSimNode, mode="lockstep", robot="kuka_kr5", dt=0.001, initial_positions=REACH_START)
        graph.add(KinematicControllerNode, use_sim_time=True, **{**EXAMPLE.controller, **controller})
        graph.add(ConstantPosePublisherNode, use_sim_time=True, **EXAMPLE.publisher_parameters)
        graph.spin_until(lambda: sim.sim.steps >= cycles and len(positions) > cycles, LOCKSTEP_GUARD, f"{cycles} steps")
    return np.array([positions[stamp] for stamp in sorted(positions)][: cycles + 1])


def position_errors(positions: np.ndarray) -> np.ndarray:
    """r(q_k) = p(q_k) - p_d for Example 1's offset from positions[0], shape (k, 3)."""
    kinematics, tool = Kinematics(KR5), KR5.frame_id("tool0")
    kinematics.update(positions[0])
    target = kinematics.pose(tool).position + EXAMPLE.publisher_parameters["position"]
    errors = []
    for q in positions:
        kinematics.update(q)
        errors.append(kinematics.pose(tool).position - target)
    return np.array(errors)


def test_robust_damping_with_eps_0_zero_and_a_null_space_objective_leave_the_task_as_the_single_task_run(graph):
    """The combination through the node: singularity_robust with damping 0 (J_r^+ wherever
    sigma_min >= damping_threshold), joint_centring in the null space, KR5 at 1 kHz for 4 s. The
    task's error over the whole reach (0.47 m; every |r_i| < 1e-3 after 2.85 s = ln(300) / 2, as
    F = -2 r asks) stays within 1e-6 of the run without the objective (measured 5.4e-7; 5.4e-6
    at dt = 10 ms in the core loop: the Euler step's second order, which halves with dt), while
    the centring measure ends 12 % lower (0.425 against 0.482)."""
    cycles = 4000
    robust = {"task": "position", "singularity_robust": True, "damping": 0.0, "damping_threshold": 0.05}
    single = run_recording_joint_states(cycles, **robust)
    prioritized = run_recording_joint_states(cycles, secondary_objective="joint_centring", secondary_gain=0.4, **robust)
    single_errors, prioritized_errors = position_errors(single), position_errors(prioritized)
    deviation = np.abs(prioritized_errors - single_errors).max()
    assert np.abs(single_errors[0]).max() == pytest.approx(0.3) and np.abs(single_errors[-1]).max() < 1e-3
    assert deviation <= 1e-6, f"the task's error differs from the single-task run by {deviation:.3g}"
    centring = JointCentring(KR5, 0.4)
    measures = []
    for q in (single[-1], prioritized[-1]):
        kinematics = Kinematics(KR5)
        kinematics.update(q)
        measures.append(centring.measure(kinematics))
    assert measures[1] <= 0.9 * measures[0], f"centring measure {measures[0]:.4f} (single) -> {measures[1]:.4f}"


def test_damping_0_without_robust_damping_is_refused_with_a_reason(graph):
    with pytest.raises(ValueError, match="damping 0 needs singularity_robust"):
        KinematicControllerNode(context=graph.context, parameter_overrides=parameters(damping=0.0))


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
    assert received[-1].shape == (7,)
    np.testing.assert_allclose(received[-1][1:4], expected.ellipsoid.semi_axes, atol=1e-12)
    sigma = np.linalg.svd(kinematics.jacobian(KR5.frame_id("tool0"))[:3], compute_uv=False)
    np.testing.assert_allclose(received[-1][4:], 1.0 / sigma, rtol=1e-10)
    assert received[-1][0] == pytest.approx(expected.measure) and received[-1][0] > 0.0


DARWIN = RobotModel.shipped("darwin_mini_arms")
EXAMPLE_3_CONFIG = Path(__file__).resolve().parents[1] / "config" / "darwin_mini_example3.yaml"


@pytest.mark.parametrize("failure_detection", [False, True], ids=["robust_damping_only", "with_failure_detection"])
def test_darwin_from_straight_elbows_through_the_node_the_stall_is_reported_and_the_remedy_gets_out(
    graph, failure_detection
):
    """Example 3's controller (config/darwin_mini_example3.yaml) with singularity_robust, both arms
    stretched, the hands' targets 3 cm inside their reach along the arms (J_r^T r = 0: every damped
    law commands 0; test_singularity.py). Robust damping alone: /diagnostics says 'near a
    singularity' with sigma_min 0 and eps 0.011, and |r| stays 0.030 for 8 s. With
    failure_detection: stalled at 1 s, a random motion, then the law: every |r_i| < 1e-3 at 8 s
    (seed 0: from 5.4 s), 1 stall and 1 recovery in /diagnostics."""
    start = straight_elbows(DARWIN)
    offset, midpoint, _ = inward_along_the_lost_directions(DARWIN, start)
    sim = graph.add(RobotSimNode, robot="darwin_mini_arms", mode="lockstep", initial_positions=start.tolist())
    overrides = {
        "use_sim_time": True,
        "hands_apart.offset": offset.tolist(),
        "singularity_robust": True,
        "damping_threshold": 0.05,
        "damping_max": 0.01,
        "failure_detection": failure_detection,
    }
    controller = KinematicControllerNode(
        context=graph.context,
        cli_args=["--ros-args", "--params-file", str(EXAMPLE_3_CONFIG)],
        parameter_overrides=parameters(**overrides),
    )
    graph.nodes.append(controller)
    graph.executor.add_node(controller)
    graph.add(ConstantPosePublisherNode, use_sim_time=True, position=midpoint.tolist(), relative_to_start=False)
    graph.spin_until(lambda: sim.sim.steps >= 800, 60, "800 lockstep steps")
    _, message, values = controller.report()
    error = np.linalg.norm(controller.last_task_value)
    if failure_detection:
        assert np.abs(controller.last_task_value).max() < 1e-3, f"|r| = {error:.3g} after 8 s"
        assert controller.recovery.recovery_count >= 1 and controller.recovery.transitions[0].time == pytest.approx(
            1.0, abs=0.02
        )
        assert values["failure_detection"].startswith("tracking, 1 stalls, 1 recoveries"), values
    else:
        assert error == pytest.approx(0.03, abs=1e-4), f"|r| = {error:.4g} after 8 s"
        assert "near a singularity" in message and float(values["sigma_min"]) < 1e-12, (message, values)
        assert float(values["damping_used"]) == pytest.approx(0.011)
