"""Force control in the core (notes 001): admittance, hybrid force/position and impedance, each
against an independent source (closed-form responses, pinocchio, a spring plane closing the loop)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from control_core.control.control_functions import LinearControl
from control_core.control.control_law import KinematicControlLaw
from control_core.control.controller_step import ControllerStep
from control_core.control.force_control import Admittance, ForcePI, Impedance, ReferenceShaping, wrench_at_point
from control_core.control.force_step import ForceControlledStep, FrameWrench
from control_core.control.joint_control import ComputedTorqueControl
from control_core.control.outputs import EffortOutput, VelocityOutput
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.simulation.simulator import SimulatedRobot
from control_core.tasks import PoseTask

KR5 = RobotModel.shipped("kuka_kr5")
TOOL = KR5.frame_id("tool0")
BASE = KR5.frame_id("base_link")
DT = 0.01
#: The tool pointing down over the table, away from singularities (sigma_min of J: 0.24).
PRESS_START = np.array([0.0, -1.2, 0.4, 0.0, 0.8, 0.0])
ON = [False, False, True, False, False, False]


def second_order_step(mass: float, damping: float, stiffness: float, force: float, t: np.ndarray) -> np.ndarray:
    """e(t) of M e'' + D e' + K e = F from rest, from the characteristic roots (the textbook solution)."""
    roots = np.roots([mass, damping, stiffness]).astype(complex)
    r1, r2 = roots
    if abs(r1 - r2) < 1e-12:  # critically damped
        return force / stiffness * (1.0 - (1.0 - r1.real * t) * np.exp(r1.real * t))
    # e = F/K (1 + (r2 e^{r1 t} - r1 e^{r2 t}) / (r1 - r2)): e(0) = 0, e'(0) = 0
    return (force / stiffness * (1.0 + (r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r1 - r2))).real


@pytest.mark.parametrize("ratio", [0.3, 1.0, 2.0], ids=["underdamped", "critical", "overdamped"])
def test_admittance_step_response_is_the_closed_form_second_order_solution(ratio):
    mass, stiffness, force = 2.0, 800.0, 20.0
    admittance = Admittance([mass] * 6, [ratio] * 6, [stiffness] * 6, [True] * 6, DT)
    damping = 2.0 * ratio * np.sqrt(mass * stiffness)
    assert admittance.damping[0] == pytest.approx(damping)
    offsets = []
    for _ in range(200):
        admittance.step(np.full(6, force))
        offsets.append(admittance.offset()[0])
    expected = second_order_step(mass, damping, stiffness, force, DT * np.arange(1, 201))
    np.testing.assert_allclose(offsets, expected, atol=1e-12 * force / stiffness * 1e3)
    velocity, acceleration = admittance.rates()
    e = admittance.offset()
    np.testing.assert_allclose(acceleration, (force - damping * velocity - stiffness * e) / mass, rtol=1e-12)


def test_unselected_axes_stay_at_rest_and_a_held_admittance_stops_moving():
    admittance = Admittance([1.0] * 6, [0.5] * 6, [100.0] * 6, ON, DT)
    admittance.step(np.full(6, 5.0))
    assert np.count_nonzero(admittance.offset()) == 1 and admittance.offset()[2] > 0.0
    before = admittance.offset()
    admittance.hold()
    assert np.all(admittance.rates()[0] == 0.0) and np.all(admittance.rates()[1] == 0.0)
    admittance.hold()
    np.testing.assert_array_equal(admittance.offset(), before)


def test_the_force_pi_stops_integrating_beyond_its_velocity_limit():
    """Free space, w = -10 N: k_P w = -0.02 m/s already, so with v_max = 0.01 m/s e moves at -0.01 m/s and z stays 0."""
    loop = ForcePI([2e-3] * 6, [1e-2] * 6, ON, DT, [0.01] * 6)
    for _ in range(100):
        loop.step(np.full(6, -10.0))
    assert loop.offset()[2] == pytest.approx(-0.01 * 100 * DT, rel=1e-12) and loop.state[1][2] == 0.0
    assert loop.rates()[0][2] == -0.01 and loop.rates()[1][2] == 0.0
    loop.step(np.full(6, 1.0))  # near f_ref again: the exact PI from the held integral
    assert loop.offset()[2] == pytest.approx(-0.01 + 2e-3 * DT + 1e-2 * DT**2 / 2, rel=1e-12)


def test_the_force_pi_integrates_the_wrench_error_in_closed_form():
    """e' = k_P w + k_I integral(w): under a constant w, e(t) = k_P w t + k_I w t^2 / 2."""
    k_p, k_i, w = 2e-3, 5e-3, -4.0
    loop = ForcePI([k_p] * 6, [k_i] * 6, ON, DT)
    for _ in range(50):
        loop.step(np.full(6, w))
    t = 50 * DT
    assert loop.offset()[2] == pytest.approx(k_p * w * t + k_i * w * t**2 / 2, rel=1e-12)
    assert loop.rates()[0][2] == pytest.approx(k_p * w + k_i * w * t, rel=1e-12)
    assert loop.offset()[0] == 0.0


@pytest.mark.parametrize(
    ("build", "reason"),
    [
        (lambda: Admittance([0.0] * 6, [1.0] * 6, [1.0] * 6, [True] * 6, DT), "admittance.mass"),
        (lambda: Admittance([1.0] * 6, [1.0] * 6, [-1.0] + [1.0] * 5, [True] * 6, DT), "admittance.stiffness"),
        (lambda: Admittance([1.0] * 6, [float("nan")] * 6, [1.0] * 6, [True] * 6, DT), "admittance.damping_ratio"),
        (lambda: Admittance([1.0] * 5, [1.0] * 6, [1.0] * 6, [True] * 6, DT), "admittance.mass"),
        (lambda: Admittance([1.0] * 6, [1.0] * 6, [1.0] * 6, [True] * 5, DT), "admittance.selected_axes"),
        (lambda: ForcePI([0.0] * 6, [0.0] * 6, ON, DT), "needs a proportional or an integral gain"),
        (lambda: ForcePI([1.0] * 6, [0.0] * 6, [1, 0, 0, 0, 0, 0], DT), "hybrid.selected_axes"),
    ],
    ids=["zero_mass", "negative_stiffness", "nan_ratio", "five_masses", "five_axes", "no_gain", "ints"],
)
def test_bad_force_parameters_are_refused_by_name(build, reason):
    with pytest.raises(ValueError, match=reason):
        build()


def test_a_wrench_moved_to_another_point_keeps_its_power_on_every_rigid_motion():
    """gamma . V is the same at both points for any twist (virtual work): mu_B = mu_A + (p_A - p_B) x f."""
    rng = np.random.default_rng(3)
    placement = pin.SE3(Rotation.random(random_state=4).as_matrix(), rng.normal(size=3))
    wrench, point = rng.normal(size=6), rng.normal(size=3)
    moved = wrench_at_point(placement, wrench, point)
    for _ in range(5):
        omega, velocity_at_point = rng.normal(size=3), rng.normal(size=3)
        velocity_at_frame = velocity_at_point + np.cross(omega, placement.translation - point)
        # the power in the frame's own axes: rotate the world twist into the frame
        local = placement.rotation.T
        power_frame = wrench[:3] @ (local @ velocity_at_frame) + wrench[3:] @ (local @ omega)
        power_point = moved[:3] @ velocity_at_point + moved[3:] @ omega
        assert power_point == pytest.approx(power_frame, rel=1e-12)


def reference_off_the_tool(kinematics: Kinematics, *accelerations: np.ndarray) -> PoseReference:
    """A pose reference a few cm and degrees off the tool at the kinematics' q, moving, with the given
    (linear, angular) accelerations if any."""
    return PoseReference(
        np.array([0.58, 0.02, 0.36]),
        Rotation.from_rotvec([0.05, -0.03, 0.02]).as_matrix() @ kinematics.placement(TOOL).rotation,
        np.array([0.01, 0.0, -0.02]),
        np.array([0.0, 0.1, 0.0]),
        *accelerations,
    )


def test_impedance_torque_is_j_transpose_of_the_spring_damper_wrench_plus_pinocchio_gravity():
    dynamics = RigidBodyDynamics(KR5)
    stiffness, damping = np.array([300.0, 400.0, 0.0, 20.0, 30.0, 40.0]), np.array([30.0, 40.0, 50.0, 2.0, 3.0, 4.0])
    control_frame = KR5.frame_id("link_3")  # a turned task frame, so the gains are not diagonal in the world
    impedance = Impedance(dynamics, TOOL, control_frame, stiffness, damping)
    q, qd = PRESS_START + 0.05, np.array([0.1, -0.2, 0.3, 0.1, 0.0, -0.1])
    kinematics = Kinematics(KR5)
    kinematics.update(q)
    reference = reference_off_the_tool(kinematics)
    desired = np.array([1.0, -2.0, 10.0, 0.1, 0.2, 0.0])
    tau = impedance.torque(kinematics, reference, qd, desired)

    model, data = KR5.model, KR5.model.createData()
    jacobian = pin.computeFrameJacobian(model, data, q, TOOL, pin.LOCAL_WORLD_ALIGNED)
    pin.framesForwardKinematics(model, data, q)
    tool, frame = data.oMf[TOOL], data.oMf[control_frame].rotation
    position_error = reference.position - tool.translation
    rotation_error = Rotation.from_matrix(reference.rotation @ tool.rotation.T).as_rotvec()
    twist_error = np.concatenate((reference.linear_velocity, reference.angular_velocity)) - jacobian @ qd
    gains = [frame @ np.diag(g) @ frame.T for g in (stiffness[:3], stiffness[3:], damping[:3], damping[3:])]
    force = gains[0] @ position_error + gains[2] @ twist_error[:3] - desired[:3]
    moment = gains[1] @ rotation_error + gains[3] @ twist_error[3:] - desired[3:]
    expected = jacobian.T @ np.concatenate((force, moment)) + pin.rnea(model, data, q, np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-12)


def test_inertia_shaping_gives_the_tool_the_acceleration_of_the_desired_impedance():
    """tau of the shaped law into pinocchio's forward dynamics (aba with the measured wrench as J^T f_m, the
    joint losses D qd + F_c tanh(qd / v_eps) taken off): the tool's acceleration J qdd + Jdot qd (pinocchio's
    classical frame acceleration) is xdd_d + M_d^-1 (K x~ + D x~' - f_ref + f_m), gains turned into link_3's axes."""
    dynamics = RigidBodyDynamics(KR5)
    mass, stiffness = np.array([4.0, 6.0, 8.0, 0.3, 0.4, 0.5]), np.array([300.0, 400.0, 0.0, 20.0, 30.0, 40.0])
    damping = np.array([30.0, 40.0, 50.0, 2.0, 3.0, 4.0])
    control_frame = KR5.frame_id("link_3")
    impedance = Impedance(dynamics, TOOL, control_frame, stiffness, damping, mass)
    q, qd = PRESS_START + 0.05, np.array([0.1, -0.2, 0.3, 0.1, 0.0, -0.1])
    kinematics = Kinematics(KR5)
    kinematics.update(q)
    reference = reference_off_the_tool(kinematics, np.array([0.3, -0.1, 0.2]), np.array([0.5, 0.0, -0.4]))
    desired, measured = np.array([1.0, -2.0, 10.0, 0.1, 0.2, 0.0]), np.array([3.0, 1.0, 12.0, -0.2, 0.1, 0.3])
    tau = impedance.torque(kinematics, reference, qd, desired, measured)

    model, data = dynamics.model, dynamics.model.createData()  # the model with the armature, as the sim's
    jacobian = pin.computeFrameJacobian(model, data, q, TOOL, pin.LOCAL_WORLD_ALIGNED)
    losses = model.damping * qd + model.friction * np.tanh(qd / 0.02)
    qdd = pin.aba(model, data, q, qd, tau - losses + jacobian.T @ measured)
    pin.forwardKinematics(model, data, q, qd, qdd)
    linear = pin.getFrameClassicalAcceleration(model, data, TOOL, pin.LOCAL_WORLD_ALIGNED)
    pin.updateFramePlacements(model, data)
    tool, frame = data.oMf[TOOL], data.oMf[control_frame].rotation
    error = np.concatenate(
        (reference.position - tool.translation, Rotation.from_matrix(reference.rotation @ tool.rotation.T).as_rotvec())
    )
    twist_error = np.concatenate((reference.linear_velocity, reference.angular_velocity)) - jacobian @ qd
    blocks = [slice(0, 3), slice(3, 6)]
    expected = np.concatenate((reference.linear_acceleration, reference.angular_acceleration))
    for block in blocks:
        turned = [frame @ np.diag(g[block]) @ frame.T for g in (mass, stiffness, damping)]
        wrench = turned[1] @ error[block] + turned[2] @ twist_error[block] - desired[block] + measured[block]
        expected[block] += np.linalg.solve(turned[0], wrench)
    np.testing.assert_allclose(linear.vector, expected, rtol=1e-9, atol=1e-9)


def test_a_shaped_impedance_follows_the_closed_form_step_response_of_m_d_d_d_k_d():
    """KR5 effort dynamics (10 sub-steps, the joint losses), tau held over dt = 10 ms, a 20 N push along x at the
    tool from t = 0 measured exactly: with M_d 10 kg, zeta 0.5, K_d 400 N/m the tool's x displacement follows
    M e'' + D e' + K e = F's closed form within 5 % of its 5.8 cm peak (measured: 0.89 mm, 1.5 %, the ZOH)."""
    mass, ratio, stiffness, push = 10.0, 0.5, 400.0, 20.0
    damping = 2.0 * ratio * np.sqrt(mass * stiffness)
    dynamics = RigidBodyDynamics(KR5, substeps=10)
    impedance = Impedance(
        dynamics, TOOL, BASE, [stiffness] * 3 + [50.0] * 3, [damping] * 3 + [10.0] * 3, [mass] * 3 + [0.5] * 3
    )
    kinematics, start = start_pose()
    x0 = start.position[0]
    q, qd, contact_data = PRESS_START.copy(), np.zeros(6), KR5.model.createData()
    wrench, moved = np.array([push, 0.0, 0.0, 0.0, 0.0, 0.0]), []
    for _ in range(300):
        kinematics.update(q)
        moved.append(kinematics.placement(TOOL).translation[0] - x0)
        tau = impedance.torque(kinematics, start, qd, np.zeros(6), wrench)
        for _ in range(dynamics.substeps):
            jacobian = pin.computeFrameJacobian(KR5.model, contact_data, q, TOOL, pin.LOCAL_WORLD_ALIGNED)
            q, qd = dynamics.substep(q, qd, tau + jacobian.T @ wrench, DT / dynamics.substeps)
    e = second_order_step(mass, damping, stiffness, push, np.arange(300) * DT)
    deviation = np.abs(np.array(moved) - e).max()
    assert deviation <= 0.05 * e.max(), f"{deviation:.3g} m off the closed form, peak {e.max():.3g} m"


# The closed loop against a spring plane -------------------------------------------------------
PLANE_STIFFNESS = 1e4  # [N/m]


def start_pose() -> tuple[Kinematics, PoseReference]:
    kinematics = Kinematics(KR5)
    kinematics.update(PRESS_START)
    placement = kinematics.placement(TOOL)
    return kinematics, PoseReference(placement.translation.copy(), placement.rotation.copy())


def plane_force(tool_position: np.ndarray, height: float) -> np.ndarray:
    """f = k max(0, depth) along +z, on the tool at its origin, world axes."""
    return np.array([0.0, 0.0, PLANE_STIFFNESS * max(0.0, height - tool_position[2])])


def sensed(kinematics: Kinematics, force: np.ndarray) -> FrameWrench:
    """The sensor at the tool: the plane's force in the tool's axes, at its origin (no moment there)."""
    return FrameWrench(TOOL, np.concatenate((kinematics.placement(TOOL).rotation.T @ force, np.zeros(3))))


def kinematic_step(gain: float = 20.0) -> ControllerStep:
    return ControllerStep(KinematicControlLaw(PoseTask(KR5, "tool0"), LinearControl(gain)), VelocityOutput(DT))


def run_on_the_velocity_interface(step: ForceControlledStep, reference, height: float, desired: FrameWrench, cycles):
    """The position-stiff robot (ideal velocity interface) against the plane; per cycle: t, tool position, f_z."""
    robot = SimulatedRobot(KR5, DT, PRESS_START)
    kinematics = Kinematics(KR5)
    history = []
    for _ in range(cycles):
        kinematics.update(robot.q)
        position = kinematics.placement(TOOL).translation.copy()
        force = plane_force(position, height)
        result = step.compute(kinematics, reference(robot.time), robot.time, None, sensed(kinematics, force), desired)
        robot.set_velocity_command(result.command)
        robot.step()
        history.append((robot.time - DT, *position, force[2]))
    return np.array(history)


@pytest.mark.parametrize("reference_frame", ["base_link", "tool0"])
def test_admittance_against_a_spring_plane_rests_at_the_closed_form_equilibrium(reference_frame):
    """Reference 5 mm into the plane, f_ref = 10 N up, K_d = 1000 N/m: f (1 + k/K_d) = k (depth_ref + f_ref/K_d),
    x_ss = x_ref + (f - f_ref) / K_d. f_ref given in base_link or in the tool's axes (z down: -10 N)
    is the same push at the tool. At 6 s f_z is 8e-6 N off (the full pose task's axis rows, quadratic
    at their goal, settle slowly; 2.1e-5 N in the tool's axes, which turn with that error): tolerance 5e-5 N, 5e-9 m."""
    _, start = start_pose()
    height = start.position[2]
    reference = PoseReference(start.position - [0.0, 0.0, 0.005], start.rotation)
    stiffness, f_ref = 1000.0, 10.0
    admittance = Admittance([10.0] * 6, [1.0] * 6, [stiffness] * 6, ON, DT)
    step = ForceControlledStep(kinematic_step(), TOOL, shaping=ReferenceShaping(admittance, TOOL, BASE))
    kinematics, _ = start_pose()
    frame = KR5.frame_id(reference_frame)
    in_frame = kinematics.placement(frame).rotation.T @ [0.0, 0.0, f_ref]  # the start's axes: the tool turns little
    desired = FrameWrench(frame, np.concatenate((in_frame, np.zeros(3))))
    history = run_on_the_velocity_interface(step, lambda t: reference, height, desired, 600)
    force = PLANE_STIFFNESS * (0.005 + f_ref / stiffness) / (1.0 + PLANE_STIFFNESS / stiffness)
    position = reference.position[2] + (force - f_ref) / stiffness
    assert history[-1, 4] == pytest.approx(force, abs=5e-5), f"f_z {history[-1, 4]:.6f} N, closed form {force:.6f}"
    assert history[-1, 3] == pytest.approx(position, abs=5e-9)
    np.testing.assert_allclose(history[-1, 1:3], reference.position[:2], atol=1e-9)


def test_hybrid_control_presses_with_f_ref_and_slides_along_the_plane_on_the_reference():
    """Force along z (PI), position along the rest: 1 cm above the plane, f_ref = 10 N; from 2 s the
    reference slides 0.2 m along x at 5 cm/s to 6 s. Measured: contact at 0.50 s at v_max = 2 cm/s, peak
    11.1 N (without the anti-windup: at 0.29 s, 20.1 N), |f_z - 10| < 0.1 N from 1.16 s; while sliding
    |f_z - 10| <= 0.022 N, path error <= 0.11 mm."""
    _, start = start_pose()
    height = start.position[2] - 0.01

    def reference(t: float) -> PoseReference:
        moving = 2.0 <= t < 6.0
        x = 0.05 * float(np.clip(t - 2.0, 0.0, 4.0))
        return PoseReference(start.position + [x, 0.0, 0.0], start.rotation, np.array([0.05 * moving, 0.0, 0.0]))

    loop = ForcePI([2e-3] * 6, [1e-2] * 6, ON, DT, [0.02] * 6)
    step = ForceControlledStep(kinematic_step(), TOOL, shaping=ReferenceShaping(loop, TOOL, BASE))
    desired = FrameWrench(BASE, np.array([0, 0, 10.0, 0, 0, 0]))
    history = run_on_the_velocity_interface(step, reference, height, desired, 900)
    time, x, y, force = history[:, 0], history[:, 1], history[:, 2], history[:, 4]
    contact = time[np.argmax(force > 0.0)]
    reached = time[np.argmax(np.abs(force - 10.0) < 0.1)]
    sliding = (time > 2.2) & (time < 6.0)
    path_error = np.abs(x - np.array([reference(t).position[0] for t in time]))[sliding]
    assert reached - contact < 1.0, f"contact at {contact:.2f} s, |f_z - 10| < 0.1 N from {reached:.2f} s"
    assert force.max() < 12.0, f"the contact's peak is {force.max():.2f} N"
    assert np.abs(force[sliding] - 10.0).max() < 0.1, f"f_z off by {np.abs(force[sliding] - 10.0).max():.3g} N"
    assert path_error.max() < 1e-3 and np.abs(y - start.position[1]).max() < 1e-6
    assert force[-1] == pytest.approx(10.0, abs=5e-5)


def test_impedance_on_the_effort_interface_presses_with_f_ref_along_a_zero_stiffness_axis():
    """KR5 dynamics, the plane's force entering as J^T f at every sub-step; K_z = 0, f_ref = 10 N:
    at rest the contact force is f_ref (tau = g - J^T f_m and tau = g + J^T (K x~ - f_ref)). Measured: 9.58 N
    at 0.2 s, 9.978 N at 3 s, creeping on as the joints' smoothed Coulomb friction fades (no force feedback).
    The gains respect the wrist's inertia (0.02 kg m^2) under a torque held for dt = 10 ms."""
    kinematics, start = start_pose()
    height = start.position[2] - 0.002
    dynamics = RigidBodyDynamics(KR5, substeps=10)
    impedance = Impedance(dynamics, TOOL, BASE, [500.0, 500.0, 0.0, 5.0, 5.0, 5.0], [20.0] * 3 + [0.2] * 3)
    effort = EffortOutput(DT, ComputedTorqueControl(dynamics, 400.0, 40.0))
    step = ForceControlledStep(
        ControllerStep(KinematicControlLaw(PoseTask(KR5, "tool0"), LinearControl(2.0)), effort),
        TOOL,
        impedance=impedance,
    )
    contact_data = KR5.model.createData()
    q, qd = PRESS_START.copy(), np.zeros(6)
    desired = FrameWrench(BASE, np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0]))
    forces = []
    for _ in range(300):
        kinematics.update(q)
        tau = step.compute(kinematics, start, 0.0, qd, None, desired).command
        for _ in range(dynamics.substeps):
            jacobian = pin.computeFrameJacobian(KR5.model, contact_data, q, TOOL, pin.LOCAL_WORLD_ALIGNED)
            force = plane_force(contact_data.oMf[TOOL].translation, height)
            q, qd = dynamics.substep(q, qd, tau + jacobian[:3].T @ force, DT / dynamics.substeps)
        forces.append(force[2])
    assert forces[-1] == pytest.approx(10.0, abs=0.05), f"f_z {forces[-1]:.4f} N at 3 s"


def test_reference_shaping_acts_along_the_turned_task_frames_axes():
    """Task frame link_3 (turned at PRESS_START): a push along its x moves the reference along R_t x, a
    moment about its z turns it about R_t z, by the filters' own offsets; twists likewise (scipy's rotations)."""
    kinematics, start = start_pose()
    frame = KR5.frame_id("link_3")
    turn = kinematics.placement(frame).rotation.copy()
    admittance = Admittance([2.0] * 6, [0.7] * 6, [100.0] * 6, [True, False, False, False, False, True], DT)
    shaping = ReferenceShaping(admittance, TOOL, frame)
    push = np.concatenate((turn @ [3.0, 1.0, 0.0], turn @ [0.0, 0.5, 0.2]))  # task-frame y and rx are off
    reference = PoseReference(start.position, start.rotation, np.array([0.01, 0.0, 0.0]))
    for _ in range(5):
        shaped, sample = shaping.shape(kinematics, reference, push, np.zeros(6))
    e = admittance.offset()
    assert np.count_nonzero(e) == 2 and e[0] > 0.0 and e[5] > 0.0
    np.testing.assert_allclose(shaped.position, start.position + turn @ [e[0], 0.0, 0.0], atol=1e-15)
    expected = Rotation.from_rotvec(turn @ [0.0, 0.0, e[5]]).as_matrix() @ start.rotation
    np.testing.assert_allclose(shaped.rotation, expected, atol=1e-14)
    velocity = admittance.rates()[0]
    np.testing.assert_allclose(shaped.linear_velocity, [0.01, 0.0, 0.0] + turn @ [velocity[0], 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(shaped.angular_velocity, turn @ [0.0, 0.0, velocity[5]], atol=1e-15)
    np.testing.assert_allclose(sample.offset, e)
