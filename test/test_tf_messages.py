"""tf2_msgs/msg/TFMessage as set-up builds it (interfaces/tf2_msgs): ROS 2 Jazzy's type, CDR that rosbags reads.

The PyPI wheels have no tf2_msgs; `make venv` builds the package's own definition
(`geometry_msgs/TransformStamped[] transforms`) with the rosidl generators into the venv.
In a ROS 2 workspace the system's tf2_msgs is imported instead; these tests hold for both.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from geometry_msgs.msg import TransformStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore

tf2_msgs_msg = pytest.importorskip("tf2_msgs.msg", reason="tf2_msgs is not built: run interfaces/build_interfaces.sh")
TFMessage = tf2_msgs_msg.TFMessage

TYPE_NAME = "tf2_msgs/msg/TFMessage"
# ROS 2 Jazzy's tf2_msgs/msg/TFMessage, as rosbags' Jazzy typestore and `ros2 topic info -v` give it.
JAZZY_TYPE_HASH = "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"
REPOSITORY = Path(__file__).resolve().parents[1]
# <prefix>/lib/pythonX.Y/site-packages/tf2_msgs/msg/__init__.py: the prefix tf2_msgs was installed into.
PREFIX = Path(tf2_msgs_msg.__file__).resolve().parents[5]
SHARE = PREFIX / "share" / "tf2_msgs"


def transform(parent: str, child: str, sec: int, nanosec: int, xyz, xyzw) -> TransformStamped:
    message = TransformStamped()
    message.header.stamp.sec, message.header.stamp.nanosec = sec, nanosec
    message.header.frame_id, message.child_frame_id = parent, child
    t, r = message.transform.translation, message.transform.rotation
    t.x, t.y, t.z = xyz
    r.x, r.y, r.z, r.w = xyzw
    return message


def sample() -> TFMessage:
    return TFMessage(
        transforms=[
            transform("base_link", "link_1", 12, 345_000_000, (0.0, 0.0, 0.335), (0.0, 0.0, 0.2474, 0.9689)),
            transform("link_1", "link_2", 12, 345_000_000, (0.075, 0.0, 0.0), (0.7071, 0.0, 0.0, 0.7071)),
            transform("link_2", "link_3", 12, 345_000_000, (1e-9, -2.5, 1e300), (0.5, -0.5, 0.5, -0.5)),
        ]
    )


def test_tf_message_imports_with_the_ros_definition():
    definition = (SHARE / "msg" / "TFMessage.msg").read_text()
    assert [line for line in definition.splitlines() if line and not line.startswith("#")] == [
        "geometry_msgs/TransformStamped[] transforms"
    ]
    assert TFMessage.get_fields_and_field_types() == {"transforms": "sequence<geometry_msgs/TransformStamped>"}


def test_the_venv_build_is_the_package_definition_and_installs_into_the_venv():
    if Path(sys.prefix).resolve() != PREFIX:
        pytest.skip(f"tf2_msgs comes from outside this environment ({tf2_msgs_msg.__file__}): a ROS 2 workspace's")
    installed = (SHARE / "msg" / "TFMessage.msg").read_text()
    assert installed == (REPOSITORY / "interfaces" / "tf2_msgs" / "msg" / "TFMessage.msg").read_text()


def test_type_hash_is_jazzys():
    description = json.loads((SHARE / "msg" / "TFMessage.json").read_text())
    hashes = {entry["type_name"]: entry["hash_string"] for entry in description["type_hashes"]}
    assert hashes[TYPE_NAME] == JAZZY_TYPE_HASH
    assert get_typestore(Stores.ROS2_JAZZY).hash_rihs01(TYPE_NAME) == JAZZY_TYPE_HASH


def test_a_tf_publisher_advertises_jazzys_type_hash(graph):
    publisher_node = graph.node("tf_hash_publisher")
    publisher_node.create_publisher(TFMessage, "/tf", 10)
    observer = graph.node("tf_hash_observer")
    graph.spin_until(lambda: observer.get_publishers_info_by_topic("/tf"), 10.0, "the /tf publisher to be discovered")
    (info,) = observer.get_publishers_info_by_topic("/tf")
    assert info.topic_type == TYPE_NAME
    assert str(info.topic_type_hash) == JAZZY_TYPE_HASH


def test_rclpy_cdr_of_a_tf_message_decodes_with_rosbags_jazzy_typestore_and_back():
    typestore = get_typestore(Stores.ROS2_JAZZY)
    message = sample()
    data = serialize_message(message)
    decoded = typestore.deserialize_cdr(data, TYPE_NAME)
    assert len(decoded.transforms) == len(message.transforms)
    for ours, theirs in zip(message.transforms, decoded.transforms, strict=True):
        assert (theirs.header.stamp.sec, theirs.header.stamp.nanosec) == (
            ours.header.stamp.sec,
            ours.header.stamp.nanosec,
        )
        assert (theirs.header.frame_id, theirs.child_frame_id) == (ours.header.frame_id, ours.child_frame_id)
        t, r = ours.transform.translation, ours.transform.rotation
        assert (theirs.transform.translation.x, theirs.transform.translation.y, theirs.transform.translation.z) == (
            t.x,
            t.y,
            t.z,
        )
        rt = theirs.transform.rotation
        assert (rt.x, rt.y, rt.z, rt.w) == (r.x, r.y, r.z, r.w)
    # And back: rclpy reads rosbags' CDR to the same message (the bytes may differ in padding only).
    assert deserialize_message(bytes(typestore.serialize_cdr(decoded, TYPE_NAME)), TFMessage) == message
