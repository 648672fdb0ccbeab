"""path_planner's parameters and topics: the specs the node declares and --help prints."""

from __future__ import annotations

import math

from rclpy.parameter import Parameter

from control_core.planning.planner import DEFAULT_RESOLUTION, PLANNERS
from control_core.planning.trajectory_planning import DEFAULT_MAX_REFINEMENTS
from ros_adapters.node_support import ROBOT_PARAMETERS, ParameterSpec
from ros_adapters.schema import NodeSchema, Topic

PARAMETERS = (
    *ROBOT_PARAMETERS,
    ParameterSpec(
        "world",
        "",
        "The static objects to plan around: a shipped world by name (config/worlds/<name>.yaml) or a world "
        "YAML file (ending in .yaml or .yml); empty: no objects.",
        read_only=True,
    ),
    ParameterSpec(
        "planner", "RRTConnect", "The OMPL planner (PRM keeps its roadmap across goals).", choices=tuple(PLANNERS)
    ),
    ParameterSpec("time_limit", 1.0, "OMPL's time limit per goal [s of wall time].", minimum=1e-3, maximum=600.0),
    ParameterSpec(
        "margin", 0.01, "Clearance every planned configuration keeps from the world [m].", minimum=0.0, maximum=10.0
    ),
    ParameterSpec(
        "resolution",
        DEFAULT_RESOLUTION,
        "Edge resolution h: the largest joint step between checked configurations [rad or m].",
        minimum=1e-6,
        maximum=math.pi,
    ),
    ParameterSpec(
        "continuous_joints",
        [],
        "Joints planned as wrapping angles (SO2); the others are bounded by their limits.",
        empty_type=Parameter.Type.STRING_ARRAY,
    ),
    ParameterSpec(
        "max_refinements",
        DEFAULT_MAX_REFINEMENTS,
        "Midpoints inserted at most into a time-law spline that cuts the world before the goal is given up.",
        minimum=0,
        maximum=10_000,
    ),
    ParameterSpec(
        "max_velocity_scaling_factor",
        1.0,
        "The time law's joint velocity limits: this fraction of the URDF's.",
        minimum=1e-3,
        maximum=1.0,
    ),
    ParameterSpec(
        "acceleration_limits",
        [],
        "Joint acceleration limits [rad/s^2 or m/s^2], one per joint, or one for all; empty: none (the URDF has none).",
    ),
    ParameterSpec(
        "max_acceleration_scaling_factor",
        1.0,
        "The time law's acceleration limits: this fraction of acceleration_limits.",
        minimum=1e-3,
        maximum=1.0,
    ),
    ParameterSpec(
        "torque_scaling_factor",
        1.0,
        "The time law's torque limits: this fraction of the URDF's effort limits (the torques by RNEA); 0: "
        "no torque limits.",
        minimum=0.0,
        maximum=1.0,
    ),
    ParameterSpec(
        "sample_period",
        0.01,
        "Time between the published trajectory's points [s]; the last point is at the end.",
        minimum=1e-4,
        maximum=10.0,
    ),
    ParameterSpec(
        "trajectory_topic",
        "joint_trajectory",
        "Where the plan is published, e.g. /joint_trajectory_controller/joint_trajectory.",
        read_only=True,
    ),
    ParameterSpec(
        "end_effector_frame", "", "The frame a pose goal places; empty: the URDF's last frame.", read_only=True
    ),
    ParameterSpec(
        "ik_attempts",
        20,
        "Pose goals: IK runs from the start and then from this many random configurations, until one solution "
        "is clear of the world.",
        minimum=0,
        maximum=10_000,
    ),
    ParameterSpec(
        "ik_position_only",
        False,
        "Pose goals: reach the position alone, any orientation (planar arms).",
        read_only=True,
    ),
    ParameterSpec(
        "seed",
        -1,
        "Seed of OMPL's and IK's random numbers; -1: from the OS.",
        minimum=-1,
        maximum=2**31 - 1,
        read_only=True,
    ),
)

SCHEMA = NodeSchema(
    executable="path_planner",
    summary="Plans collision-free joint motions (OMPL) around the world, checks the spline the time law runs "
    "along, times it optimally under velocity, acceleration and torque limits (toppra) and publishes it as a "
    "JointTrajectory for joint_trajectory_controller.",
    parameters=PARAMETERS,
    subscribes=(
        Topic("joint_states", "sensor_msgs/msg/JointState", "The start: the latest q."),
        Topic("planning_goal", "sensor_msgs/msg/JointState", "A joint goal by name (every joint of the robot)."),
        Topic(
            "planning_goal_pose",
            "geometry_msgs/msg/PoseStamped",
            "A pose goal of end_effector_frame, in the world's frame: IK to a collision-free configuration.",
        ),
    ),
    publishes=(
        Topic(
            "joint_trajectory (trajectory_topic)",
            "trajectory_msgs/msg/JointTrajectory",
            "The time-optimal plan: positions, velocities, accelerations every sample_period, stamp 0 (start now).",
        ),
        Topic(
            "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "Plans, failures with the reason, refusals, 1 Hz."
        ),
    ),
)
