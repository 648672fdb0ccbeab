"""Through the graph (sim, controller, task publisher in one process, lockstep), the notes'
runs give the core loop's numbers, step for step."""

from __future__ import annotations

import numpy as np
import pytest
from graph import Graph
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from graph_tools.examples import EXAMPLES, run_in_core
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.messages import time_ns
from task_publishers.circle import CirclePublisherNode
from task_publishers.constant_pose import ConstantPosePublisherNode

PUBLISHERS = {"constant_pose_publisher": ConstantPosePublisherNode, "circle_publisher": CirclePublisherNode}


def run_lockstep_graph(graph, example, **publisher_parameters):
    """Start the three nodes for `example`, run its cycles; return q_k and r_k as the topics carried them.

    `publisher_parameters` override the example's task publisher parameters."""
    states: dict[int, np.ndarray] = {}
    errors: list[np.ndarray] = []
    monitor = graph.node("monitor")
    monitor.create_subscription(
        JointState, "joint_states", lambda m: states.setdefault(time_ns(m.header.stamp), np.array(m.position)), 100
    )
    monitor.create_subscription(Float64MultiArray, "task_error", lambda m: errors.append(np.array(m.data)), 100)
    sim = graph.add(RobotSimNode, mode="lockstep", enforce_joint_limits=False, **example.sim)
    graph.add(KinematicControllerNode, use_sim_time=True, **example.controller)
    graph.add(
        PUBLISHERS[example.publisher], use_sim_time=True, **{**example.publisher_parameters, **publisher_parameters}
    )
    graph.spin_until(lambda: sim.sim.steps >= example.cycles, 120, f"{example.cycles} lockstep steps")
    graph.spin_until(lambda: len(states) > example.cycles, 10, "the last joint_states")
    dt_ns = sim.sim.dt_ns
    positions = np.array([states[k * dt_ns] for k in range(example.cycles + 1)])
    return positions, np.array(errors[: example.cycles]), sim


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_lockstep_graph_equals_the_core_loop(graph, name):
    example = EXAMPLES[name]
    expected = run_in_core(example)
    positions, task_values, _ = run_lockstep_graph(graph, example)
    np.testing.assert_array_equal(positions, expected.positions)  # the same step: to the bit
    np.testing.assert_array_equal(task_values, expected.task_values)


@pytest.mark.parametrize("name", ["example1_linear", "example2_linear"])
def test_several_samples_per_reference_message_change_nothing(name):
    """points_per_message 10: one message every 10 ticks, the same run bit for bit as one sample each."""
    example = EXAMPLES[name]
    runs = {}
    for points in (1, 10):  # one graph after the other, each in its own context
        with Graph() as graph:
            positions, task_values, _ = run_lockstep_graph(graph, example, points_per_message=points)
            runs[points] = positions, task_values, graph.nodes[-1].published
    (positions, task_values, messages), (positions_10, task_values_10, messages_10) = runs[1], runs[10]
    np.testing.assert_array_equal(positions_10, positions)
    np.testing.assert_array_equal(task_values_10, task_values)
    expected = run_in_core(example)
    np.testing.assert_allclose(positions_10, expected.positions, rtol=0, atol=1e-9)
    deviation = np.max(np.abs(positions_10 - expected.positions))
    print(f"{name}: max |q - q_core| = {deviation:.3g}; {messages} messages with 1 point, {messages_10} with 10")
    assert messages >= example.cycles and messages_10 <= example.cycles // 10 + 3
