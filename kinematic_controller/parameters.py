"""kinematic_controller's parameters and topics: the specs the node declares and --help prints."""

from __future__ import annotations

from typing import Any

from rclpy.parameter import Parameter

from control_core.control.configuration import CONTROL_FUNCTIONS, TASK_TYPES, TASKS
from control_core.control.control_law import DEFAULT_DAMPING
from kinematic_controller.force_parameters import FORCE_PARAMETERS
from ros_adapters.node_support import ROBOT_PARAMETERS, ParameterSpec
from ros_adapters.realtime import REALTIME_PARAMETERS
from ros_adapters.schema import NodeSchema, Topic

KINEMATIC_PARAMETERS = ROBOT_PARAMETERS + (
    ParameterSpec("end_effector_frame", "", "The frame the task acts on; empty: the URDF's last frame."),
    ParameterSpec("task", "pose", "The task function r(q, t), when `tasks` is empty.", choices=TASKS),
    ParameterSpec(
        "tasks",
        [],
        "Names of a stack of tasks r = [r_1; r_2; ...], each set by <name>.type, <name>.frames, "
        "<name>.aligned_axis, <name>.offset, <name>.gain, <name>.saturation, <name>.tolerance; "
        "empty: the single `task`.",
        read_only=True,
        empty_type=Parameter.Type.STRING_ARRAY,
    ),
    ParameterSpec("position_components", "xyz", "For task partial_pose: the rows of s_e - s_d kept."),
    ParameterSpec("aligned_axes", "xyz", "For task partial_pose: the axes whose 1 - a_d^T a_e rows are kept."),
    ParameterSpec(
        "aligned_axis",
        "z",
        "For task position_and_axis: the frame axis aligned with the reference's.",
        choices=("x", "y", "z"),
    ),
    ParameterSpec("control_function", "linear", "F(r), per component.", choices=CONTROL_FUNCTIONS),
    ParameterSpec("gain", 2.0, "K of the linear and arctan F, A of the power F [1/s].", minimum=1e-9, maximum=1e6),
    ParameterSpec("saturation", 0.25, "A of the saturated F [unit of r per s].", minimum=1e-9, maximum=1e6),
    ParameterSpec("tolerance", 0.01, "w_tol of the saturated F [unit of r].", minimum=1e-12, maximum=1e6),
    ParameterSpec("sharpness", 1.0, "A of the arctan F = -gain arctan(A r).", minimum=1e-12, maximum=1e6),
    ParameterSpec("exponent", 0.5, "n of the power F = -gain |r|^(n-1) r.", minimum=1e-3, maximum=10.0),
    ParameterSpec(
        "damping",
        DEFAULT_DAMPING,
        "eps of the damped pseudoinverse (with singularity_robust: eps away from singularities, may be 0).",
        minimum=0.0,
        maximum=1e6,
    ),
    ParameterSpec(
        "output_interface",
        "velocity",
        "The robot interface commanded: velocity (u), position (q_0 + integral of u) or effort "
        "(computed torque along that reference).",
        choices=("velocity", "position", "effort"),
        read_only=True,
    ),
    ParameterSpec(
        "command_period",
        0.01,
        "dt [s] of the position and effort outputs (the robot's cycle).",
        minimum=1e-6,
        maximum=1.0,
        read_only=True,
    ),
    ParameterSpec("limit_velocity", True, "Scale u down, keeping its direction, to the URDF velocity limits."),
    ParameterSpec("effort_kp", 400.0, "Effort output: Kp [1/s^2] of computed torque.", minimum=1e-9, maximum=1e9),
    ParameterSpec("effort_kd", 40.0, "Effort output: Kd [1/s] of computed torque.", minimum=0.0, maximum=1e9),
    ParameterSpec("convergence_tolerance", 1e-3, "Converged when every |r_i| is below this.", minimum=0.0, maximum=1e6),
    ParameterSpec(
        "singularity_robust",
        False,
        "Damping that grows as the smallest singular value of the task's motion Jacobian (J_r; with axis rows "
        "the frame's J_v rows and J_w) falls below damping_threshold "
        "(eps = damping + damping_max (1 - (sigma_min / threshold)^2)).",
    ),
    ParameterSpec("damping_threshold", 0.05, "sigma_min below which the damping grows.", minimum=1e-9, maximum=1e3),
    ParameterSpec("damping_max", 0.05, "The damping added at sigma_min = 0.", minimum=0.0, maximum=1e3),
    ParameterSpec(
        "secondary_objective",
        "none",
        "A motion in the null space of the task: none, joint_centring, limit_distance or manipulability.",
        choices=("none", "joint_centring", "limit_distance", "manipulability"),
    ),
    ParameterSpec("secondary_gain", 0.5, "Gain of the secondary objective.", minimum=1e-9, maximum=1e6),
    ParameterSpec(
        "manipulability_rate",
        10.0,
        "Wall Hz of the `manipulability` topic: Yoshikawa's w and the velocity and force ellipsoids' semi-axes of J_v.",
        minimum=0.1,
        maximum=1000.0,
        read_only=True,
    ),
    ParameterSpec(
        "failure_detection",
        False,
        "Detect a stalled task error and apply the notes' remedy: a short random joint motion, then the law again.",
    ),
    ParameterSpec(
        "stall_window",
        1.0,
        "Stalled: ||r|| fell by less than stall_min_decrease in this time [s].",
        minimum=1e-3,
        maximum=3600.0,
    ),
    ParameterSpec(
        "stall_min_decrease", 0.05, "The fraction ||r|| must fall by per window.", minimum=1e-6, maximum=0.999
    ),
    ParameterSpec("recovery_duration", 0.5, "Length of the random motion [s].", minimum=1e-3, maximum=60.0),
    ParameterSpec(
        "recovery_amplitude", 1.0, "Peak joint speed of the random motion [rad/s].", minimum=1e-6, maximum=100.0
    ),
    ParameterSpec("supervise", False, "Stop before a joint-limit margin or an obstacle's safety distance is crossed."),
    ParameterSpec(
        "joint_limit_margin",
        0.05,
        "Supervision: distance kept from each position limit [rad or m].",
        minimum=0.0,
        maximum=10.0,
    ),
    ParameterSpec("obstacles", [], "Supervision: spheres x, y, z, radius [m], four numbers each."),
    ParameterSpec(
        "safety_distance", 0.05, "Supervision: least clearance from an obstacle [m].", minimum=0.0, maximum=100.0
    ),
    ParameterSpec(
        "supervised_frames",
        [],
        "Supervision: frames kept clear of the obstacles; empty: the end effector.",
        empty_type=Parameter.Type.STRING_ARRAY,
    ),
    ParameterSpec(
        "incoming_command_timeout",
        0.1,
        "MoveIt Servo's: a command on ~/delta_twist_cmds or ~/delta_joint_cmds is followed this long after its "
        "stamp [s]; then the robot holds where it stopped.",
        minimum=1e-3,
        maximum=60.0,
    ),
    ParameterSpec(
        "servo_stop_duration",
        0.0,
        "When a servo command goes stale, the time [s] its velocity takes to fall to zero at constant "
        "deceleration; 0: zero velocity at once (Servo's halt without its smoothing).",
        minimum=0.0,
        maximum=10.0,
    ),
    ParameterSpec(
        "command_in_type",
        "speed_units",
        "MoveIt Servo's: speed_units (m/s, rad/s) or unitless (components in [-1, 1] times scale.*).",
        choices=("speed_units", "unitless"),
    ),
    ParameterSpec("scale.linear", 0.4, "Unitless twists: the linear speed of 1 [m/s].", minimum=0.0, maximum=100.0),
    ParameterSpec(
        "scale.rotational", 0.8, "Unitless twists: the angular speed of 1 [rad/s].", minimum=0.0, maximum=100.0
    ),
    ParameterSpec(
        "scale.joint", 0.5, "Unitless joint jogs: the joint speed of 1 [rad/s or m/s].", minimum=0.0, maximum=100.0
    ),
    *REALTIME_PARAMETERS,
)
PARAMETERS = KINEMATIC_PARAMETERS + FORCE_PARAMETERS


def task_parameters(name: str, values: dict[str, Any]) -> list[ParameterSpec]:
    """<name>.* of one task of the stack; F's parameters default to the global ones in `values`."""
    return [
        ParameterSpec(f"{name}.type", "pose", "The kind of this task.", choices=TASK_TYPES),
        ParameterSpec(
            f"{name}.frames",
            [],
            "One frame (pose types; empty: the URDF's last) or two (relative_position, midpoint).",
            empty_type=Parameter.Type.STRING_ARRAY,
        ),
        ParameterSpec(f"{name}.aligned_axis", "z", "For position_and_axis.", choices=("x", "y", "z")),
        ParameterSpec(f"{name}.position_components", "xyz", "For partial_pose: rows of s_e - s_d."),
        ParameterSpec(f"{name}.aligned_axes", "xyz", "For partial_pose: the axis rows."),
        ParameterSpec(f"{name}.offset", [], "relative_position's s_ab0 [m]; empty: from the first state."),
        ParameterSpec(
            f"{name}.gain", values["gain"], "This task's gain (default: gain's value).", minimum=1e-9, maximum=1e6
        ),
        ParameterSpec(
            f"{name}.saturation",
            values["saturation"],
            "This task's A (default: saturation's value).",
            minimum=1e-9,
            maximum=1e6,
        ),
        ParameterSpec(
            f"{name}.tolerance",
            values["tolerance"],
            "This task's w_tol (default: tolerance's value).",
            minimum=1e-12,
            maximum=1e6,
        ),
    ]


DEFAULTS = {spec.name: spec.default for spec in PARAMETERS}
COMMANDS = "std_msgs/msg/Float64MultiArray"
WRENCH = "geometry_msgs/msg/WrenchStamped"

SCHEMA = NodeSchema(
    executable="kinematic_controller",
    summary="The notes' kinematic control law u = J_r^+(eps) (F(r) - dr/dt): for each joint state it "
    "computes the command toward the reference and publishes it on the interface output_interface names.",
    parameters=PARAMETERS,
    dynamic_parameters=tuple(task_parameters("<task>", DEFAULTS)),
    dynamic_note="per task of the stack, for each name <task> in tasks",
    subscribes=(
        Topic("joint_states", "sensor_msgs/msg/JointState", "The robot's q (and qd for the effort output)."),
        Topic("reference", "trajectory_msgs/msg/MultiDOFJointTrajectory", "Pose, twist, acceleration samples."),
        Topic("target_pose", "geometry_msgs/msg/PoseStamped", "A constant target, zero feedforward."),
        Topic("joint_reference", "trajectory_msgs/msg/JointTrajectory", "q_d(t) and derivatives, for task joint."),
        Topic("wrench", WRENCH, "The wrist sensor: on the tool by the environment, in header.frame_id at its origin."),
        Topic("wrench_reference", WRENCH, "f_ref for force_control, in header.frame_id's axes, at the end effector."),
        Topic("~/delta_twist_cmds", "geometry_msgs/msg/TwistStamped", "Servo: the tool's twist in header.frame_id."),
        Topic("~/delta_joint_cmds", "control_msgs/msg/JointJog", "Servo: velocities of the joints named."),
    ),
    publishes=(
        Topic("velocity_commands | position_commands | effort_commands", COMMANDS, "Per output_interface."),
        Topic("task_error", COMMANDS, "r(q, t) each cycle; layout.dim[0].label names the components."),
        Topic(
            "manipulability",
            COMMANDS,
            "[w, sigma_1, sigma_2, sigma_3, 1/sigma_1, 1/sigma_2, 1/sigma_3] of the end effector's J_v: "
            "Yoshikawa's w, the velocity ellipsoid's semi-axes, the force ellipsoid's along the same axes.",
        ),
        Topic("~/status", "std_msgs/msg/Int8", "MoveIt Servo's StatusCode, each servo cycle."),
        Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "Law, convergence, refusals, 1 Hz."),
    ),
)
