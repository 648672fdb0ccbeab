"""lqr_controller's parameters and topics: the specs the node declares and --help prints."""

from __future__ import annotations

import dataclasses

from ros_adapters.node_support import ROBOT_PARAMETERS, ParameterSpec
from ros_adapters.schema import NodeSchema, Topic

#: The named configuration (SRDF group_state) used when `equilibrium` is empty.
UPRIGHT = "upright"

PARAMETERS = (
    dataclasses.replace(ROBOT_PARAMETERS[0], default="acrobot_spong"),
    *ROBOT_PARAMETERS[1:],
    ParameterSpec(
        "equilibrium",
        [],
        f"q* at rest [rad or m], one value per joint; empty: the robot's '{UPRIGHT}' configuration (SRDF).",
    ),
    ParameterSpec(
        "Q",
        [10.0, 10.0, 1.0, 1.0],
        "State weight of x = (q, qd): 2n diagonal values or the (2n)^2 entries row by row; positive semidefinite. "
        "Default: Drake's acrobot example.",
    ),
    ParameterSpec(
        "R",
        [1.0],
        "Input weight of the actuated torques: m diagonal values or the m^2 entries; positive definite.",
    ),
    ParameterSpec(
        "torque_limit",
        0.0,
        "|u_i| <= torque_limit [N m] at each actuated joint; 0: the URDF's effort limits.",
        minimum=0.0,
        maximum=1e6,
    ),
    ParameterSpec(
        "swing_up",
        False,
        "Swing up first (Spong: collocated partial feedback linearization and energy pumping); the LQR takes "
        "over where (x - x*)^T S (x - x*) < switch_threshold. Robots with one actuated joint.",
    ),
    ParameterSpec("swing_up_k_e", 5.0, "Energy gain k_e of u_e = -k_e (E - E*) qd_a.", minimum=0.0, maximum=1e6),
    ParameterSpec("swing_up_k_p", 50.0, "k_p [1/s^2] of qdd_a = -k_p e_a - k_d qd_a.", minimum=0.0, maximum=1e6),
    ParameterSpec("swing_up_k_d", 5.0, "k_d [1/s] of qdd_a = -k_p e_a - k_d qd_a.", minimum=0.0, maximum=1e6),
    ParameterSpec(
        "switch_threshold", 1e3, "Cost to go below which the LQR balances (Drake: 1e3).", minimum=0.0, maximum=1e12
    ),
)

COMMANDS = "std_msgs/msg/Float64MultiArray"

SCHEMA = NodeSchema(
    executable="lqr_controller",
    summary="Joint-level LQR at an equilibrium on the effort interface (the acrobot balanced upright), "
    "optionally after Spong's swing-up: one effort command per joint state.",
    parameters=PARAMETERS,
    subscribes=(Topic("joint_states", "sensor_msgs/msg/JointState", "The robot's q and qd."),),
    publishes=(
        Topic("effort_commands", COMMANDS, "tau = S_a (u* - K (x - x*)), zero at passive joints."),
        Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "Equilibrium, K, cost to go, mode, 1 Hz."),
    ),
)
