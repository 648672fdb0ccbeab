"""lqr_controller through the graph: robot_sim in lockstep at 1 kHz balances the acrobot exactly as
the core loop does; bad parameters refused live with the reason; /diagnostics reports K and S."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from control_core.control.lqr import LqrRegulator
from control_core.control.swing_up import BALANCE, SWING_UP, SpongSwingUp
from control_core.joint_loop import run_effort_loop
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from control_core.simulation.simulator import SimulatedRobot
from joint_controllers.lqr_node import LqrControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.messages import time_ns

UPRIGHT = np.array([np.pi / 2, 0.0])
START = UPRIGHT + 0.05
Q, R = [10.0, 10.0, 1.0, 1.0], [1.0]
CYCLES = 5000  # 5 s at dt = 1 ms


def run_lockstep(graph, start: np.ndarray, cycles: int, sim: dict | None = None, **controller_parameters):
    """robot_sim (acrobot_spong, lockstep, dt 1 ms, one sub-step; `sim`: more of its parameters) and
    lqr_controller from `start` at rest; returns (q_k, qd_k) for k = 0..cycles and the commands, as
    the topics carried them (a command sent again for a repeated state, marked, left out)."""
    states: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    efforts: list[np.ndarray] = []
    monitor = graph.node("monitor")
    monitor.create_subscription(
        JointState,
        "joint_states",
        lambda m: states.setdefault(time_ns(m.header.stamp), (np.array(m.position), np.array(m.velocity))),
        100,
    )

    def command(message: Float64MultiArray) -> None:
        if not message.layout.dim:  # a repeated answer is marked with its state's time: not a new command
            efforts.append(np.array(message.data))

    monitor.create_subscription(Float64MultiArray, "effort_commands", command, 100)
    sim = graph.add(
        RobotSimNode,
        robot="acrobot_spong",
        mode="lockstep",
        dt=0.001,
        substeps=1,
        initial_positions=start.tolist(),
        **(sim or {}),
    )
    controller = graph.add(LqrControllerNode, use_sim_time=True, robot="acrobot_spong", **controller_parameters)
    graph.spin_until(lambda: sim.sim.steps >= cycles, 120, f"{cycles} lockstep steps")
    graph.spin_until(lambda: len(states) > cycles and len(efforts) >= cycles, 10, "the last messages")
    positions = np.array([states[k * sim.sim.dt_ns][0] for k in range(cycles + 1)])
    velocities = np.array([states[k * sim.sim.dt_ns][1] for k in range(cycles + 1)])
    return positions, velocities, np.array(efforts[:cycles]), sim, controller


def core_run(torque_law, start: np.ndarray, cycles: int):
    """The same cycles in the core: tau = torque_law(dynamics)(q, qd) on SimulatedRobot's effort interface."""
    robot = RobotModel.shipped("acrobot_spong")
    dynamics = RigidBodyDynamics(robot, substeps=1)
    sim = SimulatedRobot(robot, 0.001, initial_positions=start, dynamics=dynamics)
    return run_effort_loop(torque_law(dynamics), sim, cycles)


def test_lockstep_graph_balances_the_acrobot_and_equals_the_core_loop(graph):
    positions, velocities, torques, sim, controller = run_lockstep(graph, START, CYCLES, Q=Q, R=R)
    core = core_run(lambda dynamics: LqrRegulator(dynamics, UPRIGHT, Q, R).torque, START, CYCLES)
    np.testing.assert_allclose(positions, core.positions, rtol=0, atol=1e-9)
    np.testing.assert_allclose(velocities, core.velocities, rtol=0, atol=1e-9)
    np.testing.assert_allclose(torques, core.torques, rtol=0, atol=1e-9)

    distance = np.linalg.norm(np.hstack([positions - UPRIGHT, velocities]), axis=1)
    outside = np.flatnonzero(distance >= 1e-4)
    assert outside[-1] < CYCLES, f"|x - x*| at 5 s = {distance[-1]:.3g}"
    assert np.all(torques[:, 0] == 0.0) and sim.sim.passive_torque_commands == 0
    assert np.abs(torques[:, 1]).max() <= 20.0
    print(
        f"graph: |x - x*| < 1e-4 from t = {(outside[-1] + 1) * 1e-3:.3f} s; "
        f"max |q - q_core| = {np.abs(positions - core.positions).max():.3g}"
    )

    _, message, values = controller.report()
    assert message == "balancing" and values["cycles"] >= CYCLES
    expected_K = LqrRegulator(RigidBodyDynamics(RobotModel.shipped("acrobot_spong")), UPRIGHT, Q, R).gains.K
    np.testing.assert_allclose(values["K"], np.round(expected_K, 6))
    assert float(values["cost_to_go"]) < 1e-6


def test_lockstep_swing_up_equals_the_core_loop_through_both_modes(graph):
    """From rest 0.1 rad off hanging down (the core swings up and balances from there; see
    test_swing_up.py), the first 3 s: swing-up, the LQR's first catch at 1.88 s, swing-up again."""
    start, cycles = np.array([-np.pi / 2 + 0.1, -0.1]), 3000
    positions, velocities, torques, _, controller = run_lockstep(graph, start, cycles, swing_up=True)
    modes = []

    def recorded_swing_up(dynamics):
        swing_up = SpongSwingUp(dynamics, LqrRegulator(dynamics, UPRIGHT, Q, R))

        def torque(q, qd):
            tau = swing_up.torque(q, qd)
            modes.append(swing_up.mode)
            return tau

        return torque

    core = core_run(recorded_swing_up, start, cycles)
    assert {BALANCE, SWING_UP} <= set(modes), f"modes seen in the core: {set(modes)}"
    np.testing.assert_allclose(positions, core.positions, rtol=0, atol=1e-9)
    np.testing.assert_allclose(velocities, core.velocities, rtol=0, atol=1e-9)
    np.testing.assert_allclose(torques, core.torques, rtol=0, atol=1e-9)
    assert np.all(torques[:, 0] == 0.0) and np.abs(torques[:, 1]).max() <= 20.0
    assert controller.report()[2]["mode"] == ("balancing" if modes[-1] == BALANCE else "swinging up")


@pytest.mark.parametrize(
    ("changes", "reason"),
    [
        ([Parameter("Q", value=[10.0, -10.0, 1.0, 1.0])], "Q must be positive semidefinite"),
        ([Parameter("R", value=[0.0])], "R must be positive definite"),
        ([Parameter("Q", value=[10.0, float("nan"), 1.0, 1.0])], "Q must be finite"),
        ([Parameter("Q", value=[1.0, 1.0])], "Q must be 4 diagonal values"),
        ([Parameter("equilibrium", value=[np.pi / 4, np.pi / 2])], "not an equilibrium"),
        ([Parameter("torque_limit", value=float("nan"))], "torque_limit out of range"),
        ([Parameter("R", value=[2.0]), Parameter("equilibrium", value=[0.0, 0.0])], "not an equilibrium"),
    ],
)
def test_bad_parameters_are_refused_live_and_nothing_changes(graph, changes, reason):
    controller = graph.add(LqrControllerNode, robot="acrobot_spong")
    regulator = controller.regulator
    result = controller.set_parameters_atomically(changes)
    assert not result.successful and reason in result.reason, result.reason
    assert controller.regulator is regulator
    assert list(controller.get_parameter("R").value) == [1.0]
    ok = controller.set_parameters([Parameter("R", value=[10.0])])[0]
    assert ok.successful and controller.regulator is not regulator


def test_malformed_joint_states_are_refused_and_the_node_keeps_working(graph):
    controller = graph.add(LqrControllerNode, robot="acrobot_spong")
    commands: list[list[float]] = []
    monitor = graph.node("monitor")
    monitor.create_subscription(Float64MultiArray, "effort_commands", lambda m: commands.append(list(m.data)), 10)
    publisher = monitor.create_publisher(JointState, "joint_states", 10)
    graph.spin_until(lambda: publisher.get_subscription_count() > 0, 10, "the controller's subscription")
    bad_states = (
        JointState(name=["joint_1"], position=[0.0], velocity=[0.0]),
        JointState(name=["joint_1", "joint_2"], position=[float("nan"), 0.0], velocity=[0.0, 0.0]),
        JointState(name=["joint_1", "joint_2"], position=[0.0, 0.0], velocity=[0.0]),
    )
    for count, bad in enumerate(bad_states, start=1):  # one at a time: the wall-time queue keeps the newest
        publisher.publish(bad)
        graph.spin_until(lambda count=count: controller.rejected_states == count, 10, f"refusal {count}")
    assert "joint_2" in controller.last_rejection or "velocities" in controller.last_rejection
    publisher.publish(JointState(name=["joint_2", "joint_1"], position=[0.0, np.pi / 2 + 0.01], velocity=[0.0, 0.0]))
    graph.spin_until(lambda: len(commands) == 1, 10, "a command for the good state")
    regulator = controller.regulator
    expected = regulator.torque(UPRIGHT + [0.01, 0.0], np.zeros(2))
    np.testing.assert_allclose(commands[0], expected, rtol=0, atol=1e-12)
    assert commands[0][0] == 0.0 and controller.report()[0] != 0  # WARN: states were refused


def test_the_shipped_parameter_file_loads(graph):
    path = Path(__file__).resolve().parents[1] / "config" / "lqr_controller.yaml"
    expected = yaml.safe_load(path.read_text())["lqr_controller"]["ros__parameters"]
    node = LqrControllerNode(context=graph.context, cli_args=["--ros-args", "--params-file", str(path)])
    graph.nodes.append(node)
    for key, value in expected.items():
        assert node.get_parameter(key).value == pytest.approx(value), key
        assert node.describe_parameter(key).description, f"{key} has no description"
    np.testing.assert_array_equal(node.regulator.torque_limit, [20.0])
