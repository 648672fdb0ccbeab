"""A bag of bag_record holds what `ros2 bag info`, `ros2 bag play` and Foxglove read: checked with the mcap package.

MCAP with the ros2 profile, one ros2msg schema per type whose data is the whole message
definition in ROS 2's concatenated form (the type's text, then per dependency a line of 80
'=' and "MSG: pkg/Type"), cdr channels carrying offered_qos_profiles as YAML, and a
metadata.yaml (rosbag2_bagfile_information) whose counts and times are the file's.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from graph_tools.recording.bag_record import BagRecorder

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
SEPARATOR = "\n" + "=" * 80 + "\n"
KR5_JOINTS = [f"joint_{i}" for i in range(1, 7)]
#: topic: (message class, type name, QoS offered, messages sent)
TOPICS = {
    "/joint_states": (JointState, "sensor_msgs/msg/JointState", QoSProfile(depth=100), 40),
    "/reference": (MultiDOFJointTrajectory, "trajectory_msgs/msg/MultiDOFJointTrajectory", QoSProfile(depth=100), 25),
    "/robot_description": (
        String,
        "std_msgs/msg/String",
        QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL),
        1,
    ),
}
JOINT_STATE_DEPENDENCIES = {"std_msgs/Header", "builtin_interfaces/Time"}
REFERENCE_DEPENDENCIES = {
    "std_msgs/Header",
    "builtin_interfaces/Time",
    "builtin_interfaces/Duration",
    "trajectory_msgs/MultiDOFJointTrajectoryPoint",
    "geometry_msgs/Transform",
    "geometry_msgs/Twist",
    "geometry_msgs/Vector3",
    "geometry_msgs/Quaternion",
}


def sample(cls: type, index: int):
    if cls is JointState:
        return JointState(name=KR5_JOINTS, position=[0.1 * index] * 6, velocity=[0.0] * 6, effort=[1.0] * 6)
    if cls is MultiDOFJointTrajectory:
        return MultiDOFJointTrajectory(joint_names=["tool0"], points=[MultiDOFJointTrajectoryPoint()])
    return String(data="<robot name='kr5'/>")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A bag of bag_record with TOPICS, closed; and each topic's advertised type hash."""
    from graph import Graph

    bag = tmp_path_factory.mktemp("format") / "bag"
    with Graph() as graph:
        node = graph.node("format_publisher")
        publishers = {topic: node.create_publisher(cls, topic, qos) for topic, (cls, _, qos, _) in TOPICS.items()}
        recorder = graph.add(BagRecorder, output=str(bag), topics=list(TOPICS))
        graph.spin_until(lambda: all(recorder.matched(t) for t in TOPICS), 10, f"the recorder to match {list(TOPICS)}")
        hashes = {topic: str(node.get_publishers_info_by_topic(topic)[0].topic_type_hash) for topic in TOPICS}
        for index in range(max(count for *_, count in TOPICS.values())):
            for topic, (cls, _, _, count) in TOPICS.items():
                if index < count and topic != "/robot_description":
                    publishers[topic].publish(sample(cls, index))
            graph.spin_for(0.005)
        publishers["/robot_description"].publish(sample(String, 0))
        graph.spin_until(
            lambda: all(recorder.recorded(t) == count for t, (*_, count) in TOPICS.items()),
            10,
            "every message in the bag",
        )
        recorder.close()
    return bag, hashes


def read_mcap(bag: Path):
    (path,) = bag.glob("*.mcap")
    with path.open("rb") as stream:
        reader = make_reader(stream)
        header, summary = reader.get_header(), reader.get_summary()
        messages = list(reader.iter_messages())
    return path, header, summary, messages


def sections(definition: str) -> dict[str, str]:
    """A concatenated definition's parts: '' (the type itself) and each 'pkg/Type' it names."""
    first, *rest = definition.split(SEPARATOR)
    parts = {"": first}
    for section in rest:
        head, _, text = section.partition("\n")
        assert head.startswith("MSG: "), f"a dependency section starts with 'MSG: pkg/Type', got {head!r}"
        parts[head.removeprefix("MSG: ")] = text
    return parts


def test_the_mcap_file_has_the_ros2_profile_and_cdr_channels(recorded):
    bag, _ = recorded
    _, header, summary, _ = read_mcap(bag)
    assert header.profile == "ros2"
    assert {c.topic for c in summary.channels.values()} == set(TOPICS)
    for channel in summary.channels.values():
        assert channel.message_encoding == "cdr", channel.topic
        schema = summary.schemas[channel.schema_id]
        assert schema.encoding == "ros2msg", channel.topic
        assert schema.name == TOPICS[channel.topic][1]


def test_each_schema_is_the_full_definition_rosbags_generates(recorded):
    bag, _ = recorded
    _, _, summary, _ = read_mcap(bag)
    schemas = {s.name: s.data.decode() for s in summary.schemas.values()}
    for name, definition in schemas.items():
        assert definition == TYPESTORE.generate_msgdef(name, ros_version=2)[0], name
        parts = sections(definition)
        for dependency, text in parts.items():
            if dependency:  # the section is the dependency's own definition (its first part)
                package, type_name = dependency.split("/")
                own = TYPESTORE.generate_msgdef(f"{package}/msg/{type_name}", ros_version=2)[0]
                assert text.rstrip("\n") == sections(own)[""].rstrip("\n"), dependency
    assert set(sections(schemas["sensor_msgs/msg/JointState"])) - {""} == JOINT_STATE_DEPENDENCIES
    assert set(sections(schemas["trajectory_msgs/msg/MultiDOFJointTrajectory"])) - {""} == REFERENCE_DEPENDENCIES
    assert set(sections(schemas["std_msgs/msg/String"])) == {""}
    joint_state = sections(schemas["sensor_msgs/msg/JointState"])
    assert joint_state[""].splitlines() == [
        "std_msgs/Header header",
        "string[] name",
        "float64[] position",
        "float64[] velocity",
        "float64[] effort",
    ]
    assert joint_state["builtin_interfaces/Time"].split() == ["int32", "sec", "uint32", "nanosec"]


def test_channels_carry_the_offered_qos_as_yaml(recorded):
    bag, _ = recorded
    _, _, summary, _ = read_mcap(bag)
    for channel in summary.channels.values():
        offered = yaml.safe_load(channel.metadata["offered_qos_profiles"])
        assert isinstance(offered, list) and len(offered) == 1, channel.metadata
        qos = TOPICS[channel.topic][2]
        assert offered[0]["reliability"] == ReliabilityPolicy(qos.reliability).name.lower()
        assert offered[0]["durability"] == DurabilityPolicy(qos.durability).name.lower()
        policies = {"history", "depth", "deadline", "lifespan", "liveliness", "liveliness_lease_duration"}
        assert policies <= set(offered[0]), offered[0]


def test_metadata_yaml_is_rosbag2s_and_agrees_with_the_file(recorded):
    bag, hashes = recorded
    path, _, summary, messages = read_mcap(bag)
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9
    assert info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == [path.name]
    total = sum(count for *_, count in TOPICS.values())
    assert info["message_count"] == len(messages) == summary.statistics.message_count == total
    assert [f["message_count"] for f in info["files"]] == [total]
    counts = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert set(counts) == set(TOPICS)
    channels = {c.topic: c for c in summary.channels.values()}
    by_channel = {summary.channels[i].topic: n for i, n in summary.statistics.channel_message_counts.items()}
    for topic, (_, type_name, _, sent) in TOPICS.items():
        entry = counts[topic]
        assert entry["message_count"] == by_channel[topic] == sent, topic
        metadata = entry["topic_metadata"]
        assert metadata["type"] == type_name
        assert metadata["serialization_format"] == "cdr"
        assert metadata["type_description_hash"] == hashes[topic] == TYPESTORE.hash_rihs01(type_name)
        channel_qos = yaml.safe_load(channels[topic].metadata["offered_qos_profiles"])
        assert channel_qos == metadata["offered_qos_profiles"], topic
    start = summary.statistics.message_start_time
    assert info["starting_time"]["nanoseconds_since_epoch"] == start
    assert info["duration"]["nanoseconds"] == summary.statistics.message_end_time - start
