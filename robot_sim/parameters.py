"""robot_sim's parameters and topics: the specs the node declares and --help prints."""

from __future__ import annotations

from control_core.simulation.simulator import STREAMED_INTERFACES, Interface
from ros_adapters.node_support import ROBOT_PARAMETERS, ParameterSpec
from ros_adapters.realtime import REALTIME_PARAMETERS
from ros_adapters.schema import NodeSchema, Topic

PARAMETERS = (
    *ROBOT_PARAMETERS,
    ParameterSpec("mode", "realtime", "How time advances.", choices=("realtime", "lockstep"), read_only=True),
    ParameterSpec("dt", 0.01, "Integration and publishing step [s].", minimum=1e-6, maximum=1.0, read_only=True),
    ParameterSpec(
        "initial_positions", [], "Joint positions at start [rad or m]; empty: the robot's own.", read_only=True
    ),
    ParameterSpec(
        "command_timeout",
        0.1,
        "Seconds of wall time without a command before the watchdog stops the robot (realtime mode; "
        "the interfaces in watchdog_interfaces).",
        minimum=1e-3,
        maximum=3600.0,
    ),
    ParameterSpec(
        "enforce_joint_limits",
        True,
        "Keep positions, velocities and efforts within the URDF limits. False gives the notes' ideal integrator.",
        read_only=True,
    ),
    ParameterSpec(
        "substeps", 10, "Dynamics sub-steps per dt (effort interface and drives).", minimum=1, read_only=True
    ),
    ParameterSpec(
        "lower_level_control",
        False,
        "Track velocity and position commands with per-joint cascaded drives on the dynamic model "
        "(config/drives/<robot>.yaml) instead of ideally.",
        read_only=True,
    ),
    ParameterSpec(
        "end_effector_frame", "", "The frame pose_command moves; empty: the URDF's last frame.", read_only=True
    ),
    ParameterSpec(
        "ik_position_tolerance",
        1e-4,
        "Pose interface: IK position tolerance [m].",
        minimum=1e-9,
        maximum=1.0,
        read_only=True,
    ),
    ParameterSpec(
        "ik_orientation_tolerance",
        1e-3,
        "Pose interface: IK orientation tolerance [rad].",
        minimum=1e-9,
        maximum=3.2,
        read_only=True,
    ),
    ParameterSpec("ik_position_only", False, "Pose interface: solve the position alone (planar arms).", read_only=True),
    ParameterSpec(
        "publish_tf",
        True,
        "Publish /tf (moving joints) and /tf_static (fixed joints) as robot_state_publisher.",
        read_only=True,
    ),
    ParameterSpec(
        "lockstep_tf_rate",
        50.0,
        "Lockstep: at most this many /tf messages per wall second (a viewer needs no more; each costs ~0.2 ms "
        "of a step). In real time /tf goes with every state.",
        minimum=0.1,
        maximum=1e6,
    ),
    ParameterSpec(
        "lockstep_resend_period",
        0.25,
        "Lockstep: wall seconds between repeats of the state while no command comes.",
        minimum=0.01,
        maximum=60.0,
    ),
    ParameterSpec(
        "world",
        "",
        "The world the robot touches: a shipped world by name (config/worlds/<name>.yaml) or a world file's path; "
        "empty: none. Its contact forces act on the effort interface and the drives; the ideal interfaces are "
        "position-stiff.",
        read_only=True,
    ),
    ParameterSpec(
        "contact_slip_velocity",
        0.01,
        "v_s [m/s] of the regularized Coulomb friction: below about this slip speed friction fades to zero.",
        minimum=1e-6,
        maximum=10.0,
        read_only=True,
    ),
    ParameterSpec(
        "wrench_sensor",
        True,
        "A wrist force/torque sensor publishing `wrench` (the environment's wrench on the bodies beyond its frame).",
        read_only=True,
    ),
    ParameterSpec(
        "wrench_sensor_frame",
        "",
        "The sensor's frame; empty: the end-effector frame (the tool flange).",
        read_only=True,
    ),
    ParameterSpec(
        "wrench_force_noise_std", 0.0, "Sensor: white noise on each force axis [N], std.", minimum=0.0, read_only=True
    ),
    ParameterSpec(
        "wrench_torque_noise_std",
        0.0,
        "Sensor: white noise on each torque axis [N m], std.",
        minimum=0.0,
        read_only=True,
    ),
    ParameterSpec(
        "wrench_bias", [], "Sensor: constant bias [fx, fy, fz, mx, my, mz] [N, N m]; empty: none.", read_only=True
    ),
    ParameterSpec(
        "wrench_filter_time_constant",
        0.0,
        "Sensor: time constant T [s] of its first-order low-pass filter; 0: none.",
        minimum=0.0,
        maximum=100.0,
        read_only=True,
    ),
    ParameterSpec("wrench_noise_seed", 0, "Sensor: seed of the noise generator (a run repeats).", read_only=True),
    ParameterSpec(
        "external_wrench_timeout",
        0.0,
        "Seconds of sim time an external_wrench is held; 0: until the next one.",
        minimum=0.0,
        maximum=1e6,
    ),
    ParameterSpec(
        "watchdog_interfaces",
        [interface.value for interface in Interface if interface in STREAMED_INTERFACES],
        "The interfaces whose command stream the watchdog stops after command_timeout, any of velocity, "
        "position, pose, effort. Velocity and effort commands are rates and torques; position and pose "
        "commands are setpoints, held with no timeout as ros2_control's forward position controller does.",
    ),
    *REALTIME_PARAMETERS,
)


COMMAND = "std_msgs/msg/Float64MultiArray"

SCHEMA = NodeSchema(
    executable="robot_sim",
    summary="The simulated robot: integrates the commands of four interfaces within the URDF's limits and "
    "publishes the joint states, in real time (a wall-clock timer) or in lockstep (one step per command, "
    "/clock published).",
    parameters=PARAMETERS,
    subscribes=(
        Topic("velocity_commands", COMMAND, "u [rad/s or m/s], in the joint order of joint_states."),
        Topic("position_commands", COMMAND, "q_d [rad or m], reached at most at the velocity limits."),
        Topic("effort_commands", COMMAND, "tau [N m or N]; the sim integrates the rigid-body dynamics."),
        Topic("pose_command", "geometry_msgs/msg/PoseStamped", "An end-effector pose in the base frame (IK)."),
        Topic(
            "external_wrench",
            "geometry_msgs/msg/WrenchStamped",
            "A push on the end effector, the vector in header.frame_id's axes (empty: the base frame); held "
            "until the next one or external_wrench_timeout.",
        ),
    ),
    publishes=(
        Topic("joint_states", "sensor_msgs/msg/JointState", "Name, position, velocity, effort, every step."),
        Topic(
            "wrench",
            "geometry_msgs/msg/WrenchStamped",
            "The wrist sensor (wrench_sensor): the environment's wrench on the tool in the sensor frame, about its "
            "origin, stamped like joint_states, every step.",
        ),
        Topic("robot_description", "std_msgs/msg/String", "The URDF in use, transient local."),
        Topic("/clock", "rosgraph_msgs/msg/Clock", "The sim's time, in lockstep mode."),
        Topic("/tf, /tf_static", "tf2_msgs/msg/TFMessage", "Link transforms from the FK (publish_tf)."),
        Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "Interface, command counts, watchdog, 1 Hz."),
    ),
)
