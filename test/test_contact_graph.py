"""Contact, the wrist sensor and external_wrench through the graph (robot_sim in lockstep, a test
node commanding it on every state): readings against closed forms and pinocchio's kinematics."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from robot_sim.node import RobotSimNode
from ros_adapters.messages import time_ns

KR5 = RobotModel.shipped("kuka_kr5")
#: tool0 pointing down over kr5_table's table at (0.2, 0.55), the probe ball 1 mm into the top.
PRESS = np.array([1.2228, -1.1698, 0.2989, 0.0021, 0.8709, 1.2241])
TABLE_TOP, PROBE_RADIUS, STIFFNESS, DAMPING, FRICTION = 0.39, 0.01, 1.0e4, 1.0e2, 0.5
SLIP_VELOCITY = 0.01  # robot_sim's contact_slip_velocity default
TOOL = KR5.frame_id("tool0")


def kinematics(q: np.ndarray) -> tuple[pin.SE3, np.ndarray]:
    """tool0's placement and world-aligned Jacobian at q (pinocchio)."""
    data = KR5.model.createData()
    pin.computeJointJacobians(KR5.model, data, q)
    pin.updateFramePlacements(KR5.model, data)
    return data.oMf[TOOL].copy(), pin.getFrameJacobian(KR5.model, data, TOOL, pin.LOCAL_WORLD_ALIGNED)


def above_the_table(height: float) -> np.ndarray:
    """PRESS moved so the ball's bottom is `height` above the table top (Newton on z, tool twist held)."""
    q = PRESS.copy()
    for _ in range(20):
        placement, jacobian = kinematics(q)
        error = TABLE_TOP + height - (placement.translation[2] - PROBE_RADIUS)
        q = q + np.linalg.solve(jacobian, np.array([0, 0, error, 0, 0, 0]))
    return q


class Recorder:
    """joint_states and wrench by stamp; `command(q, qd, k)` published on each new state."""

    def __init__(
        self, graph, topic: str, command: Callable[[np.ndarray, np.ndarray, int], np.ndarray], active: bool = True
    ) -> None:
        self.active = active  # inactive: states are recorded, no command goes (the lockstep sim waits)
        self.states: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self.wrenches: dict[int, WrenchStamped] = {}
        node = graph.node("driver")
        self.publisher = node.create_publisher(Float64MultiArray, topic, 10)
        self.pushes = node.create_publisher(WrenchStamped, "external_wrench", 10)
        self.command = command
        node.create_subscription(JointState, "joint_states", self.on_state, 100)
        node.create_subscription(
            WrenchStamped, "wrench", lambda m: self.wrenches.setdefault(time_ns(m.header.stamp), m), 100
        )

    def on_state(self, message: JointState) -> None:
        stamp = time_ns(message.header.stamp)
        if stamp in self.states:
            return  # a lockstep repeat
        self.states[stamp] = (np.array(message.position), np.array(message.velocity), np.array(message.effort))
        if self.active:
            self._send(stamp)

    def _send(self, stamp: int) -> None:
        q, qd, _ = self.states[stamp]
        self.publisher.publish(Float64MultiArray(data=self.command(q, qd, len(self.states) - 1).tolist()))

    def push_then_start(self, graph, sim: RobotSimNode, message: WrenchStamped) -> None:
        """With the lockstep sim waiting at its first state: the push, then the commands."""
        graph.spin_until(lambda: self.states and self.pushes.get_subscription_count() > 0, 10, "the sim")
        self.pushes.publish(message)
        graph.spin_until(lambda: sim.sim.push is not None, 10, "the push taken")
        self.active = True
        self._send(max(self.states))

    def reading(self, stamp: int) -> np.ndarray:
        w = self.wrenches[stamp].wrench
        return np.array([w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z])


def push(force: list[float], torque: list[float], frame: str) -> WrenchStamped:
    message = WrenchStamped()
    message.header.frame_id = frame
    (message.wrench.force.x, message.wrench.force.y, message.wrench.force.z) = force
    (message.wrench.torque.x, message.wrench.torque.y, message.wrench.torque.z) = torque
    return message


def run(graph, recorder: Recorder, sim: RobotSimNode, steps: int) -> None:
    graph.spin_until(lambda: sim.sim.steps >= steps, 120, f"{steps} lockstep steps")
    graph.spin_until(lambda: len(recorder.wrenches) > steps, 10, "the last wrench")


def test_velocity_press_into_the_table_reads_k_depth_in_the_sensor_frame(graph) -> None:
    """The tool comes down at 1 cm/s from 2 mm above the table for 0.5 s, then stops: each reading is
    R^T [f_t; k d + c d'] (the table's normal is z), with d from pinocchio's tool0 placement at the
    published q, d' about 1 cm/s while moving and 0 once stopped, f_t the regularized Coulomb
    friction of the small slip (u is solved at the previous state); the stamps are joint_states'."""
    speed, moving = 0.01, 50

    def command(q: np.ndarray, qd: np.ndarray, k: int) -> np.ndarray:
        _, jacobian = kinematics(q)
        return np.linalg.solve(jacobian, np.array([0, 0, -speed if k < moving else 0.0, 0, 0, 0]))

    recorder = Recorder(graph, "velocity_commands", command)
    sim = graph.add(RobotSimNode, mode="lockstep", world="kr5_table", initial_positions=above_the_table(0.002).tolist())
    run(graph, recorder, sim, moving + 20)
    assert set(recorder.states) <= set(recorder.wrenches)  # every state has its reading, same stamp
    touching = 0
    for stamp, (q, qd, _) in recorder.states.items():
        placement, jacobian = kinematics(q)
        centre = placement.translation
        depth = TABLE_TOP - (centre[2] - PROBE_RADIUS)
        # the contact point: midway between the ball's bottom and the table top, under the centre
        point = np.array([centre[0], centre[1], 0.5 * (centre[2] - PROBE_RADIUS + TABLE_TOP)])
        twist = jacobian @ qd
        velocity = twist[:3] + np.cross(twist[3:], point - centre)
        normal = max(0.0, STIFFNESS * depth - DAMPING * velocity[2]) if depth > 0 else 0.0
        slip = np.array([velocity[0], velocity[1], 0.0])
        speed = np.linalg.norm(slip)
        friction = -FRICTION * normal * math.tanh(speed / SLIP_VELOCITY) * slip / speed if speed else np.zeros(3)
        force = friction + [0, 0, normal]
        touching += depth > 0
        reading = recorder.reading(stamp)
        assert recorder.wrenches[stamp].header.frame_id == "tool0"
        np.testing.assert_allclose(reading[:3], placement.rotation.T @ force, atol=1e-8)
        np.testing.assert_allclose(reading[3:], placement.rotation.T @ np.cross(point - centre, force), atol=1e-8)
    last = max(recorder.states)
    q_last = recorder.states[last][0]
    final_depth = TABLE_TOP - (kinematics(q_last)[0].translation[2] - PROBE_RADIUS)
    assert final_depth == pytest.approx(0.003, abs=1e-6)  # 0.5 s at 1 cm/s from 2 mm above
    assert recorder.reading(last)[:3] @ kinematics(q_last)[0].rotation.T[:, 2] == pytest.approx(
        STIFFNESS * final_depth, abs=1e-8
    )  # k d = 30 N along the table's normal, at rest
    assert touching > 20
    _, _, values = sim.report()
    assert values["contacts"] == 1 and float(values["max_penetration"]) == pytest.approx(final_depth, rel=1e-5)


def test_external_wrench_on_a_held_arm_reads_back_and_needs_J_transpose(graph) -> None:
    """Effort interface, no world: tau = G(q) - J^T F holds the KR5 still against a push F (the
    kineto-static duality), to 1e-9 rad; the sensor reads F rotated into tool0."""
    dynamics = RigidBodyDynamics(KR5)
    force, torque = np.array([20.0, -5.0, 8.0]), np.array([0.3, -0.2, 0.5])
    q0 = KR5.initial_positions
    placement, jacobian = kinematics(q0)
    world = np.concatenate([force, torque])  # pushed in base_link's axes
    holding = dynamics.gravity(q0) - jacobian.T @ world
    recorder = Recorder(graph, "effort_commands", lambda q, qd, k: holding, active=False)
    sim = graph.add(RobotSimNode, mode="lockstep")
    recorder.push_then_start(graph, sim, push(force.tolist(), torque.tolist(), "base_link"))
    run(graph, recorder, sim, 100)
    stamps = sorted(recorder.states)[1:]
    expected = np.concatenate([placement.rotation.T @ force, placement.rotation.T @ torque])
    for stamp in stamps:
        q, _, _ = recorder.states[stamp]
        assert np.abs(q - q0).max() < 1e-9
        np.testing.assert_allclose(recorder.reading(stamp), expected, atol=1e-9)
    np.testing.assert_allclose(recorder.states[stamps[-1]][2], holding, atol=1e-12)


def test_external_wrench_refused_for_a_bad_frame_or_nan_and_timed_out(graph) -> None:
    recorder = Recorder(graph, "velocity_commands", lambda q, qd, k: np.zeros(6), active=False)
    sim = graph.add(RobotSimNode, mode="lockstep", external_wrench_timeout=0.05)
    graph.spin_until(lambda: recorder.pushes.get_subscription_count() > 0, 10, "the sim's external_wrench")
    recorder.pushes.publish(push([1.0, 0, 0], [0, 0, 0], "gripper"))
    recorder.pushes.publish(push([math.nan, 0, 0], [0, 0, 0], "tool0"))
    graph.spin_until(lambda: sim.sim.push_counters.rejected == 2, 10, "two refusals")
    assert "non-finite" in sim.last_push_rejection and sim.sim.push is None
    recorder.push_then_start(graph, sim, push([0, 0, 10.0], [0, 0, 0], "tool0"))
    run(graph, recorder, sim, 10)
    readings = [recorder.reading(stamp)[2] for stamp in sorted(recorder.states)]
    # taken after the state at t = 0, held for 0.05 s: felt at t = 0.01 ... 0.04, gone at 0.05
    np.testing.assert_allclose(readings, [0.0, 10.0, 10.0, 10.0, 10.0] + [0.0] * (len(readings) - 5), atol=1e-12)
    _, _, values = sim.report()
    assert values["external_wrenches"] == "1 accepted, 2 refused"


def test_sensor_noise_bias_and_filter_through_the_graph(graph) -> None:
    bias = [0.5, -1.0, 2.0, 0.01, -0.02, 0.03]
    recorder = Recorder(graph, "velocity_commands", lambda q, qd, k: np.zeros(6))
    sim = graph.add(
        RobotSimNode,
        mode="lockstep",
        wrench_bias=bias,
        wrench_force_noise_std=0.2,
        wrench_torque_noise_std=0.005,
        wrench_noise_seed=4,
    )
    run(graph, recorder, sim, 800)
    readings = np.array([recorder.reading(stamp) for stamp in sorted(recorder.states)])
    std = np.array([0.2] * 3 + [0.005] * 3)
    assert np.all(np.abs(readings.mean(axis=0) - bias) < 4 * std / math.sqrt(len(readings)))
    np.testing.assert_allclose(readings.std(axis=0), std, rtol=0.1)


def test_sensor_filter_follows_its_first_order_step_response(graph) -> None:
    time_constant = 0.04
    recorder = Recorder(graph, "velocity_commands", lambda q, qd, k: np.zeros(6), active=False)
    sim = graph.add(RobotSimNode, mode="lockstep", wrench_filter_time_constant=time_constant)
    recorder.push_then_start(graph, sim, push([0, 0, 10.0], [0, 0, 0], "tool0"))
    run(graph, recorder, sim, 30)
    stamps = sorted(recorder.states)
    times = np.array(stamps) * 1e-9
    readings = np.array([recorder.reading(stamp)[2] for stamp in stamps])
    # a step of 10 N taken after the state at t = 0: T y' + y = 10 sampled exactly
    assert times[0] == 0.0 and readings[0] == 0.0
    np.testing.assert_allclose(readings, 10.0 * (1 - np.exp(-times / time_constant)), atol=1e-9)
