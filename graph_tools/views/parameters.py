"""live_view's parameters and topics: the specs the node declares and --help prints."""

from __future__ import annotations

from ros_adapters.node_support import ROBOT_PARAMETERS, ParameterSpec
from ros_adapters.schema import NodeSchema, Topic

LIVE_VIEW_PARAMETERS = (
    *ROBOT_PARAMETERS,
    ParameterSpec(
        "end_effector_frame", "", "The frame whose path is drawn; empty: the robot's last frame.", read_only=True
    ),
    ParameterSpec(
        "rate", 30.0, "Scene updates per wall second, at most [Hz].", minimum=0.1, maximum=240.0, read_only=True
    ),
    ParameterSpec(
        "world",
        "",
        "The world's objects to draw: a shipped world by name or a world file's path; empty: none.",
        read_only=True,
    ),
    ParameterSpec(
        "force_scale",
        0.01,
        "Length of the measured force's arrow per newton [m/N] (the `wrench` topic).",
        minimum=1e-6,
        maximum=10.0,
        read_only=True,
    ),
    ParameterSpec("path_length", 5000, "Points kept of each path (end effector, reference).", read_only=True),
    ParameterSpec(
        "trajectory_topic",
        "joint_trajectory",
        "The planned trajectories (trajectory_msgs/JointTrajectory) whose tool path is drawn: path_planner's topic.",
        read_only=True,
    ),
    ParameterSpec("serve", True, "Start a meshcat server on 127.0.0.1; false: keep the scene only.", read_only=True),
    ParameterSpec(
        "zmq_url", "", "A running meshcat server's ZeroMQ address (tcp://127.0.0.1:6000) to draw on.", read_only=True
    ),
)

LIVE_VIEW = NodeSchema(
    "live_view",
    "The robot, its target frame and the paths in the browser, live (meshcat on 127.0.0.1; the page to "
    "open is logged).",
    LIVE_VIEW_PARAMETERS,
    subscribes=(
        Topic("joint_states", "sensor_msgs/msg/JointState", "The robot's pose and the end-effector path."),
        Topic("reference", "trajectory_msgs/msg/MultiDOFJointTrajectory", "The target frame H_d and its path."),
        Topic("target_pose", "geometry_msgs/msg/PoseStamped", "A constant target."),
        Topic("wrench", "geometry_msgs/msg/WrenchStamped", "The wrist sensor's force, drawn as an arrow."),
        Topic(
            "joint_trajectory (trajectory_topic)",
            "trajectory_msgs/msg/JointTrajectory",
            "A planned trajectory: its tool path (FK of its points).",
        ),
    ),
    publishes=(Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "Scene updates, 1 Hz."),),
)
