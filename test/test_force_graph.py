"""Force control through the graph (robot_sim in lockstep with its own wrist sensor off,
kinematic_controller, a test publisher of wrench messages standing in for the sensor, so the
wrench is exactly the one the closed form assumes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import PoseStamped, WrenchStamped
from sensor_msgs.msg import JointState
from test_force_control import (
    ON,
    PRESS_START,
    kinematic_step,
    plane_force,
    run_on_the_velocity_interface,
    second_order_step,
    start_pose,
)
from trajectory_msgs.msg import MultiDOFJointTrajectory

from control_core.control.force_control import ForcePI, ReferenceShaping
from control_core.control.force_step import ForceControlledStep, FrameWrench
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.messages import pose_stamped, reference_message, time_ns
from ros_adapters.wrench import wrench_stamped

KR5 = RobotModel.shipped("kuka_kr5")
CONFIG = Path(__file__).resolve().parents[1] / "config" / "kinematic_controller_press.yaml"
TOOL = KR5.frame_id("tool0")
MASS, RATIO, STIFFNESS, PUSH = 10.0, 0.5, 400.0, 20.0
X_ONLY = [True, False, False, False, False, False]


class Sensor:
    """Answers each joint_states with a wrench of its stamp: PUSH along base x, in the tool's axes at its origin."""

    def __init__(self, graph, kinematics: Kinematics) -> None:
        self.node = graph.node("sensor")
        self.publisher = self.node.create_publisher(WrenchStamped, "wrench", 10)
        self.kinematics = kinematics
        self.on = True
        self.positions: list[tuple[float, float]] = []  # (t, tool x)
        self.node.create_subscription(JointState, "joint_states", self.on_state, 10)

    def on_state(self, message: JointState) -> None:
        stamp = time_ns(message.header.stamp)
        self.kinematics.update(np.array(message.position))
        placement = self.kinematics.placement(TOOL)
        self.positions.append((stamp * 1e-9, float(placement.translation[0])))
        if self.on:
            force = placement.rotation.T @ [PUSH, 0.0, 0.0]
            self.publisher.publish(wrench_stamped(np.concatenate((force, np.zeros(3))), "tool0", stamp))


#: The admittance both graph tests drive: M, zeta, K along base x only, on the tool.
ADMITTANCE_ALONG_X = {
    "end_effector_frame": "tool0",
    "gain": 20.0,
    "force_control": "admittance",
    "admittance.selected_axes": X_ONLY,
    "admittance.mass": [MASS] * 6,
    "admittance.damping_ratio": [RATIO] * 6,
    "admittance.stiffness": [STIFFNESS] * 6,
}


def start(graph, **controller):
    kinematics = Kinematics(KR5)
    kinematics.update(PRESS_START)
    placement = kinematics.placement(TOOL)
    sensor = Sensor(graph, Kinematics(KR5))
    node = graph.add(
        KinematicControllerNode,
        use_sim_time=True,
        **ADMITTANCE_ALONG_X,
        **controller,
    )
    target = graph.node("target").create_publisher(PoseStamped, "target_pose", 10)
    graph.spin_until(lambda: target.get_subscription_count() > 0, 10, "the controller's target_pose subscription")
    reference = PoseReference(placement.translation.copy(), placement.rotation.copy())
    target.publish(pose_stamped(reference, 0, "base_link"))
    graph.spin_until(lambda: node.source == "target_pose", 10, "the target pose")
    sim = graph.add(
        RobotSimNode, mode="lockstep", robot="kuka_kr5", initial_positions=PRESS_START.tolist(), wrench_sensor=False
    )
    return node, sim, sensor, float(placement.translation[0])


def test_an_admittance_pushed_by_a_20_n_wrench_moves_the_tool_as_the_closed_form_predicts(graph):
    """M = 10 kg, zeta = 0.5, K = 400 N/m along base x, 20 N: the filter's offset is the closed-form
    e(t) at its step count (1e-9 relative), the tool's displacement follows it within 5 % of the peak
    (measured: 1.5 mm of a 5.8 cm peak, 2.6 %), and when the wrench stops the admittance holds."""
    node, sim, sensor, x0 = start(graph)
    graph.spin_until(lambda: sim.sim.steps >= 300, 60, "300 lockstep steps")
    law = node.force_part.law
    steps = law.steps
    assert 290 <= steps <= 300, f"the filter stepped {steps} times in 300 cycles"
    e = second_order_step(MASS, 2 * RATIO * np.sqrt(MASS * STIFFNESS), STIFFNESS, PUSH, np.arange(1, steps + 1) * 0.01)
    assert law.offset()[0] == pytest.approx(e[-1], rel=1e-9)  # the wrench went through the tool's axes
    assert np.all(law.offset()[1:] == 0.0)
    # the filter's first step came at cycle k0 = cycles - steps; the tool is at e one cycle later
    first = node.cycles - steps
    times = np.array([t for t, _ in sensor.positions])
    displacement = np.array([x for _, x in sensor.positions]) - x0
    k = np.arange(first + 1, first + 1 + steps)
    k = k[k < len(times)]
    deviation = np.abs(displacement[k] - e[: len(k)]).max()
    peak = e.max()
    assert deviation <= 0.05 * peak, (
        f"the tool's x deviates from the closed form by {deviation:.3g} m, peak {peak:.3g} m"
    )
    assert times[k[0]] == pytest.approx((first + 1) * 0.01)

    _, message, values = node.report()
    assert values["force_control"] == "admittance" and values["contact"] == "in contact"
    measured = np.array(values["measured_wrench"].strip("[]").split(), dtype=float)
    np.testing.assert_allclose(measured[:3], [PUSH, 0.0, 0.0], atol=1e-3)

    sensor.on = False
    held_from = sim.sim.steps
    graph.spin_until(lambda: sim.sim.steps >= held_from + 20, 30, "20 more steps without the sensor")
    held = law.offset()[0]
    graph.spin_until(lambda: sim.sim.steps >= held_from + 40, 30, "20 more")
    assert law.offset()[0] == held
    _, message, _ = node.report()
    assert "wrench stale or missing" in message, message


@pytest.mark.parametrize(
    ("topic", "frame", "vector", "reason"),
    [
        ("wrench", "tool0", [float("nan"), 0, 0, 0, 0, 0], "non-finite"),
        ("wrench", "tool0", [0, 0, 1e6, 0, 0, 0], "beyond max_wrench"),
        ("wrench", "", [1, 0, 0, 0, 0, 0], "no header.frame_id"),
        ("wrench_reference", "moon", [0, 0, 10, 0, 0, 0], "has no frame 'moon'"),
        ("wrench_reference", "base_link", [0, 0, float("inf"), 0, 0, 0], "non-finite"),
    ],
    ids=["nan", "huge", "no_frame", "unknown_frame", "inf_reference"],
)
def test_bad_wrenches_are_refused_with_a_reason_and_counted(graph, topic, frame, vector, reason):
    node = graph.add(KinematicControllerNode, force_control="admittance")
    publisher = graph.node("bad").create_publisher(WrenchStamped, topic, 10)
    graph.spin_until(lambda: publisher.get_subscription_count() > 0, 10, f"the controller's {topic} subscription")
    publisher.publish(wrench_stamped(np.array(vector, dtype=float), frame, 0))
    graph.spin_until(lambda: node.rejected.get(topic, 0) == 1, 10, f"the {topic} refusal")
    assert reason in node.last_rejection and node.measured_wrench is None and node.desired_wrench is None
    values = node.report()[2]
    assert values["rejected_wrenches" if topic == "wrench" else "rejected_wrench_references"] == 1


@pytest.mark.parametrize(
    ("values", "reason"),
    [
        ({"force_control": "impedance"}, "needs output_interface effort"),
        ({"force_control": "admittance", "task": "joint"}, "needs a pose task"),
        ({"force_control": "hybrid", "control.frame.id": "moon"}, "control.frame.id"),
        ({"force_control": "admittance", "admittance.mass": [1.0] * 5}, "admittance.mass"),
        (
            {"force_control": "impedance", "output_interface": "effort", "impedance.mass": [5.0] * 3 + [0.0] * 3},
            "all 0 .no inertia shaping. or all > 0",
        ),
        (
            {"force_control": "impedance", "output_interface": "effort", "impedance.force_axes": ON},
            "force_axes needs inertia shaping",
        ),
    ],
    ids=["impedance_on_velocity", "joint_task", "unknown_task_frame", "five_masses", "some_masses", "loop_unshaped"],
)
def test_force_parameters_that_cannot_work_are_refused_whole(graph, values, reason):
    with pytest.raises(ValueError, match=reason):
        KinematicControllerNode(context=graph.context, parameter_overrides=_parameters(values))


def _parameters(values):
    from graph import parameters

    return parameters(**values)


def sliding_reference(start: PoseReference):
    """The start pose; from 1.5 s it slides along x at 5 cm/s for 2 s (0.1 m)."""

    def reference(t: float) -> PoseReference:
        moving = 1.5 <= t < 3.5
        x = 0.05 * float(np.clip(t - 1.5, 0.0, 2.0))
        return PoseReference(start.position + [x, 0.0, 0.0], start.rotation, np.array([0.05 * moving, 0.0, 0.0]))

    return reference


class PlaneSensor:
    """A spring plane under the tool closing the loop through the graph: for each joint_states, the
    wrench f = k max(0, depth) along +z (in the tool's axes) and the reference sample, both of its stamp."""

    def __init__(self, graph, height: float, reference) -> None:
        self.node = graph.node("plane")
        self.wrench = self.node.create_publisher(WrenchStamped, "wrench", 10)
        self.reference_publisher = self.node.create_publisher(MultiDOFJointTrajectory, "reference", 10)
        self.kinematics, self.height, self.reference = Kinematics(KR5), height, reference
        self.history: list[tuple[float, float, float, float, float]] = []  # t, tool x, y, z, f_z
        self.node.create_subscription(JointState, "joint_states", self.on_state, 10)

    def on_state(self, message: JointState) -> None:
        stamp = time_ns(message.header.stamp)
        self.kinematics.update(np.array(message.position))
        placement = self.kinematics.placement(TOOL)
        force = plane_force(placement.translation, self.height)
        self.history.append((stamp * 1e-9, *placement.translation, force[2]))
        self.wrench.publish(wrench_stamped(np.concatenate((placement.rotation.T @ force, np.zeros(3))), "tool0", stamp))
        self.reference_publisher.publish(reference_message(self.reference(stamp * 1e-9), stamp, "base_link", "tool0"))


def test_hybrid_press_and_slide_through_the_graph_equals_the_core_loop(graph):
    """The core test's press and slide (test_force_control.py: PI k_P 2e-3, k_I 1e-2, v_max 2 cm/s on z, f_ref 10 N,
    a plane of 1e4 N/m 1 cm under the tool) with robot_sim and kinematic_controller in lockstep: the
    same tool positions and forces as the core loop's, cycle for cycle, and the press holds 10 N
    within 0.1 N while sliding with a path error under 1 mm."""
    _, start_reference = start_pose()
    height = start_reference.position[2] - 0.01
    reference = sliding_reference(start_reference)
    cycles = 400
    loop = ForcePI([2e-3] * 6, [1e-2] * 6, ON, 0.01, [0.02, 0.02, 0.02, 0.2, 0.2, 0.2])  # the node's v_max
    step = ForceControlledStep(kinematic_step(), TOOL, shaping=ReferenceShaping(loop, TOOL, KR5.frame_id("base_link")))
    desired = FrameWrench(KR5.frame_id("base_link"), np.array([0, 0, 10.0, 0, 0, 0]))
    core = run_on_the_velocity_interface(step, reference, height, desired, cycles)

    sensor = PlaneSensor(graph, height, reference)
    node = graph.add(
        KinematicControllerNode,
        use_sim_time=True,
        end_effector_frame="tool0",
        gain=20.0,
        force_control="hybrid",
        **{
            "hybrid.selected_axes": ON,
            "hybrid.proportional_gain": [2e-3] * 6,
            "hybrid.integral_gain": [1e-2] * 6,
        },
    )
    force_reference = graph.node("force_reference").create_publisher(WrenchStamped, "wrench_reference", 10)
    graph.spin_until(lambda: force_reference.get_subscription_count() > 0, 10, "the wrench_reference subscription")
    force_reference.publish(wrench_stamped(np.array([0, 0, 10.0, 0, 0, 0]), "base_link", 0))
    graph.spin_until(lambda: node.desired_wrench is not None, 10, "the wrench reference")
    sim = graph.add(
        RobotSimNode, mode="lockstep", robot="kuka_kr5", initial_positions=PRESS_START.tolist(), wrench_sensor=False
    )
    graph.spin_until(lambda: len(sensor.history) >= cycles, 60, f"{cycles} lockstep states")
    through_graph = np.array(sensor.history[:cycles])
    np.testing.assert_allclose(through_graph[:, :4], core[:, :4], atol=1e-12)
    np.testing.assert_allclose(through_graph[:, 4], core[:, 4], atol=1e-8)
    time, x, force = through_graph[:, 0], through_graph[:, 1], through_graph[:, 4]
    sliding = (time > 1.7) & (time < 3.5)
    path_error = np.abs(x - np.array([reference(t).position[0] for t in time]))[sliding]
    assert np.abs(force[sliding] - 10.0).max() < 0.1 and path_error.max() < 1e-3
    _, _, values = node.report()
    assert values["contact"] == "in contact" and sim.sim.steps >= cycles - 1


def test_the_shipped_press_configuration_builds_a_hybrid_controller_on_z(graph):
    values = yaml.safe_load(CONFIG.read_text())["kinematic_controller"]["ros__parameters"]
    node = graph.add(KinematicControllerNode, **values)
    assert isinstance(node.force_part.law, ForcePI)
    assert node.force_part.law.selected.tolist() == ON


def test_impedance_on_the_effort_interface_rests_where_the_spring_balances_f_ref(graph):
    """Free space, the KR5's dynamics in robot_sim: tau = J^T (K x~ + D x~' - f_ref) + g(q) rests at
    K x~ = f_ref, so f_ref = 20 N along base x with K_x = 1000 N/m puts the tool 2 cm behind x_d along x.
    Measured at 4 s: -19.1 mm along x, 0.18 mm along z: the joints' Coulomb friction (up to 1.5 N m,
    smoothed) holds the last millimetre, as a real arm's does without force feedback."""
    kinematics = Kinematics(KR5)
    kinematics.update(PRESS_START)
    placement = kinematics.placement(TOOL)
    node = graph.add(
        KinematicControllerNode,
        use_sim_time=True,
        end_effector_frame="tool0",
        output_interface="effort",
        force_control="impedance",
        **{"impedance.stiffness": [1000.0, 1000.0, 1000.0, 5.0, 5.0, 5.0]},
    )
    helper = graph.node("impedance_inputs")
    target = helper.create_publisher(PoseStamped, "target_pose", 10)
    force_reference = helper.create_publisher(WrenchStamped, "wrench_reference", 10)
    graph.spin_until(lambda: force_reference.get_subscription_count() > 0, 10, "the controller's subscriptions")
    target.publish(pose_stamped(PoseReference(placement.translation.copy(), placement.rotation.copy()), 0, "base_link"))
    force_reference.publish(wrench_stamped(np.array([20.0, 0, 0, 0, 0, 0]), "base_link", 0))
    graph.spin_until(lambda: node.source == "target_pose" and node.desired_wrench is not None, 10, "the inputs")
    sim = graph.add(
        RobotSimNode, mode="lockstep", robot="kuka_kr5", initial_positions=PRESS_START.tolist(), wrench_sensor=False
    )
    graph.spin_until(lambda: sim.sim.steps >= 400, 60, "400 lockstep steps")
    start = placement.translation.copy()
    kinematics.update(sim.sim.q)
    np.testing.assert_allclose(kinematics.placement(TOOL).translation - start, [-0.02, 0.0, 0.0], atol=1.5e-3)
