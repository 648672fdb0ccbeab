"""Task publishers with points_per_message N: the samples of N /clock ticks in one message,
each the one a one-point message for its tick carries, at the same integer-ns time."""

from __future__ import annotations

import numpy as np
import pytest
from graph import parameters
from rclpy.exceptions import ParameterException
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

from control_core.model.robot_model import RobotModel
from graph_tools.examples import EXAMPLES
from ros_adapters.messages import joint_reference_samples, reference_samples, time_msg
from task_publishers.circle import CirclePublisherNode
from task_publishers.joint_trajectory import JointTrajectoryPublisherNode

CIRCLE = EXAMPLES["example2_linear"].publisher_parameters
KR5_JOINTS = RobotModel.shipped("kuka_kr5").joint_names
JOINT_TRAJECTORY = {
    "times": [0.0, 1.5],
    "positions": [1.57, -1.57, 0.0, 0.0, 0.0, 0.0, 0.8, -1.4, 0.2, -0.3, 0.6, -0.2],
}


def ticks(start_ns: int, period_ns: int, count: int, repeat_every: int = 0) -> list[int]:
    """The lockstep sim's /clock stamps start + k period; every `repeat_every`-th one sent twice (a resend)."""
    stamps = []
    for k in range(count):
        stamps.append(start_ns + k * period_ns)
        if repeat_every and k % repeat_every == repeat_every - 1:
            stamps.append(stamps[-1])
    return stamps


def published(graph, node_class, stamps, **values):
    """Feed the /clock stamps to a publisher on sim time; the messages it sent, read from its bytes by rclpy."""
    node = node_class(context=graph.context, parameter_overrides=parameters(use_sim_time=True, **values))
    graph.nodes.append(node)
    sent = []
    node.publisher.publish = sent.append
    for stamp in stamps:
        node.on_clock(Clock(clock=time_msg(stamp)))
    return [deserialize_message(data, node.message_type) for data in sent]


def pose_samples(messages: list[MultiDOFJointTrajectory]) -> dict[int, np.ndarray]:
    """Every sample by its time [ns] as the controller keys it, as one vector of its numbers."""
    samples = {}
    for message in messages:
        for time, sample in reference_samples(message):
            samples[time] = np.concatenate(
                [
                    sample.position,
                    sample.rotation.ravel(),
                    sample.linear_velocity,
                    sample.angular_velocity,
                    sample.linear_acceleration,
                    sample.angular_acceleration,
                ]
            )
    return samples


def joint_samples(messages: list[JointTrajectory]) -> dict[int, np.ndarray]:
    samples = {}
    for message in messages:
        for time, sample in joint_reference_samples(message, KR5_JOINTS):
            samples[time] = np.concatenate([sample.positions, sample.velocities, sample.accelerations])
    return samples


@pytest.mark.parametrize(
    ("stamps", "points"),
    [
        (ticks(0, 10_000_000, 1201), 10),  # Example 2's 12 s at dt = 0.01 s
        (ticks(7_000_000_001, 333_333_333, 200, repeat_every=7), 7),  # dt = 1/3 s, a late start, resends
        (ticks(123_456_789, 1_000_001, 300), 20),
    ],
)
def test_each_sample_of_a_message_is_the_one_point_message_of_its_tick_to_the_bit(graph, stamps, points):
    single_messages = published(graph, CirclePublisherNode, stamps, **CIRCLE)
    batched_messages = published(graph, CirclePublisherNode, stamps, points_per_message=points, **CIRCLE)
    single, batched = pose_samples(single_messages), pose_samples(batched_messages)
    assert sorted(single) == sorted(set(stamps))
    assert set(single) <= set(batched)  # the keys, in integer ns, are the ticks' own stamps
    for time, numbers in single.items():
        assert np.array_equal(batched[time], numbers), time
    assert len(batched_messages[0].points) == 1  # the first tick: no period known yet
    assert all(len(message.points) == points for message in batched_messages[1:])
    assert batched_messages[1].header.stamp == time_msg(stamps[1])
    distinct, resends = len(set(stamps)), len(stamps) - len(set(stamps))
    assert len(batched_messages) <= 1 + -(-(distinct - 1) // points) + resends


def test_a_joint_trajectory_carries_several_ticks_the_same_way(graph):
    stamps = ticks(0, 10_000_000, 301)
    single = joint_samples(published(graph, JointTrajectoryPublisherNode, stamps, **JOINT_TRAJECTORY))
    batched_messages = published(graph, JointTrajectoryPublisherNode, stamps, points_per_message=10, **JOINT_TRAJECTORY)
    batched = joint_samples(batched_messages)
    assert set(single) == set(stamps) and set(single) <= set(batched)
    for time, numbers in single.items():
        assert np.array_equal(batched[time], numbers), time
    assert len(batched_messages) == 1 + 30  # tick 0 alone, then ticks 1, 11, ..., 291


def test_a_tick_off_the_messages_grid_or_a_resent_one_gets_its_own_message(graph):
    stamps = [0, 10_000_000, 20_000_000, 25_000_000, 25_000_000, 35_000_000, 0]
    messages = published(graph, CirclePublisherNode, stamps, points_per_message=4, **CIRCLE)
    starts = [int(message.header.stamp.nanosec) for message in messages]
    # 0: one point (no period yet); 10 ms: 10..40 ms; 20 ms covered; 25 ms off the grid;
    # 25 ms again: a resend; 35 ms: covered by 25's message (period 5 ms); 0: time went back.
    assert starts == [0, 10_000_000, 25_000_000, 25_000_000, 0]
    assert [len(message.points) for message in messages] == [1, 4, 4, 4, 4]


def test_a_live_change_starts_a_new_message_at_the_next_tick(graph):
    node = graph.add(CirclePublisherNode, use_sim_time=True, points_per_message=10, **CIRCLE)
    sent = []
    node.publisher.publish = lambda data: sent.append(deserialize_message(data, MultiDOFJointTrajectory))
    for stamp in ticks(0, 10_000_000, 5):
        node.on_clock(Clock(clock=time_msg(stamp)))
    assert len(sent) == 2
    assert node.set_parameters([Parameter("radius", value=0.3)])[0].successful
    node.on_clock(Clock(clock=time_msg(50_000_000)))
    assert len(sent) == 3 and sent[-1].header.stamp == time_msg(50_000_000) and len(sent[-1].points) == 10
    assert sent[-1].points[0].transforms[0].translation != sent[1].points[4].transforms[0].translation


@pytest.mark.parametrize("value", [0, -1, -10])
def test_points_per_message_below_one_is_refused(graph, value):
    with pytest.raises(ParameterException, match="points_per_message"):
        CirclePublisherNode(context=graph.context, parameter_overrides=parameters(points_per_message=value))


def test_points_per_message_is_described_with_its_integer_range(graph):
    node = graph.add(CirclePublisherNode)
    descriptor = node.describe_parameter("points_per_message")
    assert node.get_parameter("points_per_message").value == 1
    assert descriptor.read_only and descriptor.integer_range[0].from_value == 1
