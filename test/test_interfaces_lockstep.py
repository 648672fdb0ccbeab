"""Example 1's target reached through each of the sim's four interfaces, in lockstep."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState

from control_core.model.robot_model import Kinematics, RobotModel
from graph_tools.examples import EXAMPLES, controller_for, trajectory_for
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.messages import pose_stamped, time_ns
from task_publishers.constant_pose import ConstantPosePublisherNode

EXAMPLE = EXAMPLES["example1_linear"]
KR5 = RobotModel.shipped("kuka_kr5")


def task_error(q: np.ndarray) -> np.ndarray:
    """Example 1's r at q, computed from the published joint positions."""
    kinematics = Kinematics(KR5)
    kinematics.update(KR5.initial_positions)
    target = trajectory_for(EXAMPLE, KR5, KR5.initial_positions).sample(0.0)
    kinematics.update(q)
    return controller_for(EXAMPLE, KR5, KR5.initial_positions).law.task.evaluate(kinematics, target).value


def record_states(graph) -> dict[int, np.ndarray]:
    states: dict[int, np.ndarray] = {}
    graph.node("monitor").create_subscription(
        JointState, "joint_states", lambda m: states.setdefault(time_ns(m.header.stamp), np.array(m.position)), 100
    )
    return states


def run_through_controller(graph, output_interface: str, cycles: int, **controller) -> np.ndarray:
    states = record_states(graph)
    sim = graph.add(RobotSimNode, mode="lockstep", **EXAMPLE.sim)
    graph.add(
        KinematicControllerNode,
        use_sim_time=True,
        output_interface=output_interface,
        **EXAMPLE.controller,
        **controller,
    )
    graph.add(ConstantPosePublisherNode, use_sim_time=True, **EXAMPLE.publisher_parameters)
    graph.spin_until(lambda: sim.sim.steps >= cycles, 120, f"{cycles} lockstep steps")
    graph.spin_until(lambda: len(states) > cycles, 10, "the last state")
    return np.array([states[k * sim.sim.dt_ns] for k in range(cycles + 1)])


@pytest.fixture(scope="module")
def velocity_run():
    from graph import Graph

    with Graph() as graph:
        return run_through_controller(graph, "velocity", EXAMPLE.cycles)


def test_velocity_interface_reaches_the_pose(velocity_run):
    assert np.max(np.abs(task_error(velocity_run[-1]))) < 1e-3


def test_position_interface_through_the_adapter_moves_exactly_as_the_velocity_one(graph, velocity_run):
    """q_d = q_0 + integral of u on an ideal position interface: the same run, step for step."""
    positions = run_through_controller(graph, "position", EXAMPLE.cycles)
    np.testing.assert_allclose(positions, velocity_run, rtol=0, atol=1e-12)
    assert np.max(np.abs(task_error(positions[-1]))) < 1e-3


def test_effort_interface_by_computed_torque_reaches_the_pose(graph):
    positions = run_through_controller(graph, "effort", 800)
    error = np.max(np.abs(task_error(positions[-1])))
    assert error < 1e-3, f"max |r_i| = {error:.3g} after 8 s on the effort interface"


def test_pose_interface_solves_ik_in_the_sim_and_reaches_the_pose(graph):
    states = record_states(graph)
    sim = graph.add(RobotSimNode, mode="lockstep", **EXAMPLE.sim)
    target = trajectory_for(EXAMPLE, KR5, KR5.initial_positions).sample(0.0)
    client = graph.node("pose_client")
    poses = client.create_publisher(PoseStamped, "pose_command", 10)
    # A client streams its pose command, one per state, as a vendor's pose interface is driven.
    client.create_subscription(JointState, "joint_states", lambda m: poses.publish(pose_stamped(target, 0, "")), 10)
    graph.spin_until(lambda: sim.sim.steps >= 200, 60, "200 lockstep steps on the pose interface")
    error = np.max(np.abs(task_error(sim.sim.q)))
    assert error < 1e-3, f"max |r_i| = {error:.3g} on the pose interface"
    assert sim.sim.interface.value == "pose" and sim.sim.counters.rejected == 0
    assert len(states) > 1


@pytest.mark.parametrize("output_interface", ["velocity", "position"])
def test_with_realistic_drives_the_kinematic_controller_still_reaches_the_pose(graph, output_interface):
    """Cascaded drives on the KR5's dynamics lag and saturate; the task-space loop closes around them."""
    states = record_states(graph)
    sim = graph.add(RobotSimNode, mode="lockstep", lower_level_control=True, **EXAMPLE.sim)
    graph.add(KinematicControllerNode, use_sim_time=True, output_interface=output_interface, **EXAMPLE.controller)
    graph.add(ConstantPosePublisherNode, use_sim_time=True, **EXAMPLE.publisher_parameters)
    graph.spin_until(lambda: sim.sim.steps >= 800, 120, "800 lockstep steps")
    error = np.max(np.abs(task_error(sim.sim.q)))
    assert error < 1e-3, f"max |r_i| = {error:.3g} after 8 s with drives on the {output_interface} interface"
    assert sim.sim.drives is not None and np.all(np.abs(sim.sim.effort) <= KR5.effort_limit)
    assert len(states) >= 800
