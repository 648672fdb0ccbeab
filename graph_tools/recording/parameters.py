"""bag_record's and bag_play's parameters and topics: the specs the nodes declare and --help prints."""

from __future__ import annotations

from rclpy.parameter import Parameter

from ros_adapters.node_support import ParameterSpec
from ros_adapters.schema import NodeSchema, Topic

DEFAULT_TOPICS = [
    "joint_states",
    "velocity_commands",
    "position_commands",
    "effort_commands",
    "pose_command",
    "task_error",
    "manipulability",
    "reference",
    "joint_reference",
    "target_pose",
    "wrench",
    "wrench_reference",
    "external_wrench",
    "robot_description",
    "/tf",
    "/tf_static",
    "/clock",
    "/diagnostics",
]

BAG_RECORD_PARAMETERS = (
    ParameterSpec(
        "output", "", "Directory of the new bag; must not exist. Empty: rosbag2_<date>-<time>.", read_only=True
    ),
    ParameterSpec("storage", "mcap", "Storage plugin of the bag.", choices=("mcap", "sqlite3"), read_only=True),
    ParameterSpec("topics", DEFAULT_TOPICS, "Topics to record (relative names are resolved).", read_only=True),
    ParameterSpec(
        "discovery_period",
        0.2,
        "Wall seconds between looks at the graph for new topics.",
        minimum=0.01,
        maximum=60.0,
        read_only=True,
    ),
    ParameterSpec(
        "flush_period",
        1.0,
        "Wall seconds between writes of the pending messages to the disk (what a kill -9 can lose at most).",
        minimum=0.01,
        maximum=3600.0,
        read_only=True,
    ),
    ParameterSpec(
        "all_topics",
        False,
        "Record every topic that appears, hidden ones left out (ros2 bag record -a); topics is then ignored.",
        read_only=True,
    ),
)

BAG_PLAY_PARAMETERS = (
    ParameterSpec("bag", "", "Path of the bag (its directory).", read_only=True),
    ParameterSpec("rate", 1.0, "Bag seconds per wall second.", minimum=1e-6, maximum=1e6, read_only=True),
    ParameterSpec("loop", False, "Play again from the start at the end.", read_only=True),
    ParameterSpec(
        "topics",
        [],
        "Topics to play (relative names are resolved); empty: all.",
        read_only=True,
        empty_type=Parameter.Type.STRING_ARRAY,
    ),
    ParameterSpec("start_offset", 0.0, "Bag seconds to skip at the start.", minimum=0.0, read_only=True),
    ParameterSpec(
        "clock", False, "Publish /clock with the bag's time (the bag's own /clock is not played).", read_only=True
    ),
    ParameterSpec(
        "clock_rate",
        40.0,
        "With clock: /clock messages per wall second between messages.",
        minimum=0.1,
        maximum=10000.0,
        read_only=True,
    ),
    ParameterSpec(
        "tick_period", 0.002, "Wall seconds between looks for due messages.", minimum=1e-4, maximum=1.0, read_only=True
    ),
    ParameterSpec(
        "progress_period", 5.0, "Wall seconds between progress lines in the log.", minimum=0.01, read_only=True
    ),
    ParameterSpec(
        "progress_bar",
        "auto",
        "A progress bar on stderr: auto (when stderr is a terminal; else log lines), on, off (log lines).",
        choices=("auto", "on", "off"),
        read_only=True,
    ),
    ParameterSpec("autoplay", True, "Play on a timer; false: only play_until / publish_next do.", read_only=True),
)


BAG_RECORD = NodeSchema(
    "bag_record",
    "Records topics of the graph into a new rosbag2 bag (mcap or sqlite3) until SIGINT or SIGTERM, "
    "flushing every flush_period; bag_repair recovers a bag whose recorder was killed.",
    BAG_RECORD_PARAMETERS,
    subscribes=(
        Topic(
            "<each name in topics>",
            "its publishers' type",
            "Subscribed once a publisher appears, with the QoS offered; written as received (CDR).",
        ),
    ),
    publishes=(Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "Messages recorded per topic, 1 Hz."),),
    usage="[-h] [-o DIR] [-s mcap|sqlite3] [-a | TOPIC ... | --topics TOPIC ...] [--ros-args [-p NAME:=VALUE ...]]",
)
BAG_PLAY = NodeSchema(
    "bag_play",
    "Publishes a rosbag2 bag's messages with their timing (rate times wall time), as ros2 bag play does; "
    "ends at the bag's end unless loop.",
    BAG_PLAY_PARAMETERS,
    publishes=(
        Topic(
            "<each topic of the bag, or of topics>",
            "as recorded",
            "The recorded bytes, offering the QoS the recorder saw offered.",
        ),
        Topic("/clock", "rosgraph_msgs/msg/Clock", "With clock: the bag's time, at clock_rate."),
    ),
    usage="[-h] [BAG] [-r RATE] [-l] [--clock [HZ]] [--topics T ...] [--start-offset S] "
    "[--ros-args [-p NAME:=VALUE ...]]",
)
