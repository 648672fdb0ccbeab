"""robot_sim publishes /tf and /tf_static as robot_state_publisher does, from its own FK."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile
from std_msgs.msg import Float64MultiArray

from control_core.model.robot_model import Kinematics, RobotModel
from robot_sim.node import RobotSimNode

tf2_msgs = pytest.importorskip("tf2_msgs.msg", reason="tf2_msgs is built during set-up (interfaces/)")


def placement(transform) -> pin.SE3:
    t, r = transform.transform.translation, transform.transform.rotation
    return pin.SE3(pin.Quaternion(r.w, r.x, r.y, r.z).toRotationMatrix(), np.array([t.x, t.y, t.z]))


def test_tf_chains_to_pinocchios_forward_kinematics(graph):
    robot = RobotModel.shipped("kuka_kr5")
    sim = graph.add(RobotSimNode, mode="lockstep", lockstep_tf_rate=1e6)  # /tf with every state
    probe = graph.node("probe")
    moving, static = [], []
    probe.create_subscription(tf2_msgs.TFMessage, "/tf", moving.append, 100)
    probe.create_subscription(
        tf2_msgs.TFMessage,
        "/tf_static",
        static.append,
        QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL),
    )
    commands = probe.create_publisher(Float64MultiArray, "velocity_commands", 10)
    graph.spin_until(lambda: commands.get_subscription_count() > 0 and static, 10, "the sim and /tf_static")
    commands.publish(Float64MultiArray(data=[0.3, -0.2, 0.1, 0.5, -0.4, 0.6]))
    graph.spin_until(lambda: sim.sim.steps == 1 and moving and moving[-1].transforms[0].header.stamp.nanosec, 10, "/tf")
    transforms = {t.child_frame_id: t for t in moving[-1].transforms + static[-1].transforms}
    assert [transforms[f"link_{i}"].header.frame_id for i in range(1, 7)] == ["base_link"] + [
        f"link_{i}" for i in range(1, 6)
    ]
    assert transforms["tool0"].header.frame_id == "link_6"
    kinematics = Kinematics(robot)
    kinematics.update(sim.sim.q)
    chained = pin.SE3.Identity()
    for child in [*(f"link_{i}" for i in range(1, 7)), "tool0"]:
        chained = chained * placement(transforms[child])
        expected = kinematics.placement(robot.frame_id(child))
        np.testing.assert_allclose(chained.homogeneous, expected.homogeneous, atol=1e-12)


def test_a_recorded_bag_carries_tf_and_tf_static_decodable_with_rosbags(graph, tmp_path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from graph_tools.recording.bag_record import BagRecorder

    recorder = graph.add(BagRecorder, output=str(tmp_path / "bag"))
    sim = graph.add(RobotSimNode, mode="realtime")
    graph.spin_until(lambda: recorder.recorded("/tf") >= 5 and recorder.recorded("/tf_static") >= 1, 20, "/tf recorded")
    recorder.close()
    with AnyReader([tmp_path / "bag"], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        connections = [c for c in reader.connections if c.topic in ("/tf", "/tf_static")]
        assert {c.msgtype for c in connections} == {"tf2_msgs/msg/TFMessage"}
        last = None
        for connection, _, raw in reader.messages(connections=connections):
            last = reader.deserialize(raw, connection.msgtype)
        assert last is not None and len(last.transforms) >= 1
    assert sim.tf is not None


def test_every_tf_message_is_the_forward_kinematics_of_the_joint_states_with_its_stamp(graph):
    """/tf and joint_states are built once and refilled per publish: each message received
    carries its own step's stamp and state, not a later one's."""
    from sensor_msgs.msg import JointState

    robot = RobotModel.shipped("kuka_kr5")
    sim = graph.add(RobotSimNode, mode="lockstep", lockstep_tf_rate=1e6)
    probe = graph.node("probe")
    moving, states = [], []
    probe.create_subscription(tf2_msgs.TFMessage, "/tf", moving.append, 100)
    probe.create_subscription(JointState, "joint_states", states.append, 100)
    commands = probe.create_publisher(Float64MultiArray, "velocity_commands", 10)
    graph.spin_until(lambda: commands.get_subscription_count() > 0 and states, 10, "the sim")
    for step in range(1, 6):
        commands.publish(Float64MultiArray(data=[0.3 * step, -0.2, 0.1, 0.5, -0.4, 0.6]))
        graph.spin_until(lambda s=step: sim.sim.steps == s, 10, f"step {step}")

    def stamp(header) -> tuple[int, int]:
        return header.stamp.sec, header.stamp.nanosec

    graph.spin_until(lambda: {stamp(m.header) for m in states} >= {(0, k * 10_000_000) for k in range(6)}, 10, "states")
    graph.spin_until(lambda: len({stamp(m.transforms[0].header) for m in moving}) >= 6, 10, "/tf of every state")
    positions = {stamp(m.header): np.array(m.position) for m in states}
    kinematics = Kinematics(robot)
    for message in moving:
        stamps = {stamp(t.header) for t in message.transforms}
        assert len(stamps) == 1, stamps
        kinematics.update(positions[stamps.pop()])
        transforms = {t.child_frame_id: t for t in message.transforms}
        chained = pin.SE3.Identity()
        for child in (f"link_{i}" for i in range(1, 7)):
            chained = chained * placement(transforms[child])
            expected = kinematics.placement(robot.frame_id(child))
            np.testing.assert_allclose(chained.homogeneous, expected.homogeneous, atol=1e-12)
