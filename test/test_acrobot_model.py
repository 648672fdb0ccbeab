"""The acrobots: pinocchio's dynamics of both shipped models against the closed-form acrobot
equations of motion (Spong 1994 with the notes' symbols), and the sim's passive shoulder."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped

from control_core.inverse_kinematics import InverseKinematics
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.simulation.simulator import CommandRejected, Interface, SimulatedRobot
from robot_sim.node import RobotSimNode

G_ACC = 9.81


@dataclass(frozen=True)
class AcrobotParameters:
    """Masses m [kg], link lengths l [m], centres of mass lc [m] along the links, inertias about
    them I [kg m^2], viscous damping b [N m s/rad]."""

    m1: float
    m2: float
    l1: float
    lc1: float
    lc2: float
    I1: float
    I2: float
    b1: float
    b2: float


#: Written from the issue and the notes, not read from the URDFs.
PARAMETERS = {
    "acrobot": AcrobotParameters(m1=1.0, m2=1.0, l1=1.0, lc1=1.0, lc2=1.0, I1=0.0, I2=0.0, b1=0.0, b2=0.0),
    "acrobot_spong": AcrobotParameters(m1=1.0, m2=1.0, l1=1.0, lc1=0.5, lc2=1.0, I1=0.083, I2=0.33, b1=0.1, b2=0.1),
}


def closed_form_acceleration(p: AcrobotParameters, q: np.ndarray, qd: np.ndarray, tau_2: float) -> np.ndarray:
    """theta'' = H^-1 ([0; tau_2] - C - G - b theta'), Spong's H, C, G by hand with theta_1 from the
    horizontal (the notes' convention): with lc = l and I = 0 these are the notes' formulas."""
    c1, c2, c12, s2 = np.cos(q[0]), np.cos(q[1]), np.cos(q[0] + q[1]), np.sin(q[1])
    h11 = p.m1 * p.lc1**2 + p.m2 * (p.l1**2 + p.lc2**2 + 2 * p.l1 * p.lc2 * c2) + p.I1 + p.I2
    h12 = p.m2 * (p.lc2**2 + p.l1 * p.lc2 * c2) + p.I2
    h22 = p.m2 * p.lc2**2 + p.I2
    H = np.array([[h11, h12], [h12, h22]])
    h = p.m2 * p.l1 * p.lc2 * s2
    C = np.array([-h * (2 * qd[0] * qd[1] + qd[1] ** 2), h * qd[0] ** 2])
    G = np.array([(p.m1 * p.lc1 + p.m2 * p.l1) * G_ACC * c1 + p.m2 * p.lc2 * G_ACC * c12, p.m2 * p.lc2 * G_ACC * c12])
    losses = np.array([p.b1 * qd[0], p.b2 * qd[1]])
    return np.linalg.solve(H, np.array([0.0, tau_2]) - C - G - losses)


@pytest.mark.parametrize("name", sorted(PARAMETERS))
def test_pinocchio_aba_equals_the_closed_form_acrobot_at_random_states(name):
    robot = RobotModel.shipped(name)
    dynamics = RigidBodyDynamics(robot)
    rng = np.random.default_rng(14)
    worst = 0.0
    for _ in range(200):
        q, qd, tau_2 = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5.0, 5.0, 2), rng.uniform(-20.0, 20.0)
        expected = closed_form_acceleration(PARAMETERS[name], q, qd, tau_2)
        worst = max(worst, np.abs(dynamics.acceleration(q, qd, np.array([0.0, tau_2])) - expected).max())
    assert worst < 1e-9, f"{name}: max |qdd_aba - qdd_closed_form| over 200 states = {worst} rad/s^2"


@pytest.mark.parametrize("name", sorted(PARAMETERS))
def test_the_shoulder_is_passive_and_upright_is_an_equilibrium(name):
    robot = RobotModel.shipped(name)
    assert robot.actuated.tolist() == [False, True] and robot.passive_joints == ["joint_1"]
    assert robot.effort_limit[1] == {"acrobot": 100.0, "acrobot_spong": 20.0}[name]
    dynamics = RigidBodyDynamics(robot)
    np.testing.assert_allclose(dynamics.gravity(np.array([np.pi / 2, 0.0])), 0.0, atol=1e-12)
    np.testing.assert_allclose(robot.initial_positions, [-np.pi / 2, 0.0], atol=0, rtol=0)


def test_fully_actuated_robots_have_no_passive_joint():
    for name in ("two_link_planar", "kuka_kr5", "darwin_mini_arms"):
        robot = RobotModel.shipped(name)
        assert robot.actuated.all() and robot.passive_joints == [], f"{name}: {robot.passive_joints}"


def test_the_sim_applies_no_torque_at_the_passive_joint_and_counts_the_command():
    robot = RobotModel.shipped("acrobot_spong")
    dynamics = RigidBodyDynamics(robot, substeps=1)
    sim = SimulatedRobot(robot, 0.001, dynamics=dynamics)
    q0, qd0 = sim.q.copy(), sim.velocity.copy()
    sim.set_effort_command([5.0, 3.0])
    sim.step()
    assert sim.effort.tolist() == [0.0, 3.0], f"applied torque {sim.effort}"
    expected_qd = qd0 + 0.001 * closed_form_acceleration(PARAMETERS["acrobot_spong"], q0, qd0, 3.0)
    np.testing.assert_allclose(sim.velocity, expected_qd, rtol=0, atol=1e-12)
    assert sim.passive_torque_commands == 1 and sim.counters[Interface.EFFORT].clamped == 1
    sim.set_effort_command([0.0, -3.0])  # nothing asked of the shoulder: nothing counted
    assert sim.passive_torque_commands == 1 and sim.counters[Interface.EFFORT].clamped == 1


def passive_sim(name: str = "acrobot_spong") -> SimulatedRobot:
    robot = RobotModel.shipped(name)
    return SimulatedRobot(
        robot,
        0.001,
        initial_positions=[-np.pi / 2 + 0.3, 0.2],
        dynamics=RigidBodyDynamics(robot, substeps=1),
        inverse_kinematics=InverseKinematics(robot, robot.default_end_effector, position_only=True),
    )


@pytest.mark.parametrize("name", sorted(PARAMETERS))
def test_kinematic_interfaces_refuse_every_command_on_a_robot_with_a_passive_joint(name):
    sim = passive_sim(name)
    start = sim.q.copy()
    commands = {
        Interface.VELOCITY: lambda: sim.set_velocity_command([1.0, 1.0]),
        Interface.POSITION: lambda: sim.set_position_command([0.0, 0.0]),
        Interface.POSE: lambda: sim.set_pose_command(PoseReference(np.array([0.0, 1.0, 0.0]), np.eye(3))),
    }
    for interface, command in commands.items():
        with pytest.raises(CommandRejected) as refusal:
            command()
        reason = str(refusal.value)
        assert "\n" not in reason and "joint_1 is passive" in reason and "effort_commands" in reason, reason
        assert sim.counters[interface].rejected == 1 and sim.counters[interface].accepted == 0
        for _ in range(100):
            sim.step()
        np.testing.assert_array_equal(sim.q, start, err_msg=f"{interface.value} moved the robot")
    # the effort interface still works: no torque at the shoulder, which swings under gravity
    sim.set_effort_command([0.0, 0.0])
    for _ in range(100):
        sim.step()
    assert sim.counters[Interface.EFFORT].accepted == 1 and sim.q[0] < start[0] - 1e-3, f"q = {sim.q}"


def test_robot_sim_refuses_kinematic_commands_on_the_acrobot_and_counts_them_in_diagnostics(graph):
    node = graph.add(RobotSimNode, robot="acrobot_spong", mode="lockstep", dt=0.001)
    node.on_command(Interface.VELOCITY, node.sim.set_velocity_command, [0.5, 0.5])
    node.on_command(Interface.POSITION, node.sim.set_position_command, [0.0, 0.0])
    node.on_pose_command(PoseStamped())
    _, message, values = node.report()
    assert values["rejected_commands"] == 3 and values["steps"] == 0, values
    assert values["velocity_commands"] == "0 accepted, 1 rejected, 0 clamped", values
    assert values["last_rejection"].startswith("pose: pose command refused: joint joint_1 is passive"), values
    assert "3 commands rejected" in message and node.internal_errors.count == 0
