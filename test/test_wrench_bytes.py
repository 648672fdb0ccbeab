"""The wrist sensor's `wrench` on codec bytes: robot_sim publishes it as bytes, kinematic_controller
takes it raw; a user's own rclpy node sees the WrenchStamped the message path sent.

The references are rclpy's: its serialization of the message the old path built
(`wrench_stamped`: the sensor frame, the state's stamp, the sim's measured wrench), compared on
every byte rclpy reads (test_codecs.assert_wire_equal), and the topic types and type hashes a
plain rclpy endpoint of the type announces. The sensor has noise on, so every component is a
float of many bits.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from test_codecs import assert_wire_equal, canonical
from test_controller_bytes import KR5, TARGET, BytesRecorder, Q, joint_state_bytes

from control_core.control.force_step import FrameWrench
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.codecs import Stamp, WrenchStampedEncoder
from ros_adapters.messages import pose_stamped, time_ns
from ros_adapters.wrench import wrench_stamped

NOISY_SENSOR = {"wrench_force_noise_std": 0.7, "wrench_torque_noise_std": 0.03, "wrench_noise_seed": 5}
SENSOR_FRAME = "tool0"  # the KR5's end effector: the sensor's default frame


class Recorder:
    """The sim's measured wrench [f; mu] by stamp [ns], taken as each state is published."""

    def __init__(self, sim: RobotSimNode) -> None:
        self.wrenches: dict[int, np.ndarray] = {}
        publish_state = sim.publish_state

        def recorded() -> None:
            self.wrenches[sim.sim.time_ns] = sim.sim.measured_wrench.copy()
            publish_state()

        sim.publish_state = recorded


def test_the_sims_wrench_is_the_bytes_of_the_message_the_old_path_built(graph):
    sim = graph.add(RobotSimNode, mode="lockstep", **NOISY_SENSOR)
    assert sim.sensor_frame == SENSOR_FRAME
    sent = BytesRecorder()
    sim.wrench_publisher = sent
    recorder = Recorder(sim)
    for _ in range(3):
        sim.sim.step()
        sim.publish_state()
    assert len(sent.sent) == 3
    for data, (stamp, wrench) in zip(sent.sent, recorder.wrenches.items(), strict=True):
        assert np.all(wrench != 0.0), "the noisy sensor reads zero: the comparison would not show a swapped field"
        assert_wire_equal(data, serialize_message(wrench_stamped(wrench, SENSOR_FRAME, stamp)), WrenchStamped)


def test_a_users_node_receives_each_steps_wrench_before_its_joint_states(graph):
    """Stepped by a user's own velocity commands: every joint_states comes after the wrench of its
    stamp, which is the message the old path built from the sim's reading at that step."""
    sim = graph.add(RobotSimNode, mode="lockstep", **NOISY_SENSOR)
    recorder = Recorder(sim)
    user = graph.node("user")
    wrenches: dict[int, WrenchStamped] = {}
    missing: list[int] = []  # joint_states stamps that came before their wrench
    commands = user.create_publisher(Float64MultiArray, "velocity_commands", 10)

    def on_state(message: JointState) -> None:
        stamp = time_ns(message.header.stamp)
        if stamp not in wrenches:
            missing.append(stamp)
        commands.publish(Float64MultiArray(data=[0.01] * KR5.nq))

    user.create_subscription(WrenchStamped, "wrench", lambda m: wrenches.setdefault(time_ns(m.header.stamp), m), 10)
    user.create_subscription(JointState, "joint_states", on_state, 10)
    graph.spin_until(lambda: sim.sim.steps >= 10, 20, "10 lockstep steps driven by the user's commands")
    assert not missing, f"joint_states stamped {missing} came before their wrench"
    for stamp in range(sim.sim.steps):
        stamp_ns = round(stamp * sim.sim.dt * 1e9)
        if stamp_ns in recorder.wrenches:
            expected = wrench_stamped(recorder.wrenches[stamp_ns], SENSOR_FRAME, stamp_ns)
            assert isinstance(wrenches[stamp_ns], WrenchStamped)
            assert canonical(wrenches[stamp_ns]) == canonical(expected), f"the wrench at {stamp_ns} ns"
    assert len(set(recorder.wrenches) & set(wrenches)) >= 10


def test_a_users_node_sees_the_types_and_hashes_of_plain_rclpy_endpoints_on_wrench(graph):
    graph.add(RobotSimNode, mode="lockstep")
    graph.add(KinematicControllerNode, use_sim_time=True)
    plain = graph.node("plain")
    plain.create_publisher(WrenchStamped, "plain_wrench", 10)
    plain.create_subscription(WrenchStamped, "plain_wrench", lambda message: None, 10)

    def types(infos) -> set[tuple[str, str]]:
        return {(info.topic_type, str(info.topic_type_hash)) for info in infos}

    for info in (plain.get_publishers_info_by_topic, plain.get_subscriptions_info_by_topic):
        graph.spin_until(lambda i=info: i("wrench") and i("plain_wrench"), 10, "the endpoints on wrench")
        assert types(info("wrench")) == types(info("plain_wrench"))


# ---------------------------------------------------------------- the controller's intake


def sensor_bytes(vector, stamp_ns: int, frame: str = SENSOR_FRAME) -> bytes:
    return WrenchStampedEncoder(frame).encode(Stamp.from_ns(stamp_ns), np.asarray(vector, dtype=float))


GOOD = sensor_bytes([1.0, -2.0, 3.0, 0.1, -0.2, 0.3], 20_000_000)
MALFORMED = [
    GOOD[:4],  # the encapsulation header alone
    GOOD[:-1],  # the last torque cut short
    b"\x00\x00" + GOOD[2:],  # big-endian CDR
    GOOD[:12] + b"\xff\xff\xff\x7f" + GOOD[16:],  # a frame_id of 2^31 - 1 bytes
]
#: (bytes, the reason in the refusal): what decodes but no sensor can have measured.
REFUSED = [
    (sensor_bytes([0.0, float("nan"), 0.0, 0.0, 0.0, 0.0], 0), "non-finite"),
    (sensor_bytes([0.0, 0.0, 0.0, float("-inf"), 0.0, 0.0], 0), "non-finite"),
    (sensor_bytes([0.0, 0.0, 2e4, 0.0, 0.0, 0.0], 0), "beyond max_wrench"),
    (sensor_bytes([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0, ""), "no header.frame_id"),
    (sensor_bytes([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0, "moon"), "has no frame 'moon'"),
]


def assert_measured(node: KinematicControllerNode, data: bytes, stamp_ns: int) -> None:
    wrench = np.frombuffer(data, "<f8", 6, len(data) - 48)  # the six values are the last field
    assert node.measured_wrench is not None
    assert node.measured_wrench[0] == stamp_ns
    measured: FrameWrench = node.measured_wrench[1]
    assert measured.frame_id == KR5.frame_id(SENSOR_FRAME)
    np.testing.assert_array_equal(measured.wrench, wrench)


def test_with_force_control_on_sensor_bytes_are_read_checked_and_refused_as_they_come(graph):
    node = graph.add(KinematicControllerNode, use_sim_time=True, force_control="admittance")
    for data in MALFORMED:
        node.on_wrench(data)
    assert node.rejected["wrench"] == len(MALFORMED) and node.measured_wrench is None
    assert "geometry_msgs/WrenchStamped" in node.last_rejection and node.internal_errors.count == 0
    node.on_wrench(GOOD)
    assert_measured(node, GOOD, 20_000_000)
    for count, (data, reason) in enumerate(REFUSED, start=len(MALFORMED) + 1):
        node.on_wrench(data)
        assert node.rejected["wrench"] == count and reason in node.last_rejection, node.last_rejection
        assert_measured(node, GOOD, 20_000_000)  # a refused wrench changes nothing
    assert node.report()[2]["rejected_wrenches"] == len(MALFORMED) + len(REFUSED)
    node.on_wrench(wrench_stamped(np.arange(6.0), SENSOR_FRAME, 30_000_000))  # a message object: serialized
    assert node.measured_wrench[0] == 30_000_000
    np.testing.assert_array_equal(node.measured_wrench[1].wrench, np.arange(6.0))


def test_without_force_control_the_sensor_is_kept_unread_until_force_control_is_turned_on(graph):
    """force_control none: a wrench is kept as bytes, nothing checked or counted; turned on, the next
    cycle reads the newest (refused and counted if bad), and wrenches from then on are read as they come."""
    node = graph.add(KinematicControllerNode, use_sim_time=True)
    node.on_target_pose(pose_stamped(TARGET, 0, "base_link"))
    for data, _ in REFUSED:
        node.on_wrench(data)
    node.on_wrench(GOOD)
    node.on_joint_states(joint_state_bytes(Q, 0))
    assert node.cycles == 1 and node.measured_wrench is None and "wrench" not in node.rejected
    assert node.unread_wrench == GOOD

    assert all(result.successful for result in node.set_parameters([Parameter("force_control", value="admittance")]))
    node.on_joint_states(joint_state_bytes(Q, 10_000_000))
    assert node.cycles == 2 and "wrench" not in node.rejected
    assert_measured(node, GOOD, 20_000_000)
    assert node.force_sample is not None and not node.force_sample.stale

    newest = sensor_bytes([0.0, 0.0, -4.0, 0.0, 0.0, 0.0], 40_000_000)
    node.on_wrench(newest)  # read now: the cycle after has nothing older to read over it
    node.on_joint_states(joint_state_bytes(Q, 40_000_000))
    assert_measured(node, newest, 40_000_000)
    assert node.unread_wrench is None

    assert all(result.successful for result in node.set_parameters([Parameter("force_control", value="none")]))
    bad, reason = REFUSED[0]
    node.on_wrench(bad)
    assert "wrench" not in node.rejected
    assert all(result.successful for result in node.set_parameters([Parameter("force_control", value="hybrid")]))
    node.on_joint_states(joint_state_bytes(Q, 50_000_000))
    assert node.rejected["wrench"] == 1 and reason in node.last_rejection
    assert_measured(node, newest, 40_000_000)  # the refused bytes changed nothing
