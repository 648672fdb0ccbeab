"""Lockstep recovers from a lost command or a missed event and never steps twice on a late command.

The sim steps once per command and repeats its state while none comes; the controller,
hearing again a state it has answered, sends that answer again marked with the state's time
(ros_adapters.lockstep). Before, it ignored the repeat: one lost command stopped the graph
for good (measured: a command dropped at step 50 left the sim at step 50 for every one of 4
runs). Here one command is lost, or held back in order until its repeat has come, or every
command arrives with no new-message event, and the run must still equal the core loop to the bit.
joint_trajectory_controller and lqr_controller answer a repeated state the same way (they too
ignored it before): one command lost each, the LQR's run equals the core loop and the trajectory
controller's its own run without the loss, to the bit.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import rclpy
import test_graph_lockstep
import test_lqr_node
import test_trajectory_server
from control_msgs.action import FollowJointTrajectory
from graph import Graph
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from test_codecs import assert_wire_equal
from test_graph_lockstep import run_lockstep_graph

from control_core.control.lqr import LqrRegulator
from graph_tools.examples import EXAMPLES, run_in_core
from robot_sim.node import RobotSimNode
from ros_adapters.codecs import Float64MultiArrayEncoder
from ros_adapters.lockstep import answered_state_ns, repeated_answer

LOST_AT = 40  # the step whose command goes astray
EXAMPLE = dataclasses.replace(
    EXAMPLES["example1_saturated"],
    cycles=120,
    sim={**EXAMPLES["example1_saturated"].sim, "lockstep_resend_period": 0.05},
)


class LosesOneCommand(RobotSimNode):
    """Never receives the first command sent for the state of step `lost_at` (LOST_AT unless set)."""

    lost = 0
    lost_at: int | None = LOST_AT

    def on_command_bytes(self, interface, setter, data):
        if not self.lost and self.sim.steps == self.lost_at:
            self.lost += 1
            return
        super().on_command_bytes(interface, setter, data)


class DelaysOneCommand(RobotSimNode):
    """Receives the command for step LOST_AT, and every one after it, only once a repeat of it
    has come: a slow link that keeps the order."""

    held: list | None = None

    def on_command_bytes(self, interface, setter, data):
        if self.held is None and self.sim.steps == LOST_AT:
            self.held = []
        if self.held is None or self.held is False:
            super().on_command_bytes(interface, setter, data)
            return
        self.held.append((interface, setter, data))
        if answered_state_ns(data) is not None:  # the repeat came: deliver all, in order
            held, self.held = self.held, False
            for command in held:
                super().on_command_bytes(*command)


class HearsNoVelocityEvents(RobotSimNode):
    """Its velocity_commands subscription belongs to a node no executor spins: every command
    waits there with no new-message event, as one whose event the middleware miscounted."""

    def create_subscription(self, message_type, topic, callback, qos, **kwargs):
        if topic != "velocity_commands":
            return super().create_subscription(message_type, topic, callback, qos, **kwargs)
        self.unspun = rclpy.create_node("unspun", context=self.context)
        return self.unspun.create_subscription(message_type, topic, callback, qos, **kwargs)

    def destroy_node(self):
        self.unspun.destroy_node()
        super().destroy_node()


def test_commands_whose_event_is_missed_are_taken_and_the_run_equals_the_core_loop(graph, monkeypatch):
    """Before, the first such command stopped the graph for good (0 steps)."""
    monkeypatch.setattr(test_graph_lockstep, "RobotSimNode", HearsNoVelocityEvents)
    example = dataclasses.replace(EXAMPLE, cycles=30)  # one step per resend period
    expected = run_in_core(example)
    positions, task_values, sim = run_lockstep_graph(graph, example)
    np.testing.assert_array_equal(positions, expected.positions)
    np.testing.assert_array_equal(task_values, expected.task_values)
    assert sim.commands_found_waiting >= example.cycles
    print(f"{sim.commands_found_waiting} commands taken with no event; steps 0..{example.cycles} equal the core loop")


@pytest.mark.parametrize("sim_class", [LosesOneCommand, DelaysOneCommand])
def test_a_lost_or_late_command_leaves_the_run_equal_to_the_core_loop(graph, monkeypatch, sim_class):
    monkeypatch.setattr(test_graph_lockstep, "RobotSimNode", sim_class)
    expected = run_in_core(EXAMPLE)
    positions, task_values, sim = run_lockstep_graph(graph, EXAMPLE)
    np.testing.assert_array_equal(positions, expected.positions)  # no step lost, none taken twice
    np.testing.assert_array_equal(task_values, expected.task_values)
    repeated = graph.nodes[2].report()[2]["repeated_answers"]  # the controller's /diagnostics
    assert repeated >= 1
    if sim_class is LosesOneCommand:
        assert sim.lost == 1 and sim.repeats_taken == 1 and sim.repeats_ignored == repeated - 1
    else:
        assert sim.held is False and sim.repeats_taken == 0 and sim.repeats_ignored == repeated
    print(
        f"{sim_class.__name__}: {repeated} repeated answers, the sim took "
        f"{sim.repeats_taken} and ignored {sim.repeats_ignored}; steps 0..{EXAMPLE.cycles} equal the core loop"
    )


def test_a_repeated_answer_is_a_float64_multi_array_marked_with_the_state_time():
    values = np.array([0.5, -1.25, 0.0, np.pi, -0.0, 1e-300])
    message = Float64MultiArray(data=values.tolist())
    message.layout.dim = [MultiArrayDimension(label="state_ns=1290000000", size=6, stride=6)]
    data = repeated_answer(values, 1_290_000_000)
    assert_wire_equal(data, serialize_message(message), Float64MultiArray)  # rclpy's own bytes, padding aside
    assert answered_state_ns(data) == 1_290_000_000
    plain = serialize_message(Float64MultiArray(data=values.tolist()))  # ros2_control's command
    assert answered_state_ns(plain) is None
    for label in ("task_error", "state_ns=", "state_ns=12a", "state_ns"):
        other = Float64MultiArrayEncoder.labelled(label, 6).encode(values)
        assert answered_state_ns(other) is None, label
    assert answered_state_ns(b"\x00\x01\x00\x00\x01") is None  # not a message: the command decoder refuses it


def test_lqr_controller_answers_a_repeated_state_again_and_the_run_equals_the_core_loop(graph, monkeypatch):
    """The acrobot balanced at 1 kHz (test_lqr_node.py), the command of step LOST_AT lost."""
    monkeypatch.setattr(test_lqr_node, "RobotSimNode", LosesOneCommand)
    cycles, start, Q, R = 150, test_lqr_node.START, test_lqr_node.Q, test_lqr_node.R
    positions, velocities, torques, sim, controller = test_lqr_node.run_lockstep(
        graph, start, cycles, sim={"lockstep_resend_period": 0.05}, Q=Q, R=R
    )
    core = test_lqr_node.core_run(lambda dyn: LqrRegulator(dyn, test_lqr_node.UPRIGHT, Q, R).torque, start, cycles)
    np.testing.assert_array_equal(positions, core.positions)  # no step lost, none taken twice
    np.testing.assert_array_equal(velocities, core.velocities)
    np.testing.assert_array_equal(torques, core.torques)
    repeated = controller.report()[2]["repeated_answers"]  # its /diagnostics
    assert sim.lost == 1 and sim.repeats_taken == 1 and sim.repeats_ignored == repeated - 1
    print(f"lqr_controller: {repeated} repeated answers, the sim took 1; steps 0..{cycles} equal the core loop")


def test_joint_trajectory_controller_answers_a_repeated_state_again_and_the_goal_runs_as_without_the_loss(
    monkeypatch,
):
    """A MoveIt-like goal on the two-link arm's velocity interface (test_trajectory_server.py),
    run twice in fresh graphs: as it is, and with the command 0.3 s into the motion lost. The
    same states, to the bit."""
    runs = []
    for sim_class in (RobotSimNode, LosesOneCommand):
        monkeypatch.setattr(test_trajectory_server, "RobotSimNode", sim_class)
        monkeypatch.setattr(LosesOneCommand, "lost_at", None)  # set below, once the goal's start is known
        with Graph() as graph:
            rig = test_trajectory_server.Rig(graph, "two_link_planar", "velocity")
            rig.sim.set_parameters([Parameter("lockstep_resend_period", value=0.05)])  # not the Rig's 60 s
            times, positions, velocities = test_trajectory_server.waypoints(rig.model)
            start_ns = rig.latest_ns + round(test_trajectory_server.START_DELAY * 1e9)
            rig.sim.lost_at = (start_ns + 300_000_000) // rig.sim.sim.dt_ns
            goal = test_trajectory_server.moveit_goal(rig.model.joint_names, times, positions, velocities, start_ns)
            handle = rig.send(goal)
            assert rig.latest_ns < start_ns, "the goal was accepted after its start time: raise START_DELAY"
            result = rig.result(handle).result
            assert result.error_code == FollowJointTrajectory.Result.SUCCESSFUL, result.error_string
            elapsed, q = rig.positions_after(start_ns)
            runs.append(q[elapsed <= times[-1] + 0.2])
            repeated = rig.server.report()[2]["repeated_answers"]  # its /diagnostics
        if sim_class is LosesOneCommand:
            assert rig.sim.lost == 1 and rig.sim.repeats_taken == 1 and rig.sim.repeats_ignored == repeated - 1
    np.testing.assert_array_equal(runs[1], runs[0])
    assert np.any(runs[0][30] != runs[0][31])  # the loss was mid-motion
    print(f"joint_trajectory_controller: {repeated} repeated answers, the sim took 1; {len(runs[0])} states as without")
