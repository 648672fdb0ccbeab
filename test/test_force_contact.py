"""The issue's press and slide against the sim's own contact (robot_sim with `world` and its wrist
sensor, from the contact branch): skipped until robot_sim has them. KR5 over the kr5_table (stiffness
1e4 N/m, friction 0.5), config/kinematic_controller_press.yaml, lockstep."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import PoseStamped, WrenchStamped
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from robot_sim.parameters import SCHEMA as SIM_SCHEMA
from ros_adapters.messages import pose_stamped, reference_message, time_ns
from ros_adapters.wrench import wrench_stamped

SIM_PARAMETERS = {spec.name for spec in SIM_SCHEMA.parameters}
pytestmark = pytest.mark.skipif(
    not {"world", "wrench_sensor"} <= SIM_PARAMETERS, reason="robot_sim has no world contact nor wrist sensor yet"
)

KR5 = RobotModel.shipped("kuka_kr5")
TOOL = KR5.frame_id("tool0")
CONFIG = Path(__file__).resolve().parents[1] / "config" / "kinematic_controller_press.yaml"
#: The tool pointing down 2.5 cm above the table top (its probe ball's bottom at z = 0.415 m).
ABOVE_THE_TABLE = np.array([1.5708, -1.3, 0.4, 0.0, 0.9, 0.0])
SLIDE_FROM, SPEED, LENGTH, CYCLES = 3.0, 0.05, 0.2, 800


def run(graph, down: float, **controller) -> tuple[np.ndarray, Callable[[float], PoseReference]]:
    """Per state: t, tool position, the sensor's force in base_link axes; the reference slides along x from
    SLIDE_FROM at SPEED for LENGTH, `down` [m] below the start; wrench_reference 10 N up (the table's push)."""
    kinematics = Kinematics(KR5)
    kinematics.update(ABOVE_THE_TABLE)
    start, rotation = kinematics.placement(TOOL).translation.copy(), kinematics.placement(TOOL).rotation.copy()

    def reference(t: float) -> PoseReference:
        moving = SLIDE_FROM <= t < SLIDE_FROM + LENGTH / SPEED
        x = SPEED * float(np.clip(t - SLIDE_FROM, 0.0, LENGTH / SPEED))
        return PoseReference(start + [x, 0.0, -down], rotation, np.array([SPEED * moving, 0.0, 0.0]))

    values = yaml.safe_load(CONFIG.read_text())["kinematic_controller"]["ros__parameters"]
    node = graph.add(KinematicControllerNode, use_sim_time=True, **{**values, **controller})
    helper = graph.node("press")
    references = helper.create_publisher(MultiDOFJointTrajectory, "reference", 10)
    force_reference = helper.create_publisher(WrenchStamped, "wrench_reference", 10)
    wrenches: dict[int, WrenchStamped] = {}
    history = []
    helper.create_subscription(WrenchStamped, "wrench", lambda m: wrenches.__setitem__(time_ns(m.header.stamp), m), 100)

    def on_state(message: JointState) -> None:
        stamp = time_ns(message.header.stamp)
        state = Kinematics(KR5)
        state.update(np.array(message.position))
        placement, wrench = state.placement(TOOL), wrenches.pop(stamp, None)
        force = np.full(3, np.nan)
        if wrench is not None:
            force = placement.rotation @ [wrench.wrench.force.x, wrench.wrench.force.y, wrench.wrench.force.z]
        history.append((stamp * 1e-9, *placement.translation, *force))
        references.publish(reference_message(reference(stamp * 1e-9), stamp, "base_link", "tool0"))

    helper.create_subscription(JointState, "joint_states", on_state, 100)
    graph.spin_until(lambda: force_reference.get_subscription_count() > 0, 10, "the wrench_reference subscription")
    force_reference.publish(wrench_stamped(np.array([0, 0, 10.0, 0, 0, 0]), "base_link", 0))
    graph.spin_until(lambda: node.desired_wrench is not None, 10, "the wrench reference")
    graph.add(
        RobotSimNode, mode="lockstep", robot="kuka_kr5", world="kr5_table", initial_positions=ABOVE_THE_TABLE.tolist()
    )
    graph.spin_until(lambda: len(history) >= CYCLES, 120, f"{CYCLES} states")
    return np.array(history[:CYCLES]), reference


def assert_pressed_with_10_n_and_slid(history: np.ndarray, reference: Callable[[float], PoseReference]) -> None:
    """The issue's press and slide: within 0.1 N of 10 N less than 1 s after contact, |f_z - 10| < 0.1 N and
    the path within 1 mm while sliding, and the table's friction mu f_n = 5 N against the motion."""
    time, x, fx, fz = history[:, 0], history[:, 1], history[:, 4], history[:, 6]
    contact = time[np.argmax(fz > 0.05)]
    reached = time[np.argmax(np.abs(fz - 10.0) < 0.1)]
    sliding = (time > SLIDE_FROM + 0.2) & (time < SLIDE_FROM + LENGTH / SPEED)
    path_error = np.abs(x - np.array([reference(t).position[0] for t in time]))[sliding]
    assert reached - contact < 1.0, f"contact at {contact:.2f} s, within 0.1 N of 10 N from {reached:.2f} s"
    assert np.abs(fz[sliding] - 10.0).max() < 0.1, f"f_z off by {np.abs(fz[sliding] - 10.0).max():.3g} N"
    assert path_error.max() < 1e-3, f"path error {path_error.max() * 1e3:.3g} mm"
    assert np.nanmean(fx[sliding]) == pytest.approx(-5.0, rel=0.05)  # the table's friction, mu f_n


def test_hybrid_presses_the_table_with_10_n_and_slides_along_it(graph):
    """Measured (scratch merge with the contact branch, load ~14): contact at 1.27 s (v_max 2 cm/s over
    2.5 cm), peak 11.07 N, |f_z - 10| < 0.1 N 0.12 s later; sliding 0.2 m at 5 cm/s: |f_z - 10| <= 0.0009 N,
    path error 0.018 mm, friction -5.0 N along x (mu 0.5 of 10 N)."""
    history, reference = run(graph, 0.0)
    assert_pressed_with_10_n_and_slid(history, reference)


def test_without_force_control_a_position_command_into_the_table_gets_what_its_spring_gives(graph):
    """The same press as a position command 1.5 cm into the table (reference 4 cm below the start): the
    sensor reports the table's k * depth, ~146 N (measured 145.5 N), not the 10 N asked for."""
    history, _ = run(graph, 0.04, force_control="none")
    fz = history[:, 6]
    assert fz[250] == pytest.approx(1e4 * 0.015, rel=0.05) and fz[250] > 100.0


def test_an_external_wrench_step_moves_the_admittance_as_its_second_order_response(graph):
    """robot_sim's external_wrench of 20 N along base x in free space, felt by its wrist sensor;
    admittance along x (M 10 kg, zeta 0.5, K 400 N/m) on the velocity interface: the tool's
    displacement follows the closed-form response within 5 % of its 5.8 cm peak (measured in the scratch
    merge: 0.33 mm, 0.6 %)."""
    from test_force_control import PRESS_START, second_order_step
    from test_force_graph import ADMITTANCE_ALONG_X, MASS, PUSH, RATIO, STIFFNESS

    kinematics = Kinematics(KR5)
    kinematics.update(PRESS_START)
    x0 = float(kinematics.placement(TOOL).translation[0])
    target = PoseReference(kinematics.placement(TOOL).translation.copy(), kinematics.placement(TOOL).rotation.copy())
    node = graph.add(
        KinematicControllerNode,
        use_sim_time=True,
        **ADMITTANCE_ALONG_X,
    )
    helper = graph.node("push")
    poses = helper.create_publisher(PoseStamped, "target_pose", 10)
    graph.spin_until(lambda: poses.get_subscription_count() > 0, 10, "the target_pose subscription")
    poses.publish(pose_stamped(target, 0, "base_link"))
    graph.spin_until(lambda: node.source == "target_pose", 10, "the target")
    positions: list[float] = []
    helper.create_subscription(
        JointState, "joint_states", lambda m: positions.append(_tool_x(np.array(m.position))), 100
    )
    sim = graph.add(RobotSimNode, mode="lockstep", robot="kuka_kr5", initial_positions=PRESS_START.tolist())
    push = helper.create_publisher(WrenchStamped, "external_wrench", 10)
    graph.spin_until(lambda: push.get_subscription_count() > 0, 10, "the external_wrench subscription")
    push.publish(wrench_stamped(np.array([PUSH, 0, 0, 0, 0, 0]), "base_link", 0))
    graph.spin_until(lambda: node.force_part.law.steps > 0 or sim.sim.steps > 200, 30, "the push felt")
    graph.spin_until(lambda: node.force_part.law.steps >= 300, 60, "300 admittance steps")
    steps, cycles = node.force_part.law.steps, node.cycles
    first = cycles - steps  # the cycle of the first step; the tool is at e one cycle later
    e = second_order_step(MASS, 2 * RATIO * np.sqrt(MASS * STIFFNESS), STIFFNESS, PUSH, np.arange(1, steps + 1) * 0.01)
    moved = np.array(positions[first + 1 : first + 1 + steps]) - x0
    deviation = np.abs(moved - e[: len(moved)]).max()
    assert deviation <= 0.05 * e.max(), f"{deviation:.3g} m off the closed form, peak {e.max():.3g} m"


def _tool_x(q: np.ndarray) -> float:
    kinematics = Kinematics(KR5)
    kinematics.update(q)
    return float(kinematics.placement(TOOL).translation[0])


#: The rate a real impedance controller runs at (1 kHz), for the sim's step and the controller's period alike.
IMPEDANCE_RATE_DT = 0.001


def test_an_external_wrench_step_moves_the_shaped_impedance_as_its_second_order_response(graph):
    """robot_sim's external_wrench of 20 N along base x in free space on the effort interface (the KR5's
    dynamics, its wrist sensor): impedance with inertia shaping, M_d 10 kg, zeta 0.5, K_d 400 N/m along the
    linear axes, sim dt and command_period 1 ms in lockstep, as a real impedance controller runs. From rest at
    the onset (the state k whose step is the first the push acts over), the tool's x displacement follows
    M e'' + D e' + K e = F's closed form from e = e' = 0 within 5 % of the 5.8 cm peak over 1.5 s: measured
    0.35 mm (0.60 %). The push arrives after the sample at t_k is published, so over that one step the law has
    f_m = 0 and the robot's own Lambda_xx (~4 kg) takes it; the controller answers every state with the wrench
    of the same stamp (published before joint_states), so that one step is all. At dt 10 ms that step is
    10 times longer: 3.35 mm (5.75 %) from the onset, 1.28 mm (2.2 %) from the first state sensing the push."""
    from test_force_control import PRESS_START
    from test_force_graph import MASS, PUSH, RATIO, STIFFNESS

    dt, cycles = IMPEDANCE_RATE_DT, round(1.5 / IMPEDANCE_RATE_DT)  # the peak (0.57 s) and the undershoot (1.15 s)
    damping = 2 * RATIO * np.sqrt(MASS * STIFFNESS)
    kinematics = Kinematics(KR5)
    kinematics.update(PRESS_START)
    x0 = float(kinematics.placement(TOOL).translation[0])
    target = PoseReference(kinematics.placement(TOOL).translation.copy(), kinematics.placement(TOOL).rotation.copy())
    controller = graph.add(
        KinematicControllerNode,
        use_sim_time=True,
        end_effector_frame="tool0",
        output_interface="effort",
        command_period=dt,
        force_control="impedance",
        **{
            "impedance.mass": [MASS] * 3 + [0.5] * 3,
            "impedance.stiffness": [STIFFNESS] * 3 + [50.0] * 3,
            "impedance.damping": [damping] * 3 + [10.0] * 3,
        },
    )
    helper = graph.node("push")
    poses = helper.create_publisher(PoseStamped, "target_pose", 10)
    graph.spin_until(lambda: poses.get_subscription_count() > 0, 10, "the target_pose subscription")
    poses.publish(pose_stamped(target, 0, "base_link"))
    sensed: dict[int, float] = {}
    states: list[tuple[int, float]] = []
    answered: list[tuple[int, int | None]] = []  # (state stamp, stamp of the wrench its cycle takes)
    fresh_wrench = controller._fresh_wrench

    def spied_fresh_wrench(stamp: int):  # the cycle's own intake, to check which sample it answers with
        answered.append((stamp, None if controller.measured_wrench is None else controller.measured_wrench[0]))
        return fresh_wrench(stamp)

    controller._fresh_wrench = spied_fresh_wrench

    def on_state(message: JointState) -> None:
        states.append((time_ns(message.header.stamp), _tool_x(np.array(message.position)) - x0))

    force = lambda m: np.linalg.norm([m.wrench.force.x, m.wrench.force.y, m.wrench.force.z])  # noqa: E731
    helper.create_subscription(
        WrenchStamped, "wrench", lambda m: sensed.__setitem__(time_ns(m.header.stamp), force(m)), 100
    )
    helper.create_subscription(JointState, "joint_states", on_state, 100)
    sim = graph.add(RobotSimNode, mode="lockstep", robot="kuka_kr5", dt=dt, initial_positions=PRESS_START.tolist())
    push = helper.create_publisher(WrenchStamped, "external_wrench", 10)
    graph.spin_until(lambda: push.get_subscription_count() > 0 and sim.sim.steps > 20, 10, "the sim running")
    push.publish(wrench_stamped(np.array([PUSH, 0, 0, 0, 0, 0]), "base_link", 0))
    graph.spin_until(lambda: sim.sim.push is not None, 10, "the push")
    graph.spin_until(
        lambda: len(states) >= sim.sim.steps + 1 and sim.sim.steps >= cycles + 40, 60, f"{cycles} steps with the push"
    )
    stamps, moved = (np.array(column) for column in zip(*states, strict=True))
    onset = int(np.argmax([sensed.get(stamp, 0.0) > PUSH / 2 for stamp in stamps])) - 1
    assert onset > 0 and np.all(np.abs(moved[: onset + 1]) < 1e-9), "not at rest until the onset"
    assert moved[onset + 1] > 0.0, "the push did not act over the onset's step"
    stale = [(state, wrench) for state, wrench in answered[1:] if wrench != state]
    assert not stale, f"cycles holding another step's wrench (state, wrench stamps): {stale[:3]}"
    t = (stamps[onset : onset + cycles] - stamps[onset]) * 1e-9
    e = free_and_forced_response(MASS, damping, STIFFNESS, PUSH, 0.0, 0.0, t)
    deviation = np.abs(moved[onset : onset + cycles] - e).max()
    assert deviation <= 0.05 * e.max(), f"{deviation:.3g} m off the closed form from rest, peak {e.max():.3g} m"


def free_and_forced_response(
    mass: float, damping: float, stiffness: float, force: float, e0: float, v0: float, t: np.ndarray
) -> np.ndarray:
    """e(t) of M e'' + D e' + K e = F from e(0) = e0, e'(0) = v0 (distinct characteristic roots r1, r2):
    e = F/K + c1 e^{r1 t} + c2 e^{r2 t} with c1 + c2 = e0 - F/K, r1 c1 + r2 c2 = v0."""
    r1, r2 = np.roots([mass, damping, stiffness]).astype(complex)
    c1, c2 = np.linalg.solve(np.array([[1.0, 1.0], [r1, r2]]), np.array([e0 - force / stiffness, v0], dtype=complex))
    return (force / stiffness + c1 * np.exp(r1 * t) + c2 * np.exp(r2 * t)).real


def test_impedance_with_a_force_loop_presses_the_table_with_10_n_and_slides_along_it(graph):
    """The same press on the effort interface (the KR5's dynamics): the shaped impedance (M_d 5 kg, K_d 2e4 N/m,
    critically damped, on the linear axes) as the inner motion loop, z force-controlled by the hybrid.* PI moving
    its reference (config/kinematic_controller_press_impedance.yaml). Measured (load ~12): contact at 1.24 s,
    peak 11.49 N, |f_z - 10| < 0.1 N 0.15 s later; sliding 0.2 m at 5 cm/s: |f_z - 10| <= 0.0002 N, path error
    0.25 mm (the table's 5 N friction over K_x: in the model, e = f_m / K), friction -5.0 N along x. Without the
    force loop (impedance only): 0.68 N, 2.0 mm."""
    impedance = CONFIG.with_name("kinematic_controller_press_impedance.yaml").read_text()
    history, reference = run(graph, 0.0, **yaml.safe_load(impedance)["kinematic_controller"]["ros__parameters"])
    assert_pressed_with_10_n_and_slid(history, reference)
