"""The parameters of joint_trajectory_controller (the FollowJointTrajectory server), named as
ros2_controllers' joint_trajectory_controller names them where they apply.

Per-joint parameters (`constraints.<joint>.trajectory`, `constraints.<joint>.goal`,
`gains.<joint>.p`, `gains.<joint>.d`) are declared for the joints `joints` names (all of the
robot's when it is empty); the gains' defaults depend on the command interface.
"""

from __future__ import annotations

from rclpy.parameter import Parameter

from ros_adapters.node_support import ROBOT_PARAMETERS, ParameterSpec
from ros_adapters.schema import NodeSchema, Topic

COMMAND_INTERFACES = ("position", "velocity", "effort")
COMMANDS = "std_msgs/msg/Float64MultiArray"

PARAMETERS = (
    *ROBOT_PARAMETERS,
    ParameterSpec(
        "joints",
        [],
        "The joints the controller drives and goals may name; empty: all of the robot's.",
        read_only=True,
        empty_type=Parameter.Type.STRING_ARRAY,
    ),
    ParameterSpec(
        "command_interfaces",
        ["velocity"],
        "The sim's command interface, one of position, velocity, effort (a list of one, as JTC's): "
        "position_commands, velocity_commands or effort_commands.",
        read_only=True,
    ),
    ParameterSpec(
        "allow_partial_joints_goal",
        False,
        "Accept goals that name a subset of the joints; the others hold their positions.",
    ),
    ParameterSpec(
        "interpolation_method",
        "splines",
        "How points are joined: splines (linear with positions, cubic with velocities, quintic with "
        "accelerations) or none (each point as given, from the previous point's time on; before the first, "
        "the state at the start).",
        choices=("splines", "none"),
    ),
    ParameterSpec(
        "constraints.stopped_velocity_tolerance",
        0.01,
        "Goal: every joint's |velocity| below this at the end counts as stopped [rad/s or m/s].",
        minimum=0.0,
        maximum=1e3,
    ),
    ParameterSpec(
        "constraints.goal_time",
        0.0,
        "Seconds after the trajectory's end within which the goal tolerances must be met; 0: no limit.",
        minimum=0.0,
        maximum=3600.0,
    ),
    ParameterSpec(
        "action_monitor_rate",
        20.0,
        "Feedback messages per second of the node's clock while a goal runs [Hz].",
        minimum=0.1,
        maximum=1e4,
    ),
    ParameterSpec(
        "path_velocity_control",
        False,
        "Effort interface: when the robot's effort limits (the URDF's) cannot give the trajectory's "
        "torques, slow its time down along the path instead of leaving the path (notes 001, Dahl); "
        "controller_state's speed_scaling_factor is the time's rate (1: on time), goal_time counts from "
        "the slowed end. Takes effect with the next trajectory.",
    ),
    ParameterSpec(
        "stop_duration",
        0.2,
        "A cancel or a path violation stops the robot at constant deceleration within this time [s].",
        minimum=1e-3,
        maximum=60.0,
    ),
)

#: gains.<joint>.p and .d by interface: velocity K_p [1/s]; effort K_p [1/s^2], K_d [1/s]
#: (natural frequency 20 rad/s, critically damped); position uses none.
DEFAULT_GAINS = {"position": (0.0, 0.0), "velocity": (10.0, 0.0), "effort": (400.0, 40.0)}


def joint_parameters(joints: list[str], interface: str) -> list[ParameterSpec]:
    """The per-joint constraints and gains of `joints` on `interface`."""
    p, d = DEFAULT_GAINS.get(interface, (0.0, 0.0))
    specs = []
    for joint in joints:
        specs += [
            ParameterSpec(
                f"constraints.{joint}.trajectory",
                0.0,
                f"Path tolerance of {joint}'s position while the trajectory runs [rad or m]; 0: not checked.",
                minimum=0.0,
                maximum=1e3,
            ),
            ParameterSpec(
                f"constraints.{joint}.goal",
                0.0,
                f"Goal tolerance of {joint}'s final position [rad or m]; 0: not checked.",
                minimum=0.0,
                maximum=1e3,
            ),
            ParameterSpec(
                f"gains.{joint}.p",
                p,
                f"{joint}: P gain on the position error; velocity interface [1/s], effort (computed torque) "
                "[1/s^2]; not used on the position interface.",
                minimum=0.0,
                maximum=1e6,
            ),
            ParameterSpec(
                f"gains.{joint}.d",
                d,
                f"{joint}: D gain on the velocity error, effort interface (computed torque) [1/s].",
                minimum=0.0,
                maximum=1e6,
            ),
        ]
    return specs


SCHEMA = NodeSchema(
    executable="joint_trajectory_controller",
    summary="A FollowJointTrajectory action server with joint_trajectory_controller's semantics, in front of "
    "robot_sim: it samples the goal's splines at each joint state and commands the interface "
    "command_interfaces names.",
    parameters=PARAMETERS,
    dynamic_parameters=tuple(joint_parameters(["<joint>"], "velocity")),
    dynamic_note="per joint of joints (all of the robot's when empty); the gains' defaults depend on the interface",
    subscribes=(
        Topic("joint_states", "sensor_msgs/msg/JointState", "The robot's q and qd."),
        Topic("~/joint_trajectory", "trajectory_msgs/msg/JointTrajectory", "A trajectory that replaces the goal."),
        Topic(
            "~/follow_joint_trajectory",
            "control_msgs/action/FollowJointTrajectory",
            "The action MoveIt sends its plans to.",
        ),
    ),
    publishes=(
        Topic("velocity_commands | position_commands | effort_commands", COMMANDS, "Per command_interfaces."),
        Topic(
            "~/controller_state",
            "control_msgs/msg/JointTrajectoryControllerState",
            "Reference, feedback, error, output.",
        ),
    ),
)
