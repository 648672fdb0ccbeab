"""Example 3 through the graph: one sim with both Darwin Mini arms, one controller with the
stacked relative + midpoint task (from config/darwin_mini_example3.yaml), and the ball's circle
from circle_publisher reproduce UAIBot's own run step for step."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import uaibot_reference
from graph import parameters
from sensor_msgs.msg import JointState

from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.messages import time_ns
from task_publishers.circle import CirclePublisherNode

CONFIG = Path(__file__).resolve().parents[1] / "config" / "darwin_mini_example3.yaml"
CYCLES = 1200


def test_example_3_through_the_lockstep_graph_equals_uaibot_at_every_step(graph):
    states: dict[int, np.ndarray] = {}
    graph.node("monitor").create_subscription(
        JointState, "joint_states", lambda m: states.setdefault(time_ns(m.header.stamp), np.array(m.position)), 100
    )
    sim = graph.add(RobotSimNode, robot="darwin_mini_arms", mode="lockstep", enforce_joint_limits=False)
    from_file = ["--ros-args", "--params-file", str(CONFIG)]
    for node_class in (KinematicControllerNode, CirclePublisherNode):
        node = node_class(context=graph.context, cli_args=from_file, parameter_overrides=parameters(use_sim_time=True))
        graph.nodes.append(node)
        graph.executor.add_node(node)
    controller = graph.nodes[-2]
    assert controller.get_parameter("hands_apart.type").value == "relative_position"
    graph.spin_until(lambda: sim.sim.steps >= CYCLES, 240, f"{CYCLES} lockstep steps")  # a hang guard: 90 s seen
    graph.spin_until(lambda: len(states) > CYCLES, 10, "the last state")
    positions = np.array([states[k * sim.sim.dt_ns] for k in range(CYCLES + 1)])
    expected = uaibot_reference.example_3(lambda r: uaibot_reference.linear_F(r, K=5.0))
    deviation = np.max(np.abs(positions - expected), axis=1)
    assert deviation.max() <= 1e-6, f"|q - q_uaibot| = {deviation.max():.3g} at step {int(np.argmax(deviation))}"
    print(f"Example 3 through the graph: max |q - q_uaibot| = {deviation.max():.3g} over {CYCLES} steps")
    assert controller.law.task.component_names[0].startswith("hands_apart.")
