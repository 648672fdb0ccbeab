"""The task publishers' parameters and topics: the specs each node declares and --help prints.

Every publisher declares COMMON_PARAMETERS and then its own table.
"""

from __future__ import annotations

import numpy as np

from control_core.references.trajectories import PLANES
from ros_adapters.node_support import ROBOT_PARAMETERS, ParameterSpec
from ros_adapters.schema import NodeSchema, Topic

COMMON_PARAMETERS = (
    ParameterSpec(
        "end_effector_frame", "", "The frame the reference is for (joint_names); empty: the controller's own."
    ),
    ParameterSpec("frame_id", "base_link", "The world frame the poses are expressed in.", read_only=True),
    ParameterSpec(
        "publish_rate",
        100.0,
        "Samples per second in wall time (with use_sim_time: one per /clock tick).",
        minimum=0.1,
        maximum=10_000.0,
        read_only=True,
    ),
    ParameterSpec(
        "points_per_message",
        1,
        "With use_sim_time: the samples of this many /clock ticks in each message (t, t + dt, ...); "
        "ignored in wall time.",
        minimum=1,
        maximum=10_000,
        read_only=True,
    ),
)

#: The waypoint streams' (waypoints, joint_trajectory) times.
TIMES_PARAMETER = ParameterSpec("times", [0.0, 2.0], "t_k [s] of each waypoint, strictly increasing.")


def planar_curve_parameters(
    center_description: str, angular_speed: float, angular_speed_description: str, plane_description: str
) -> tuple[ParameterSpec, ...]:
    """The parameters of a closed curve in a world plane with a fixed orientation (circle, lemniscate):
    center, angular_speed (default `angular_speed`), plane, phase and fixed_axis, with the curve's own
    descriptions."""
    return (
        ParameterSpec("center", [0.0, 0.6, 0.6], center_description),
        ParameterSpec("angular_speed", angular_speed, angular_speed_description, minimum=-1e3, maximum=1e3),
        ParameterSpec("plane", "xz", plane_description, choices=PLANES),
        ParameterSpec("phase", 0.0, "phi [rad] at t = 0.", minimum=-1e3, maximum=1e3),
        ParameterSpec("fixed_axis", [0.0, 1.0, 0.0], "The direction of the reference frame's z axis (constant)."),
    )


CONSTANT_POSE_PARAMETERS = ROBOT_PARAMETERS + (
    ParameterSpec("position", [0.0, 0.0, 0.0], "s_d [m], or the offset in world axes when relative."),
    ParameterSpec(
        "orientation_rpy",
        [0.0, 0.0, 0.0],
        "Roll, pitch, yaw [rad] of R_d, or about the frame's own axes when relative.",
    ),
    ParameterSpec(
        "relative_to_start",
        False,
        "Offset the start pose of the end effector instead of an absolute pose.",
        read_only=True,
    ),
)

CIRCLE_PARAMETERS = (
    ParameterSpec("radius", 0.2, "R [m].", minimum=1e-6, maximum=100.0),
    *planar_curve_parameters(
        center_description="c [m], world coordinates.",
        angular_speed=float(np.pi / 2),
        angular_speed_description="w [rad/s].",
        plane_description="The world axes e_1, e_2 of s_d = c + R (cos e_1 + sin e_2).",
    ),
)

LEMNISCATE_PARAMETERS = (
    ParameterSpec("size", 0.2, "a [m]: each lobe is a wide, a / 2 high.", minimum=1e-6, maximum=100.0),
    *planar_curve_parameters(
        center_description="c [m], world coordinates: where the curve crosses itself.",
        angular_speed=float(np.pi / 4),
        angular_speed_description="w [rad/s], a figure per 2 pi / w s.",
        plane_description="The world axes e_1, e_2 of s_d = c + a sin(wt) e_1 + (a/2) sin(2wt) e_2.",
    ),
)

WAYPOINTS_PARAMETERS = (
    TIMES_PARAMETER,
    ParameterSpec("positions", [0.3, 0.5, 0.6, 0.0, 0.6, 0.5], "s_k [m], three per waypoint."),
    ParameterSpec("orientations_rpy", [], "R_k as roll, pitch, yaw [rad], three per waypoint; empty: identity."),
)

JOINT_TRAJECTORY_PARAMETERS = (
    *ROBOT_PARAMETERS,
    TIMES_PARAMETER,
    ParameterSpec("positions", [], "q_k [rad or m], n per waypoint, in the robot's joint order."),
)

CLOCK = Topic("/clock", "rosgraph_msgs/msg/Clock", "With use_sim_time: one sample per tick, stamped at it.")
REFERENCE = Topic(
    "reference", "trajectory_msgs/msg/MultiDOFJointTrajectory", "Pose, twist and acceleration samples, stamped."
)
DIAGNOSTICS = Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "Trajectory and samples published, 1 Hz.")


def _pose_stream(executable: str, summary: str, parameters: tuple[ParameterSpec, ...]) -> NodeSchema:
    return NodeSchema(
        executable, summary, COMMON_PARAMETERS + parameters, subscribes=(CLOCK,), publishes=(REFERENCE, DIAGNOSTICS)
    )


CONSTANT_POSE = NodeSchema(
    "constant_pose_publisher",
    "A constant pose H_d = Trans(position) Rot(orientation_rpy), or with relative_to_start "
    "Trans(position) H_e(q_0) Rot(orientation_rpy) from the first joint state.",
    COMMON_PARAMETERS + CONSTANT_POSE_PARAMETERS,
    subscribes=(
        CLOCK,
        Topic("joint_states", "sensor_msgs/msg/JointState", "With relative_to_start: the first state's q_0."),
    ),
    publishes=(REFERENCE, DIAGNOSTICS),
)
CIRCLE = _pose_stream(
    "circle_publisher",
    "A circle s_d = c + R (cos(wt + phi) e_1 + sin(wt + phi) e_2) at constant speed, fixed orientation.",
    CIRCLE_PARAMETERS,
)
LEMNISCATE = _pose_stream(
    "lemniscate_publisher", "A figure eight (lemniscate of Gerono) with a fixed orientation.", LEMNISCATE_PARAMETERS
)
WAYPOINTS = _pose_stream(
    "waypoints_publisher",
    "Poses at given times joined by minimum-jerk segments, the last one held.",
    WAYPOINTS_PARAMETERS,
)
JOINT_TRAJECTORY = NodeSchema(
    "joint_trajectory_publisher",
    "Joint configurations at given times joined by minimum-jerk segments, for the controller's joint task.",
    COMMON_PARAMETERS + JOINT_TRAJECTORY_PARAMETERS,
    subscribes=(CLOCK,),
    publishes=(
        Topic("joint_reference", "trajectory_msgs/msg/JointTrajectory", "q_d, dq_d/dt, d2q_d/dt2, stamped."),
        DIAGNOSTICS,
    ),
)
