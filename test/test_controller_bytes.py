"""kinematic_controller and the task publishers on codec bytes: what a user's own rclpy node sees
is what the message path sent, and bytes that do not decode are refused input.

The references are rclpy's: its serialization of the message the old path built
(`float_array`, `reference_points_message`, `joint_reference_points_message`), compared on every
byte rclpy reads (test_codecs.assert_wire_equal), and the topic types and type hashes a plain
rclpy publisher of the same type announces.
"""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from test_codecs import assert_wire_equal
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

from control_core.model.robot_model import RobotModel
from control_core.references.pose_reference import PoseReference
from graph_tools.examples import EXAMPLES
from kinematic_controller.node import KinematicControllerNode
from ros_adapters.messages import (
    float_array,
    joint_reference_points_message,
    pose_stamped,
    reference_message,
    reference_points_message,
    time_msg,
)
from task_publishers.circle import CirclePublisherNode
from task_publishers.joint_trajectory import JointTrajectoryPublisherNode

KR5 = RobotModel.shipped("kuka_kr5")
Q = np.array(KR5.initial_positions, dtype=float) + 0.05
TARGET = PoseReference(np.array([0.3, 0.5, 0.6]))
JOINT_TRAJECTORY = {"times": [0.0, 1.0], "positions": [*KR5.initial_positions, *Q.tolist()]}


def joint_state_bytes(q: np.ndarray, stamp_ns: int) -> bytes:
    message = JointState(name=KR5.joint_names, position=q.tolist(), velocity=[0.0] * KR5.nq)
    message.header.stamp = time_msg(stamp_ns)
    return serialize_message(message)


class BytesRecorder:
    """Stands in for an rclpy publisher: keeps the bytes published."""

    def __init__(self) -> None:
        self.sent: list[bytes] = []

    def publish(self, data: bytes) -> None:
        assert isinstance(data, bytes), f"published a {type(data).__name__}, not bytes"
        self.sent.append(data)


def test_commands_and_task_error_are_the_bytes_of_the_messages_the_old_path_built(graph):
    node = graph.add(KinematicControllerNode, use_sim_time=True)
    node.on_target_pose(pose_stamped(TARGET, 0, "base_link"))
    commands, errors = BytesRecorder(), BytesRecorder()
    node.command_publisher.publisher, node.error_publisher.publisher = commands, errors
    for k in range(3):
        node.on_joint_states(joint_state_bytes(Q + 0.01 * k, k * 10_000_000))
    assert len(commands.sent) == len(errors.sent) == 3
    labels = ",".join(node.law.task.component_names)
    for command, error in zip(commands.sent, errors.sent, strict=True):
        values = np.frombuffer(command, "<f8", KR5.nq, len(command) - 8 * KR5.nq)  # data is the last field
        assert_wire_equal(command, serialize_message(float_array(values)), Float64MultiArray)
        width = len(node.law.task.component_names)
        task_value = np.frombuffer(error, "<f8", width, len(error) - 8 * width)
        assert_wire_equal(error, serialize_message(float_array(task_value, labels)), Float64MultiArray)
    np.testing.assert_array_equal(task_value, node.last_task_value)


def _types_and_hashes(infos) -> set[tuple[str, str]]:
    return {(info.topic_type, str(info.topic_type_hash)) for info in infos}


def test_a_users_node_sees_the_types_and_hashes_of_plain_rclpy_endpoints(graph):
    """Our raw subscriptions and byte publishers announce what a plain rclpy endpoint of the type does."""
    graph.add(KinematicControllerNode, use_sim_time=True)
    graph.add(CirclePublisherNode, use_sim_time=True)
    graph.add(JointTrajectoryPublisherNode, use_sim_time=True, **JOINT_TRAJECTORY)
    plain = graph.node("plain")
    ours = [
        ("velocity_commands", Float64MultiArray, plain.get_publishers_info_by_topic),
        ("task_error", Float64MultiArray, plain.get_publishers_info_by_topic),
        ("reference", MultiDOFJointTrajectory, plain.get_publishers_info_by_topic),
        ("joint_reference", JointTrajectory, plain.get_publishers_info_by_topic),
        ("joint_states", JointState, plain.get_subscriptions_info_by_topic),
        ("reference", MultiDOFJointTrajectory, plain.get_subscriptions_info_by_topic),
        ("joint_reference", JointTrajectory, plain.get_subscriptions_info_by_topic),
    ]
    for index, (topic, message_type, info) in enumerate(ours):
        name = f"plain_{index}"
        if info == plain.get_publishers_info_by_topic:
            plain.create_publisher(message_type, name, 10)
        else:
            plain.create_subscription(message_type, name, lambda message: None, 10)
        graph.spin_until(lambda t=topic, n=name, i=info: i(t) and i(n), 10, f"the endpoints on {topic} and {name}")
        assert _types_and_hashes(info(topic)) == _types_and_hashes(info(name)), topic


def test_a_users_node_receives_the_controllers_messages(graph):
    node = graph.add(KinematicControllerNode)
    node.on_target_pose(pose_stamped(TARGET, 0, "base_link"))
    probe = graph.node("user")
    received: list[Float64MultiArray] = []
    probe.create_subscription(Float64MultiArray, "velocity_commands", received.append, 10)
    states = probe.create_publisher(JointState, "joint_states", 10)
    graph.spin_until(
        lambda: states.get_subscription_count() and node.command_publisher.get_subscription_count(), 10, "matched"
    )
    message = JointState(name=KR5.joint_names, position=Q.tolist())
    states.publish(message)
    graph.spin_until(lambda: received, 10, "a command on velocity_commands")
    assert isinstance(received[0], Float64MultiArray) and not received[0].layout.dim
    assert len(received[0].data) == KR5.nq and np.all(np.isfinite(received[0].data))


@pytest.mark.parametrize(
    ("callback", "good", "count_at", "type_name"),
    [
        # the name count after the stamp and an empty frame_id (length, NUL, padding)
        ("on_joint_states", joint_state_bytes(Q, 0), 20, "sensor_msgs/JointState"),
        # the joint_names count after the stamp and frame_id "base_link"
        (
            "on_reference",
            serialize_message(reference_message(TARGET, 0, "base_link", "")),
            28,
            "trajectory_msgs/MultiDOFJointTrajectory",
        ),
    ],
)
def test_bytes_that_do_not_decode_are_refused_counted_and_change_nothing(graph, callback, good, count_at, type_name):
    node = graph.add(KinematicControllerNode, use_sim_time=True)
    malformed = [
        good[:4],  # the encapsulation header alone
        good[: len(good) // 2],  # cut in the middle
        b"\x00\x00" + good[2:],  # big-endian CDR
        good[:count_at] + b"\xff\xff\xff\x7f" + good[count_at + 4 :],  # 2^31 - 1 names
    ]
    for data in malformed:
        getattr(node, callback)(data)
    topic = "joint_states" if callback == "on_joint_states" else "reference"
    assert node.rejected[topic] == len(malformed) and node.internal_errors.count == 0
    assert node.pending_state is None and node.source is None and not len(node.references)
    assert type_name in node.last_rejection
    getattr(node, callback)(good)  # the good bytes after them are taken
    assert node.rejected[topic] == len(malformed)


def test_a_clock_that_does_not_decode_is_refused_and_the_next_tick_published(graph):
    node = graph.add(CirclePublisherNode, use_sim_time=True, **EXAMPLES["example2_linear"].publisher_parameters)
    sent = BytesRecorder()
    node.publisher = sent
    node.on_clock(b"\x00\x01\x00\x00\x01")
    assert node.rejected["/clock"] == 1 and not sent.sent
    values = {pair.key: pair.value for pair in node.diagnostics.status().values}
    assert values["rejected_clock_ticks"] == "1" and "rosgraph_msgs/Clock" in values["last_rejection"]
    node.on_clock(serialize_message(Clock(clock=time_msg(10_000_000))))
    assert len(sent.sent) == 1


def test_the_publishers_bytes_are_the_bytes_of_the_messages_the_old_path_built(graph):
    circle = EXAMPLES["example2_linear"].publisher_parameters
    node = graph.add(CirclePublisherNode, use_sim_time=True, end_effector_frame="tool0", **circle)
    samples = [(k * 10_000_000, node.trajectory.sample(0.01 * k)) for k in range(3)]
    for frame in ("tool0", ""):  # a live change of the frame: the header encoded again
        node.parameter_values["end_effector_frame"] = frame
        reference = reference_points_message(samples, 1_230_000_000, "base_link", frame)
        assert_wire_equal(node.encode(samples, 1_230_000_000), serialize_message(reference), MultiDOFJointTrajectory)

    joint = graph.add(JointTrajectoryPublisherNode, use_sim_time=True, **JOINT_TRAJECTORY)
    samples = [(k * 10_000_000, joint.trajectory.sample(0.3 + 0.01 * k)) for k in range(4)]
    reference = joint_reference_points_message(samples, 7_000_000_001, KR5.joint_names)
    assert_wire_equal(joint.encode(samples, 7_000_000_001), serialize_message(reference), JointTrajectory)


def test_a_publisher_on_sim_time_takes_each_clock_tick_once_and_its_clock_follows_them(graph):
    """rclpy's TimeSource subscription is gone: the publisher's own raw one sets the node's time."""
    node = graph.add(CirclePublisherNode, use_sim_time=True, **EXAMPLES["example2_linear"].publisher_parameters)
    clock_subscriptions = [s for s in node.subscriptions if s.topic_name == "/clock"]
    assert len(clock_subscriptions) == 1 and clock_subscriptions[0].raw
    sent = BytesRecorder()
    node.publisher = sent
    sim = graph.node("clock_source")
    clock = sim.create_publisher(Clock, "/clock", 10)
    graph.spin_until(lambda: clock.get_subscription_count() == 1, 10.0, "the publisher's one /clock subscription")
    for stamp_ns in (1_230_000_000, 2**31 * 1_000_000_000 - 1):  # the last: the largest stamp a Clock carries
        clock.publish(Clock(clock=time_msg(stamp_ns)))
        graph.spin_until(lambda s=stamp_ns: node.last_tick_ns == s, 10.0, f"the tick at {stamp_ns} ns")
        assert node.get_clock().now().nanoseconds == stamp_ns
    node.on_clock(b"\x00\x01\x00\x00\x01")  # refused: the time stays where the last tick set it
    assert node.get_clock().now().nanoseconds == stamp_ns and node.rejected["/clock"] == 1
    assert len(sent.sent) == 2
