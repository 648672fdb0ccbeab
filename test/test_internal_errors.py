"""Only the input's own errors are bad input. Any other exception in a cycle is a bug: logged
with its traceback, counted as an internal error (ERROR in /diagnostics while the last cycle
failed), and the robot is commanded to stop for that cycle; the node lives on."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from rclpy.logging import LoggingSeverity
from sensor_msgs.msg import JointState
from test_configure_all_or_nothing import KR5, STATES, TARGET, command_for, joint_state

from control_core.simulation.simulator import Interface
from graph_tools.examples import EXAMPLES, trajectory_for
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.messages import pose_stamped, time_ns
from ros_adapters.node_support import ERROR
from task_publishers.constant_pose import ConstantPosePublisherNode

VELOCITY = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6]


class FailOnce:
    """Stands in for a method: raises RuntimeError at the first call, then calls the original."""

    def __init__(self, original) -> None:
        self.original = original
        self.calls = 0

    def __call__(self, *args, **kwargs):
        self.calls += 1
        if self.calls == 1:
            raise RuntimeError("injected fault")
        return self.original(*args, **kwargs)


def controller(graph, **parameters) -> KinematicControllerNode:
    node = graph.add(KinematicControllerNode, **parameters)
    node.on_target_pose(pose_stamped(TARGET, 0, "base_link"))
    return node


def gravity(q: np.ndarray) -> np.ndarray:
    """G(q) [N m] from pinocchio directly."""
    return pin.computeGeneralizedGravity(KR5.model, KR5.model.createData(), q)


@pytest.mark.parametrize(
    ("output_interface", "expected_stop"),
    [("velocity", lambda q: np.zeros(KR5.nq)), ("position", lambda q: q), ("effort", gravity)],
)
def test_a_fault_in_the_law_stops_the_robot_for_one_cycle_and_is_counted(graph, capfd, output_interface, expected_stop):
    node = controller(graph, output_interface=output_interface)
    command_for(node, STATES[0], 0)
    node.controller.law.compute = FailOnce(node.controller.law.compute)

    stop = command_for(node, STATES[1], 10_000_000)  # the faulty cycle still answers the state
    np.testing.assert_allclose(stop, expected_stop(STATES[1]), rtol=0, atol=1e-9)
    assert node.internal_errors.count == 1 and node.rejected["joint_states"] == 0
    level, message, values = node.report()
    assert level == ERROR and "injected fault" in message, message
    assert values["internal_errors"] == 1
    log = capfd.readouterr().err
    assert "Traceback" in log and "RuntimeError: injected fault" in log, log[-2000:]

    graph.spin_for(1.2)  # the timers go on
    command = command_for(node, STATES[1] + 0.01, 20_000_000)  # the next good cycle
    assert np.all(np.isfinite(command))
    assert node.report()[0] != ERROR and node.internal_errors.count == 1


def test_velocity_stop_then_the_same_commands_as_a_node_that_never_failed(graph):
    node, fresh = controller(graph), controller(graph)
    for each in (node, fresh):
        command_for(each, STATES[0], 0)
    node.controller.law.compute = FailOnce(node.controller.law.compute)
    np.testing.assert_array_equal(command_for(node, STATES[1], 10_000_000), np.zeros(KR5.nq))
    np.testing.assert_array_equal(command_for(node, STATES[1], 20_000_000), command_for(fresh, STATES[1], 20_000_000))


def test_a_malformed_state_is_refused_input_not_an_internal_error(graph):
    node = controller(graph)
    bad = joint_state(STATES[0], 0)
    bad.position[2] = math.nan
    node.on_joint_states(bad)
    short = joint_state(STATES[0], 0)
    short.position = short.position[:4]
    node.on_joint_states(short)
    assert node.rejected["joint_states"] == 2 and node.internal_errors.count == 0
    assert node.report()[0] != ERROR


def test_a_fault_in_the_sim_command_path_stops_and_holds_and_the_lockstep_goes_on(graph, capfd):
    sim = graph.add(RobotSimNode, mode="lockstep", robot="kuka_kr5")
    sim.on_command(Interface.VELOCITY, sim.sim.set_velocity_command, VELOCITY)
    q = sim.sim.q.copy()
    faulty = FailOnce(sim.sim.set_velocity_command)
    sim.on_command(Interface.VELOCITY, faulty, VELOCITY)
    assert sim.internal_errors.count == 1 and sim.sim.counters.rejected == 0
    assert sim.sim.steps == 2 and sim.sim.holding
    np.testing.assert_array_equal(sim.sim.q, q)  # stopped where it was
    assert sim.report()[0] == ERROR
    assert "RuntimeError: injected fault" in capfd.readouterr().err
    sim.on_command(Interface.VELOCITY, faulty, VELOCITY)  # the next good command moves it again
    assert sim.sim.steps == 3 and not sim.sim.holding and sim.report()[0] != ERROR


def test_a_fault_in_the_realtime_step_stops_the_robot_and_the_timer_goes_on(graph):
    sim = graph.add(RobotSimNode, mode="realtime", robot="kuka_kr5")
    sim.sim.step = FailOnce(sim.sim.step)
    graph.spin_until(lambda: sim.sim.steps >= 5, 5, "five realtime steps after the fault")
    assert sim.internal_errors.count == 1 and sim.sim.step.calls >= 6


def test_in_lockstep_a_faulty_cycle_holds_the_robot_one_step_and_the_run_goes_on(graph):
    """Example 1 through the graph, the law failing once at about step 50: q_{k+1} = q_k there only."""
    example = EXAMPLES["example1_linear"]
    states: dict[int, np.ndarray] = {}
    graph.node("monitor").create_subscription(
        JointState, "joint_states", lambda m: states.setdefault(time_ns(m.header.stamp), np.array(m.position)), 100
    )
    sim = graph.add(RobotSimNode, mode="lockstep", enforce_joint_limits=False, **example.sim)
    node = graph.add(KinematicControllerNode, use_sim_time=True, **example.controller)
    graph.add(ConstantPosePublisherNode, use_sim_time=True, **example.publisher_parameters)
    graph.spin_until(lambda: sim.sim.steps >= 50, 60, "50 lockstep steps")
    node.controller.law.compute = FailOnce(node.controller.law.compute)
    graph.spin_until(lambda: sim.sim.steps >= 150, 60, "150 lockstep steps: the run goes on after the fault")
    graph.spin_until(lambda: len(states) > 150, 10, "the states")
    positions = np.array([states[k * sim.sim.dt_ns] for k in range(151)])
    still = [k for k in range(150) if np.array_equal(positions[k + 1], positions[k])]
    assert len(still) == 1 and still[0] >= 50, f"steps with no motion: {still}"
    assert node.internal_errors.count == 1 and node.report()[0] != ERROR


def test_transitions_are_logged_once_at_info_and_cycles_at_debug(graph, capfd):
    """Example 1's target on an ideal robot q <- q + u dt: waiting -> tracking, then converged, once each."""
    node = graph.add(KinematicControllerNode)
    target = trajectory_for(EXAMPLES["example1_linear"], KR5, KR5.initial_positions).sample(0.0)
    node.on_target_pose(pose_stamped(target, 0, "base_link"))
    q = KR5.initial_positions.copy()
    q = q + command_for(node, q, 0) * 0.01
    assert capfd.readouterr().err.count("waiting -> tracking") == 1
    node.get_logger().set_level(LoggingSeverity.DEBUG)
    for k in range(1, 600):
        q = q + command_for(node, q, k * 10_000_000) * 0.01
    node.get_logger().set_level(LoggingSeverity.INFO)
    log = capfd.readouterr().err
    assert log.count("tracking -> converged") == 1 and "waiting -> tracking" not in log, log[-3000:]
    assert log.count("velocity scale") == 599  # the per-cycle debug line
