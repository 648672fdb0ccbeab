"""A refused parameter set changes nothing: every parameter reads its old value, the node
keeps running (its timers fire without exceptions), and a state gets the old law's command
to the bit, the same as a fresh node with the old values computes."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from control_core.model.robot_model import RobotModel
from control_core.references.pose_reference import PoseReference
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.messages import pose_stamped, time_msg

KR5 = RobotModel.shipped("kuka_kr5")
TARGET = PoseReference(np.array([0.3, 0.4, 0.5]), np.eye(3))
STATES = [KR5.initial_positions + 0.05, KR5.initial_positions + 0.1]  # at t = 0 and 10 ms

# group: (base parameters, good changes, bad changes); good + bad are set together and refused.
CONTROLLER_CASES: dict[str, tuple[dict[str, Any], dict[str, Any], dict[str, Any]]] = {
    "unknown end effector (issue 9)": ({}, {"gain": 5.0}, {"end_effector_frame": "gripper"}),
    "three-number obstacles (issue 9)": ({}, {"gain": 5.0}, {"supervise": True, "obstacles": [1.0, 2.0, 3.0]}),
    "task": ({}, {"task": "partial_pose"}, {"aligned_axes": "xq"}),
    "control function": ({}, {"control_function": "saturated"}, {"control_function": "cubic"}),
    "gains": ({}, {"gain": 5.0, "saturation": 0.5}, {"tolerance": -1.0}),
    "damping": ({}, {"damping": 0.01}, {"damping": 0.0, "singularity_robust": False, "gain": 3.0}),
    "singularity robust": (
        {},
        {"singularity_robust": True, "damping_threshold": 0.1},
        {"damping": 0.0, "damping_max": 0.0},
    ),
    "secondary objective": ({}, {"secondary_objective": "joint_centring"}, {"secondary_objective": "dance"}),
    "velocity limit": ({}, {"limit_velocity": False}, {"convergence_tolerance": -1.0}),
    "failure detection": ({}, {"failure_detection": True, "stall_window": 2.0}, {"stall_min_decrease": 1.5}),
    "supervised frames": ({}, {"supervise": True}, {"supervised_frames": ["gripper"]}),
    "joint limit margin": ({}, {"supervise": True, "safety_distance": 0.1}, {"joint_limit_margin": 5.0}),
    "read-only output": ({}, {"gain": 5.0}, {"output_interface": "position"}),
    "effort gains": ({"output_interface": "effort"}, {"effort_kp": 100.0}, {"effort_kd": -1.0}),
    "position output": ({"output_interface": "position"}, {"gain": 4.0}, {"end_effector_frame": "gripper"}),
    "force control": ({}, {"force_control": "admittance"}, {"admittance.mass": [0.0] * 6}),
    "hybrid gains": (
        {"force_control": "hybrid"},
        {"hybrid.proportional_gain": [1e-3] * 6},
        {"hybrid.integral_gain": [-1.0] * 6},
    ),
    "impedance frame": (
        {"output_interface": "effort", "force_control": "impedance"},
        {"impedance.stiffness": [100.0] * 6},
        {"control.frame.id": "moon"},
    ),
}


def parameter_list(values: dict[str, Any]) -> list[Parameter]:
    return [Parameter(name, value=value) for name, value in values.items()]


def every_parameter(node) -> dict[str, Any]:
    """Each parameter as rclpy holds it (an empty array declared without a value reads None),
    and as the node uses it."""
    return {name: (node.get_parameter_or(name).value, value) for name, value in node.parameter_values.items()}


def joint_state(q: np.ndarray, stamp_ns: int) -> JointState:
    message = JointState(name=KR5.joint_names, position=q.tolist(), velocity=[0.0] * KR5.nq)
    message.header.stamp = time_msg(stamp_ns)
    return message


def command_for(node, q: np.ndarray, stamp_ns: int) -> np.ndarray:
    """The command the controller publishes for the state q (its callback, as the executor calls it)."""
    sent = []
    publisher, node.command_publisher.publisher = node.command_publisher.publisher, Recorder(sent)
    try:
        node.on_joint_states(joint_state(q, stamp_ns))
    finally:
        node.command_publisher.publisher = publisher
    assert len(sent) == 1, f"{len(sent)} commands for the state at {stamp_ns} ns"
    return sent[0]


class Recorder:
    """Stands in for the command topic's rclpy publisher: keeps the values that would be sent."""

    def __init__(self, sent: list[np.ndarray]) -> None:
        self.sent = sent

    def publish(self, data: bytes) -> None:
        self.sent.append(np.array(deserialize_message(data, Float64MultiArray).data))


def started_controller(graph, base: dict[str, Any]) -> tuple[KinematicControllerNode, np.ndarray]:
    """A controller with a target and its first state answered; returns it and that command.

    On sim time, as in lockstep: in wall time the tests' 1.2 s pause between two states would
    make the second one a new state stream (a restarted sim), which starts the output over."""
    node = graph.add(KinematicControllerNode, use_sim_time=True, **base)
    node.on_target_pose(pose_stamped(TARGET, 0, "base_link"))
    return node, command_for(node, STATES[0], 0)


@pytest.mark.parametrize("group", sorted(CONTROLLER_CASES))
def test_a_refused_controller_set_leaves_everything_as_it_was(graph, group):
    base, good, bad = CONTROLLER_CASES[group]
    node, first = started_controller(graph, base)
    before = every_parameter(node)
    result = node.set_parameters_atomically(parameter_list({**good, **bad}))
    assert not result.successful, f"{group}: the set {good} + {bad} was accepted"
    assert result.reason, f"{group}: refused without a reason"
    assert every_parameter(node) == before, f"{group}: parameters changed by a refused set"
    graph.spin_for(0.35)  # the manipulability timer (10 Hz, which the refused frame once killed) fires; report() below
    assert node.report()[0] != 2, node.report()  # not ERROR
    command = command_for(node, STATES[1], 10_000_000)

    fresh, fresh_first = started_controller(graph, base)  # the old values, never changed
    np.testing.assert_array_equal(first, fresh_first)
    np.testing.assert_array_equal(command, command_for(fresh, STATES[1], 10_000_000), err_msg=group)
    # The good part alone is accepted, and changes the command (so the comparison above can see a change).
    assert fresh.set_parameters_atomically(parameter_list(good)).successful, f"{group}: {good} refused alone"


def test_an_unknown_end_effector_set_alone_does_not_kill_the_manipulability_timer(graph):
    """issue 9: the refused frame stayed in use; the timer raised UnknownFrame once a state had come."""
    node, _ = started_controller(graph, {})
    published = []
    graph.node("monitor").create_subscription(Float64MultiArray, "manipulability", published.append, 10)
    (result,) = node.set_parameters([Parameter("end_effector_frame", value="gripper")])
    assert not result.successful and "gripper" in result.reason
    assert node.end_effector_frame == "tool0" and node.get_parameter_or("end_effector_frame").value == ""
    graph.spin_until(lambda: len(published) >= 3, 5, "three manipulability messages after the refused set")


def test_the_law_keeps_its_gain_after_a_refused_supervision_set(graph):
    """issue 9: gain 5 with a three-number `obstacles` was refused, yet the law ran with gain 5."""
    node, _ = started_controller(graph, {})
    law = node.law
    assert not node.set_parameters_atomically(
        parameter_list({"gain": 5.0, "supervise": True, "obstacles": [1.0, 2.0, 3.0]})
    ).successful
    assert node.law is law and node.law.control_function.gain == 2.0 and node.supervisor is None


def test_an_accepted_change_is_logged_as_old_to_new(graph, capfd):
    node, _ = started_controller(graph, {})
    assert node.set_parameters_atomically(parameter_list({"gain": 5.0})).successful
    assert "gain: 2.0 -> 5.0" in capfd.readouterr().err


# robot_sim: every live parameter is a timeout or a rate; the rest are read-only.
SIM_CASES: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    "read-only dt": ({"command_timeout": 0.5}, {"dt": 0.02}),
    "read-only robot": ({"lockstep_tf_rate": 10.0}, {"robot": "two_link_planar"}),
    "rates out of range": ({"lockstep_tf_rate": 10.0}, {"lockstep_resend_period": 0.0}),
    "timeout out of range": ({"lockstep_resend_period": 0.5}, {"command_timeout": -1.0}),
    "read-only limits": ({"command_timeout": 0.5}, {"enforce_joint_limits": False}),
}
VELOCITY = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6]


def stepped_sim(graph) -> RobotSimNode:
    sim = graph.add(RobotSimNode, mode="lockstep", robot="kuka_kr5")
    sim.on_command(*velocity_interface(sim), VELOCITY)
    return sim


def velocity_interface(sim: RobotSimNode):
    from control_core.simulation.simulator import Interface

    return Interface.VELOCITY, sim.sim.set_velocity_command


@pytest.mark.parametrize("group", sorted(SIM_CASES))
def test_a_refused_sim_set_leaves_everything_as_it_was(graph, group):
    good, bad = SIM_CASES[group]
    sim = stepped_sim(graph)
    before, sim_object = every_parameter(sim), sim.sim
    assert not sim.set_parameters_atomically(parameter_list({**good, **bad})).successful, group
    assert every_parameter(sim) == before and sim.sim is sim_object, group
    graph.spin_for(0.6)  # the lockstep resend timer (0.25 s) and diagnostics fire
    sim.on_command(*velocity_interface(sim), VELOCITY)
    fresh = stepped_sim(graph)
    fresh.on_command(*velocity_interface(fresh), VELOCITY)
    assert sim.sim.steps == fresh.sim.steps == 2
    np.testing.assert_array_equal(sim.sim.q, fresh.sim.q, err_msg=group)
    assert fresh.set_parameters_atomically(parameter_list(good)).successful, f"{group}: {good} refused alone"
