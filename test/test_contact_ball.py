"""A 1 kg ball on three prismatic joints (x, y, z) over a floor, on the effort interface: the
contact model's closed forms in motion (control_core.simulation.contact through SimulatedRobot)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from control_core.simulation.contact import DEFAULT_SLIP_VELOCITY, ContactModel
from control_core.simulation.simulator import SimulatedRobot
from control_core.world.description import parse_world

MASS, RADIUS, GRAVITY = 1.0, 0.05, 9.81
STIFFNESS, DAMPING, FRICTION = 1.0e4, 1.0e2, 0.5


def _slide(name: str, parent: str, child: str, axis: str) -> str:
    return (
        f'<joint name="{name}" type="prismatic"><parent link="{parent}"/><child link="{child}"/>'
        f'<axis xyz="{axis}"/><limit lower="-10" upper="10" velocity="20" effort="100"/></joint>'
    )


BALL_URDF = f"""<robot name="ball_on_slides">
  <link name="base_link"/><link name="carriage_x"/><link name="carriage_y"/>
  <link name="ball">
    <inertial><mass value="{MASS}"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial>
    <collision><geometry><sphere radius="{RADIUS}"/></geometry></collision>
  </link>
  {_slide("x", "base_link", "carriage_x", "1 0 0")}
  {_slide("y", "carriage_x", "carriage_y", "0 1 0")}
  {_slide("z", "carriage_y", "ball", "0 0 1")}
</robot>"""
FLOOR = parse_world(
    {"objects": [{"name": "floor", "shape": "plane", "stiffness": STIFFNESS, "damping": DAMPING, "friction": FRICTION}]}
)


def ball_on_the_floor(height: float = RADIUS) -> SimulatedRobot:
    robot = RobotModel(BALL_URDF)
    dynamics = RigidBodyDynamics(robot, 10)
    contact = ContactModel(robot, FLOOR, "ball", "ball")
    return SimulatedRobot(robot, 0.01, np.array([0.0, 0.0, height]), dynamics=dynamics, contact=contact)


def test_the_ball_comes_to_rest_at_m_g_over_k() -> None:
    """Dropped from 1 cm above the floor, no torque: at rest it sinks d = m g / k and the floor
    carries its weight; the sensor in the ball reads m g up."""
    sim = ball_on_the_floor(RADIUS + 0.01)
    sim.set_effort_command(np.zeros(3))
    for _ in range(300):
        sim.step()
    (contact,) = sim.interaction.contacts
    assert abs(sim.velocity[2]) < 1e-9
    assert contact.depth == pytest.approx(MASS * GRAVITY / STIFFNESS, rel=1e-6)  # 0.981 mm
    assert contact.force[2] == pytest.approx(MASS * GRAVITY, rel=1e-6)
    np.testing.assert_allclose(sim.measured_wrench, [0, 0, MASS * GRAVITY, 0, 0, 0], atol=1e-5)


@pytest.mark.parametrize("fraction", [0.3, 0.6])
def test_a_push_inside_the_friction_cone_sticks_to_the_regularized_creep(fraction: float) -> None:
    """A tangential push F = fraction * mu m g: the ball settles at the creep speed where
    mu f_n tanh(v / v_s) = F, v = v_s atanh(F / (mu m g)) (3.1 and 6.9 mm/s), not accelerating."""
    sim = ball_on_the_floor(RADIUS - MASS * GRAVITY / STIFFNESS)
    push = fraction * FRICTION * MASS * GRAVITY
    sim.set_effort_command(np.array([push, 0.0, 0.0]))
    for _ in range(200):
        sim.step()
        (contact,) = sim.interaction.contacts
        assert np.linalg.norm(contact.force[:2]) <= FRICTION * contact.force[2] + 1e-12
    creep = DEFAULT_SLIP_VELOCITY * math.atanh(fraction)
    assert sim.velocity[0] == pytest.approx(creep, rel=1e-4)


def test_a_push_beyond_the_friction_cone_slides_at_f_minus_mu_m_g() -> None:
    """F = 2 mu m g: the ball slides and accelerates at (F - mu m g) / m = mu g once |v| >> v_s."""
    sim = ball_on_the_floor(RADIUS - MASS * GRAVITY / STIFFNESS)
    sim.set_effort_command(np.array([2.0 * FRICTION * MASS * GRAVITY, 0.0, 0.0]))
    for _ in range(20):
        sim.step()
    start = sim.velocity[0]
    for _ in range(50):
        sim.step()
        (contact,) = sim.interaction.contacts
        assert np.linalg.norm(contact.force[:2]) <= FRICTION * contact.force[2] + 1e-12
    acceleration = (sim.velocity[0] - start) / 0.5
    assert start > 50 * DEFAULT_SLIP_VELOCITY
    assert acceleration == pytest.approx(FRICTION * GRAVITY, rel=1e-3)
