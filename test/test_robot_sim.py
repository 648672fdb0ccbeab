"""robot_sim: integration, command checks, lockstep stepping, the watchdog, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from control_core.model.robot_model import RobotModel
from control_core.simulation.simulator import CommandRejected, SimulatedRobot
from robot_sim.node import RobotSimNode

KR5 = RobotModel.shipped("kuka_kr5")


def test_velocity_interface_integrates_q_plus_u_dt():
    sim = SimulatedRobot(KR5, 0.01, enforce_limits=False)
    u = np.array([0.1, -0.2, 0.3, 0.0, 0.5, -1.0])
    start = sim.q.copy()
    sim.set_velocity_command(u)
    for _ in range(3):
        sim.step()
    np.testing.assert_allclose(sim.q, start + 3 * 0.01 * u, rtol=0, atol=1e-15)
    assert sim.steps == 3 and sim.time_ns == 30_000_000 and sim.time == 0.03


def test_enforced_limits_clamp_velocity_and_position_and_count_it():
    sim = SimulatedRobot(KR5, 0.1)
    sim.set_velocity_command(KR5.velocity_limit * 10)
    assert sim.counters.clamped == 1
    sim.step()
    np.testing.assert_allclose(sim.velocity, KR5.velocity_limit, rtol=1e-12)
    for _ in range(100):
        sim.step()
    np.testing.assert_array_equal(sim.q, KR5.upper)
    with pytest.raises(ValueError, match="outside the joint limits"):
        SimulatedRobot(KR5, 0.01, initial_positions=KR5.upper + 0.1)


BAD_COMMANDS = [[], [0.0] * 5, [0.0] * 7, [math.nan] + [0.0] * 5, [0.0] * 5 + [math.inf], [-math.inf] * 6]


@pytest.mark.parametrize("command", BAD_COMMANDS)
def test_bad_velocity_commands_are_refused_with_a_reason_and_change_nothing(command):
    sim = SimulatedRobot(KR5, 0.01)
    sim.set_velocity_command([0.1] * 6)
    with pytest.raises(CommandRejected) as refusal:
        sim.set_velocity_command(command)
    assert "\n" not in str(refusal.value) and ("joints" in str(refusal.value))
    assert sim.counters.rejected == 1 and sim.counters.accepted == 1
    start = sim.q.copy()
    sim.step()
    np.testing.assert_allclose(sim.q, start + 0.001, rtol=0, atol=1e-15)  # still the good command


@settings(max_examples=300, deadline=None)
@given(st.lists(st.one_of(st.floats(), st.integers(min_value=-(10**400), max_value=10**400), st.text()), max_size=9))
def test_any_command_is_either_taken_within_limits_or_refused(values):
    sim = SimulatedRobot(KR5, 0.01)
    before = sim.q.copy()
    try:
        sim.set_velocity_command(values)
        refused = False
    except CommandRejected:
        refused = True
    sim.step()
    assert np.all(np.isfinite(sim.q)) and np.all(sim.q >= KR5.lower) and np.all(sim.q <= KR5.upper)
    assert np.all(np.abs(sim.velocity) <= KR5.velocity_limit * (1 + 1e-12))
    if refused:
        np.testing.assert_array_equal(sim.q, before)
    else:
        expected = np.clip(np.asarray(values, dtype=float), -KR5.velocity_limit, KR5.velocity_limit)
        np.testing.assert_allclose(sim.q, np.clip(before + expected * 0.01, KR5.lower, KR5.upper), atol=1e-15)


def latest(messages):
    return messages[-1] if messages else None


def test_lockstep_sim_steps_once_per_good_command_and_survives_bad_ones(graph):
    sim = graph.add(RobotSimNode, mode="lockstep")
    probe = graph.node("probe")
    states, diagnostics, descriptions = [], [], []
    probe.create_subscription(JointState, "joint_states", states.append, 10)
    probe.create_subscription(DiagnosticArray, "/diagnostics", diagnostics.append, 10)
    probe.create_subscription(
        String,
        "robot_description",
        descriptions.append,
        QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL),
    )
    commands = probe.create_publisher(Float64MultiArray, "velocity_commands", 10)
    graph.spin_until(lambda: commands.get_subscription_count() > 0 and states, 10, "the sim's first state")
    graph.spin_until(lambda: descriptions, 10, "robot_description")
    assert "kuka_kr5" in descriptions[0].data
    start = np.array(states[-1].position)
    assert states[-1].name == KR5.joint_names and states[-1].header.stamp.sec == 0

    for bad in BAD_COMMANDS:
        commands.publish(Float64MultiArray(data=bad))
    graph.spin_until(lambda: sim.sim.counters.rejected == len(BAD_COMMANDS), 10, "every bad command refused")
    assert sim.sim.steps == 0
    np.testing.assert_array_equal(sim.sim.q, start)

    commands.publish(Float64MultiArray(data=[0.5] * 6))
    graph.spin_until(lambda: sim.sim.steps == 1, 10, "one step for one good command")
    graph.spin_until(lambda: states[-1].header.stamp.nanosec == 10_000_000, 10, "the state at t = 0.01 s")
    np.testing.assert_allclose(states[-1].position, start + 0.005, atol=1e-15)

    def rejected_reported():
        status = latest(diagnostics) and diagnostics[-1].status[0]
        return status and {kv.key: kv.value for kv in status.values}.get("rejected_commands") == str(len(BAD_COMMANDS))

    graph.spin_until(rejected_reported, 5, "the rejected commands counted in /diagnostics")


def test_realtime_watchdog_stops_the_robot_after_command_timeout(graph):
    sim = graph.add(RobotSimNode, mode="realtime", command_timeout=0.1)
    probe = graph.node("probe")
    commands = probe.create_publisher(Float64MultiArray, "velocity_commands", 10)
    graph.spin_until(lambda: commands.get_subscription_count() > 0, 10, "the sim subscribed")
    commands.publish(Float64MultiArray(data=[0.2] * 6))
    graph.spin_until(lambda: np.any(sim.sim.velocity), 5, "the command taken")
    moving_from = sim.sim.q.copy()
    graph.spin_until(lambda: sim.watchdog_tripped, 2, "the watchdog after 0.1 s without commands")
    assert not np.any(sim.sim.velocity)
    assert np.all(sim.sim.q > moving_from)  # it moved with zero-order hold before stopping
    stopped_at = sim.sim.q.copy()
    graph.spin_for(0.1)
    np.testing.assert_array_equal(sim.sim.q, stopped_at)
    commands.publish(Float64MultiArray(data=[0.2] * 6))
    graph.spin_until(lambda: not sim.watchdog_tripped, 5, "the watchdog cleared by a new command")
