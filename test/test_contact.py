"""The contact model, the push and the wrist sensor's wrench against closed forms, finite
differences and pinocchio's own algorithms (control_core.simulation.contact)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from control_core.simulation.contact import ContactModel, ExternalWrench, friction_force, normal_force
from control_core.simulation.simulator import SimulatedRobot
from control_core.simulation.wrench_sensor import WrenchSensor
from control_core.world.description import parse_world

KR5 = RobotModel.shipped("kuka_kr5")
#: The KR5 with tool0 pointing straight down over the table (IK of tool0 at (0.2, 0.55, 0.399)).
PRESS_SEED = np.array([1.2228, -1.1698, 0.2989, 0.0021, 0.8709, 1.2241])
TABLE_TOP = 0.39  # kr5_table's table: a 0.05 m box centred at z = 0.365
PROBE_RADIUS = 0.01  # the KR5's tool: a ball on tool0's origin
STIFFNESS, DAMPING, FRICTION = 1.0e4, 1.0e2, 0.5


def placement(q: np.ndarray, frame: str) -> pin.SE3:
    data = KR5.model.createData()
    pin.framesForwardKinematics(KR5.model, data, q)
    return data.oMf[KR5.frame_id(frame)]


def point_velocity(q: np.ndarray, qd: np.ndarray, frame: str) -> np.ndarray:
    """The frame origin's velocity [m/s], world axes (pinocchio's frame Jacobian)."""
    data = KR5.model.createData()
    pin.computeJointJacobians(KR5.model, data, q)
    jacobian = pin.getFrameJacobian(KR5.model, data, KR5.frame_id(frame), pin.LOCAL_WORLD_ALIGNED)
    return jacobian[:3] @ qd


def plane_world(height: float, friction: float = FRICTION) -> object:
    """A slab whose top face is at `height` under the pressing pose's tool (a plane would hold the
    arm's shoulder too: the shoulder is below the table top)."""
    x, y = placement(PRESS_SEED, "tool0").translation[:2]
    return parse_world(
        {
            "objects": [
                {
                    "name": "floor",
                    "shape": "box",
                    "size": [0.3, 0.3, 0.02],
                    "pose": {"xyz": [float(x), float(y), height - 0.01]},
                    "stiffness": STIFFNESS,
                    "damping": DAMPING,
                    "friction": friction,
                }
            ]
        }
    )


def probe_bottom(q: np.ndarray) -> float:
    return float(placement(q, "tool0").translation[2]) - PROBE_RADIUS


def test_normal_and_friction_laws_closed_form() -> None:
    assert normal_force(1e4, 1e2, 1e-3, 0.02) == pytest.approx(1e4 * 1e-3 + 1e2 * 0.02, abs=1e-12)
    assert normal_force(1e4, 1e2, 1e-3, -0.2) == 0.0  # separating fast: never pulling
    slip = np.array([0.03, -0.04, 0.0])  # 5 cm/s
    force = friction_force(0.5, 10.0, slip, 0.01)
    assert np.linalg.norm(force) == pytest.approx(0.5 * 10.0 * math.tanh(5.0), rel=1e-12)
    assert np.allclose(np.cross(force, slip), 0.0) and force @ slip < 0.0  # opposes the slip
    assert np.linalg.norm(friction_force(0.5, 10.0, np.array([10.0, 0, 0]), 0.01)) <= 5.0  # saturates at mu f_n
    assert np.array_equal(friction_force(0.5, 10.0, np.zeros(3), 0.01), np.zeros(3))


@pytest.mark.parametrize("depth", [1e-4, 1e-3, 4e-3])
def test_probe_pressed_into_a_plane_gives_k_d_plus_c_ddot(depth: float) -> None:
    """The tool's ball at a known depth below a plane, moving down at a known speed: f = (k d + c d') n."""
    q = PRESS_SEED
    world = plane_world(probe_bottom(q) + depth)
    model = ContactModel(KR5, world, "tool0", "tool0")
    rng = np.random.default_rng(3)
    qd = 0.05 * rng.standard_normal(6)
    interaction = model.evaluate(q, qd)
    (contact,) = interaction.contacts
    velocity = point_velocity(q, qd, "tool0")  # the ball's contact point moves with its centre + omega x r
    omega = _angular_velocity(q, qd, "tool0")
    point_velocity_at_contact = velocity + np.cross(omega, contact.point - placement(q, "tool0").translation)
    rate = -point_velocity_at_contact[2]
    assert contact.world_object == "floor" and contact.robot_geometry == "tool0_0"
    assert contact.depth == pytest.approx(depth, abs=1e-12)
    assert np.allclose(contact.normal, [0, 0, 1], atol=1e-12)
    expected_normal = max(0.0, STIFFNESS * depth + DAMPING * rate)
    assert contact.force[2] == pytest.approx(expected_normal, abs=1e-9)
    slip = point_velocity_at_contact[:2]
    expected_friction = (
        -FRICTION * expected_normal * math.tanh(np.linalg.norm(slip) / 0.01) * slip / np.linalg.norm(slip)
    )
    assert np.allclose(contact.force[:2], expected_friction, atol=1e-9)


def _angular_velocity(q: np.ndarray, qd: np.ndarray, frame: str) -> np.ndarray:
    data = KR5.model.createData()
    pin.computeJointJacobians(KR5.model, data, q)
    return pin.getFrameJacobian(KR5.model, data, KR5.frame_id(frame), pin.LOCAL_WORLD_ALIGNED)[3:] @ qd


def test_no_force_when_apart_or_separating() -> None:
    q = PRESS_SEED
    apart = ContactModel(KR5, plane_world(probe_bottom(q) - 1e-4), "tool0", "tool0").evaluate(q, np.zeros(6))
    assert apart.contacts == () and not apart.joint_torques.any() and not apart.sensor_wrench.any()
    # in contact but leaving faster than k d / c: the damper would pull, so no force
    lift = np.linalg.lstsq(_jacobian(q)[:3], np.array([0.0, 0.0, 0.5]), rcond=None)[0]
    leaving = ContactModel(KR5, plane_world(probe_bottom(q) + 1e-3), "tool0", "tool0").evaluate(q, lift)
    (contact,) = leaving.contacts
    assert contact.depth_rate == pytest.approx(-0.5, abs=1e-9)
    assert np.array_equal(contact.force, np.zeros(3)) and not leaving.joint_torques.any()


def _jacobian(q: np.ndarray, frame: str = "tool0") -> np.ndarray:
    data = KR5.model.createData()
    pin.computeJointJacobians(KR5.model, data, q)
    return pin.getFrameJacobian(KR5.model, data, KR5.frame_id(frame), pin.LOCAL_WORLD_ALIGNED)


def test_friction_never_exceeds_mu_fn_and_saturates_when_sliding() -> None:
    q = PRESS_SEED
    model = ContactModel(KR5, plane_world(probe_bottom(q) + 1e-3), "tool0", "tool0")
    jacobian = _jacobian(q)
    for speed in (1e-4, 1e-3, 1e-2, 0.05, 0.5):  # slip along x, no normal motion, no rotation
        qd = np.linalg.solve(jacobian, np.array([speed, 0, 0, 0, 0, 0]))
        (contact,) = model.evaluate(q, qd).contacts
        tangential, normal = np.linalg.norm(contact.force[:2]), contact.force[2]
        assert normal == pytest.approx(STIFFNESS * 1e-3, abs=1e-9)
        assert tangential <= FRICTION * normal + 1e-12
        assert tangential == pytest.approx(FRICTION * normal * math.tanh(speed / 0.01), rel=1e-9)
    assert tangential == pytest.approx(FRICTION * normal, rel=1e-12)  # 0.5 m/s: fully sliding


def test_contact_torques_are_the_virtual_work_of_the_force() -> None:
    """tau . dq = f . dp for the contact point p fixed on the body: tau = J_p^T f by central
    differences of p(q), and the same as pinocchio's rnea with the force as an external force."""
    lower = PRESS_SEED.copy()
    lower[4] += 0.2  # the tool tilted
    model = ContactModel(KR5, plane_world(probe_bottom(lower) + 3e-3), "tool0", "tool0")
    rng = np.random.default_rng(7)
    qd = 0.1 * rng.standard_normal(6)
    interaction = model.evaluate(lower, qd)
    (contact,) = interaction.contacts
    local = placement(lower, "tool0").actInv(contact.point)  # the point, fixed in tool0
    step = 1e-6
    numeric = np.zeros(6)
    for i in range(6):
        e = np.zeros(6)
        e[i] = step
        dp = placement(lower + e, "tool0").act(local) - placement(lower - e, "tool0").act(local)
        numeric[i] = contact.force @ dp / (2 * step)
    assert np.allclose(interaction.joint_torques, numeric, atol=1e-7 * max(1.0, np.abs(numeric).max()))
    # pinocchio: rnea(q, 0, 0, fext) = G - J^T f, so G - rnea is J^T f
    data = KR5.model.createData()
    pin.forwardKinematics(KR5.model, data, lower)
    joint = KR5.model.frames[KR5.frame_id("tool0")].parentJoint
    external = [pin.Force.Zero() for _ in range(KR5.model.njoints)]
    world_force = pin.Force(contact.force, np.cross(contact.point, contact.force))  # about the world origin
    external[joint] = data.oMi[joint].actInv(world_force)
    zero = np.zeros(6)
    with_force = pin.rnea(KR5.model, data, lower, zero, zero, external)
    gravity = pin.computeGeneralizedGravity(KR5.model, data, lower)
    assert np.allclose(gravity - with_force, interaction.joint_torques, atol=1e-9)


def test_sensor_reads_the_contact_in_its_frame() -> None:
    q = PRESS_SEED
    interaction = ContactModel(KR5, plane_world(probe_bottom(q) + 2e-3), "tool0", "tool0").evaluate(q, np.zeros(6))
    rotation = placement(q, "tool0").rotation
    expected_force = rotation.T @ np.array([0.0, 0.0, STIFFNESS * 2e-3])
    assert np.allclose(interaction.sensor_wrench[:3], expected_force, atol=1e-9)
    assert np.allclose(interaction.sensor_wrench[3:], 0.0, atol=1e-9)  # the ball's force goes through its centre
    # a sensor at link_5 (before the tool) feels it too, about its own origin
    at_wrist = ContactModel(KR5, plane_world(probe_bottom(q) + 2e-3), "tool0", "link_5").evaluate(q, np.zeros(6))
    wrist = placement(q, "link_5")
    (contact,) = at_wrist.contacts
    world_force = np.array([0.0, 0.0, STIFFNESS * 2e-3])
    assert np.allclose(at_wrist.sensor_wrench[:3], wrist.rotation.T @ world_force, atol=1e-9)
    moment = np.cross(contact.point - wrist.translation, world_force)
    assert np.allclose(at_wrist.sensor_wrench[3:], wrist.rotation.T @ moment, atol=1e-9)


def test_a_contact_before_the_sensor_is_not_sensed() -> None:
    """The flange cylinder (link_6) touching a plane tilted under it: joint torques, no reading at tool0."""
    q = PRESS_SEED
    flange_height = float(placement(q, "link_6").translation[2])  # link_6's cylinder starts here, pointing down
    world = plane_world(flange_height - 0.05)  # between the flange's base and its face, above the ball
    interaction = ContactModel(KR5, world, "tool0", "tool0").evaluate(q, np.zeros(6))
    names = {contact.robot_geometry for contact in interaction.contacts}
    assert "link_6_0" in names
    sensed = [contact for contact in interaction.contacts if contact.sensed]
    expected = sum((contact.force for contact in sensed), np.zeros(3))
    assert all(contact.robot_geometry == "tool0_0" for contact in sensed)
    assert np.allclose(interaction.sensor_wrench[:3], placement(q, "tool0").rotation.T @ expected, atol=1e-9)
    assert interaction.joint_torques.any()


def test_push_gives_J_transpose_w_and_is_sensed() -> None:
    q = PRESS_SEED
    model = ContactModel(KR5, parse_world(None), "tool0", "tool0")
    force, torque = np.array([20.0, -5.0, 3.0]), np.array([0.1, 0.2, -0.3])
    for frame in ("base_link", "tool0", "link_3"):
        frame_rotation = placement(q, frame).rotation
        interaction = model.evaluate(q, np.zeros(6), ExternalWrench(KR5.frame_id(frame), force, torque))
        world = np.concatenate([frame_rotation @ force, frame_rotation @ torque])
        assert np.allclose(interaction.joint_torques, _jacobian(q).T @ world, atol=1e-12)
        tool = placement(q, "tool0").rotation
        assert np.allclose(
            interaction.sensor_wrench, np.concatenate([tool.T @ world[:3], tool.T @ world[3:]]), atol=1e-12
        )


def test_ball_comes_to_rest_at_the_static_press_force() -> None:
    """Effort interface, a joint PD + gravity holding q0, a 10 N push down on the tool resting on a
    slab: at rest the contact force is k d (the static press), the sensor reads the push plus the
    contact, and the joints balance: tau + J^T (f_push + f_contact) = G(q)."""
    robot = KR5
    dynamics = RigidBodyDynamics(robot, 10)
    q0 = PRESS_SEED.copy()
    world = plane_world(probe_bottom(q0))  # touching, zero depth
    sim = SimulatedRobot(robot, 0.01, q0, dynamics=dynamics, contact=ContactModel(robot, world, "tool0", "tool0"))
    sim.set_external_wrench(ExternalWrench(robot.frame_id("base_link"), np.array([0, 0, -10.0]), np.zeros(3)))
    inertia = np.diag(dynamics.mass_matrix(q0))
    stiffness, damping = 100.0 * inertia, 20.0 * inertia  # 10 rad/s, critically damped, per joint
    for _ in range(500):  # hold the pose with a joint PD + gravity; the push presses the ball in
        sim.set_effort_command(dynamics.gravity(sim.q) + stiffness * (q0 - sim.q) - damping * sim.velocity)
        sim.step()
    (contact,) = sim.interaction.contacts
    normal = contact.force[2]
    # at rest (the creep left is the joints' regularized friction): the joint springs and the
    # contact share the push; the contact force is k d + c d', d' ~ 0
    assert np.abs(sim.velocity).max() < 1e-4
    assert normal == pytest.approx(STIFFNESS * contact.depth + DAMPING * contact.depth_rate, abs=1e-9)
    assert abs(DAMPING * contact.depth_rate) < 1e-3 * normal
    assert 1.0 < normal <= 10.0
    tool = placement(sim.q, "tool0").rotation
    assert np.allclose(sim.measured_wrench[:3], tool.T @ (contact.force + [0, 0, -10.0]), atol=1e-9)
    # static balance: tau_motor + J^T (f_push + f_contact) = G
    jacobian = _jacobian(sim.q)
    balance = sim.effort + sim.interaction.joint_torques - dynamics.gravity(sim.q)
    assert np.abs(balance).max() < 1e-2
    push_and_contact = jacobian.T @ np.concatenate([contact.force + [0, 0, -10.0], np.zeros(3)])
    assert np.allclose(sim.interaction.joint_torques, push_and_contact + _lever(sim.q, contact), atol=1e-9)


def _lever(q: np.ndarray, contact: object) -> np.ndarray:
    """The joint torques of the contact force's moment about tool0 (the ball's point is off tool0 by r n)."""
    offset = contact.point - placement(q, "tool0").translation
    return _jacobian(q)[3:].T @ np.cross(offset, contact.force)


def test_wrench_sensor_noise_bias_and_filter() -> None:
    dt, time_constant = 0.01, 0.05
    sensor = WrenchSensor(dt, 0.5, 0.02, np.array([1.0, -2.0, 0.5, 0.01, 0.0, -0.03]), 0.0, seed=11)
    readings = np.array([sensor.measure(np.zeros(6)) for _ in range(20000)])
    assert np.allclose(readings.mean(axis=0), sensor.bias, atol=4 * np.array([0.5] * 3 + [0.02] * 3) / math.sqrt(20000))
    assert np.allclose(readings.std(axis=0), [0.5] * 3 + [0.02] * 3, rtol=0.03)
    again = WrenchSensor(dt, 0.5, 0.02, sensor.bias, 0.0, seed=11)
    assert np.array_equal(again.measure(np.zeros(6)), readings[0])  # seeded: a run repeats
    filtered = WrenchSensor(dt, time_constant=time_constant)
    filtered.measure(np.zeros(6))
    step = np.array([10.0, 0, 0, 0, 0, 1.0])
    response = np.array([filtered.measure(step) for _ in range(50)])
    times = dt * np.arange(1, 51)
    assert np.allclose(response, np.outer(1 - np.exp(-times / time_constant), step), atol=1e-12)


def test_drives_pressing_into_the_table_feel_the_contact() -> None:
    """lower_level_control: the drives track a position target 2 mm into a slab; the contact
    force acts on the dynamics, so the robot stops short of the target, the sensor reads the
    contact (k d + c d', in tool0) and the joints balance: tau + J^T f = G at rest."""
    from control_core.simulation.drives import CascadedDrives, DriveGains

    dynamics = RigidBodyDynamics(KR5, 10)
    drives = CascadedDrives(KR5, DriveGains.for_robot(KR5), 0.01 / 10, model=dynamics.model)
    q0 = PRESS_SEED
    world = plane_world(probe_bottom(q0) - 1e-3)  # 1 mm below the ball at q0
    sim = SimulatedRobot(
        KR5, 0.01, q0, dynamics=dynamics, drives=drives, contact=ContactModel(KR5, world, "tool0", "tool0")
    )
    assert sim.interaction.contacts == ()
    down = np.linalg.solve(_jacobian(q0), np.array([0, 0, -3e-3, 0, 0, 0]))  # 2 mm into the slab
    sim.set_position_command(q0 + down)
    for _ in range(400):
        sim.step()
    (contact,) = sim.interaction.contacts
    assert 0.0 < contact.depth < 2e-3  # the position loop's stiffness against the table's
    normal = STIFFNESS * contact.depth + DAMPING * contact.depth_rate
    assert contact.force[2] == pytest.approx(normal, abs=1e-9) and normal > 1.0
    tool = placement(sim.q, "tool0").rotation
    np.testing.assert_allclose(sim.measured_wrench[:3], tool.T @ contact.force, atol=1e-9)
    assert np.abs(sim.velocity).max() < 1e-3
    residual = sim.effort + sim.interaction.joint_torques - dynamics.gravity(sim.q)
    assert np.abs(residual).max() < 0.05 * np.abs(sim.interaction.joint_torques).max()
