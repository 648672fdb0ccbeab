"""The lockstep graph equals the core loop to the bit also when the controller step's other
parts act: the velocity limit binds, the supervisor stops the robot, a stall is detected and
recovered from. Both sides build the same ControllerStep from the same parameters."""

from __future__ import annotations

import dataclasses
import itertools
import re
from pathlib import Path

import numpy as np
import pytest
from test_graph_lockstep import run_lockstep_graph

from control_core.model.robot_model import Kinematics, RobotModel
from graph_tools.examples import EXAMPLES, Example, run_in_core, trajectory_for
from kinematic_controller.node import KinematicControllerNode

ROBOTS = Path(__file__).resolve().parents[1] / "config" / "robots"
KR5 = RobotModel.shipped("kuka_kr5")


def slow_kr5(factor: float) -> str:
    """The KR5's URDF with every joint's velocity limit multiplied by `factor`."""
    urdf = (ROBOTS / "kuka_kr5.urdf").read_text()
    return re.sub(r'velocity="([0-9.eE+-]+)"', lambda m: f'velocity="{float(m.group(1)) * factor!r}"', urdf)


def with_parameters(example: Example, controller: dict | None = None, sim: dict | None = None) -> Example:
    return dataclasses.replace(
        example, controller={**example.controller, **(controller or {})}, sim={**example.sim, **(sim or {})}
    )


def controller_of(graph) -> KinematicControllerNode:
    return next(node for node in graph.nodes if isinstance(node, KinematicControllerNode))


def assert_graph_equals_core(graph, example: Example):
    """Run both; assert q_k and r_k equal to the bit. Returns the core run and the graph's controller."""
    expected = run_in_core(example)
    positions, task_values, _ = run_lockstep_graph(graph, example)
    deviation = float(np.max(np.abs(positions - expected.positions)))
    np.testing.assert_array_equal(positions, expected.positions)
    np.testing.assert_array_equal(task_values, expected.task_values)
    print(f"\n{example.name}: max |q_graph - q_core| = {deviation}")
    return expected, controller_of(graph)


def test_graph_equals_core_while_the_velocity_limit_binds(graph):
    """Example 2 with limit_velocity on (the default) and every URDF velocity limit at 30 %."""
    slow = slow_kr5(0.3)
    example = with_parameters(EXAMPLES["example2_linear"], {"robot_description": slow}, {"robot_description": slow})
    run, controller = assert_graph_equals_core(graph, example)
    bound = int(np.sum(run.velocity_scales < 1.0))
    print(f"the limit bound at {bound} of {example.cycles} steps, least scale {run.velocity_scales.min():.3g}")
    assert bound > 50, f"the limit bound at only {bound} steps; the test needs it to act"
    assert controller.law is not None and np.all(controller.robot.velocity_limit < KR5.velocity_limit)


def sphere_on_example_1_path() -> list[float]:
    """x, y, z, radius of a 5 cm sphere half-way between the tool's start and Example 1's target."""
    example = EXAMPLES["example1_linear"]
    kinematics = Kinematics(KR5)
    start = kinematics.placement(KR5.frame_id("tool0")).translation.copy()
    target = trajectory_for(example, KR5, KR5.initial_positions).sample(0.0).position
    return [*(0.5 * (start + target)).tolist(), 0.05]


def test_graph_equals_core_when_the_supervisor_stops_the_robot(graph, capfd):
    example = with_parameters(EXAMPLES["example1_linear"], {"supervise": True, "obstacles": sphere_on_example_1_path()})
    run, controller = assert_graph_equals_core(graph, example)
    stops = int(np.sum(run.supervisor_stops))
    first = int(np.argmax(run.supervisor_stops))
    print(
        f"supervisor stops: {stops} (core), {controller.supervisor.stop_count} (graph), first at t = {run.time[first]}"
    )
    assert stops > 100, f"the supervisor stopped only {stops} commands"
    assert controller.supervisor.stop_count == stops
    np.testing.assert_array_equal(run.positions[-1], run.positions[first + 1])  # stopped there for good
    assert capfd.readouterr().err.count("supervisor stops the robot") == 1  # logged once, at the transition


def test_graph_equals_core_through_a_stall_and_its_recovery(graph, capfd):
    """The two-link arm stretched along x, the target straight behind the base: J_r^T r = 0,
    the law commands 0 for ever; failure detection moves it at random and it reaches the target."""
    example = Example(
        "two_link_stretched_target_behind",
        1500,
        {"robot": "two_link_planar", "task": "position", "failure_detection": True},
        "constant_pose_publisher",
        {"position": [-1.0, 0.0, 0.0]},
        {"robot": "two_link_planar", "dt": 0.01, "initial_positions": [0.0, 0.0]},
    )
    run, controller = assert_graph_equals_core(graph, example)
    states = list(run.recovery_states)
    stalls = sum(1 for a, b in itertools.pairwise(states) if a != "stalled" and b == "stalled")
    recoveries = sum(1 for a, b in itertools.pairwise(states) if a == "recovering" and b == "tracking")
    recovery = controller.recovery
    print(f"stalls {stalls}, recoveries {recoveries} (core); {recovery.stall_count}, {recovery.recovery_count} (graph)")
    assert states[0] == "tracking" and stalls >= 1 and recoveries >= 1
    assert (recovery.stall_count, recovery.recovery_count) == (stalls, recoveries)
    assert np.linalg.norm(run.task_values[-1]) < 1e-3, "the recovered arm should reach the target"
    log = capfd.readouterr().err
    for transition in ("tracking -> stalled", "stalled -> recovering", "recovering -> tracking"):
        assert log.count(f"task error {transition}") == stalls, transition


@pytest.mark.parametrize("output_interface", ["position", "effort"])
def test_graph_equals_core_on_the_position_and_effort_interfaces(graph, output_interface):
    """Example 1 through the position output (q_d = q_0 + integral of u) and the effort output
    (computed torque on the sim's rigid-body dynamics): the same step and the same sim, to the bit."""
    example = with_parameters(EXAMPLES["example1_linear"], {"output_interface": output_interface})
    run, _ = assert_graph_equals_core(graph, example)
    assert np.max(np.abs(run.task_values[-1])) < 1e-3, f"{output_interface}: Example 1 not reached"
