"""kinematic_controller's force control parameters (notes 001), named as ros2_controllers'
admittance_controller names its own (admittance.mass, .damping_ratio, .stiffness, .selected_axes,
control.frame.id); per-axis arrays are in the task frame's order x, y, z, rx, ry, rz."""

from __future__ import annotations

from control_core.control.force_control import FORCE_MODES
from ros_adapters.node_support import ParameterSpec

AXES_NOTE = "per axis x, y, z, rx, ry, rz of the task frame"

FORCE_PARAMETERS = (
    ParameterSpec(
        "force_control",
        "none",
        "Force control around the pose task: none; admittance (velocity, position output: M e'' + D e' + K e = "
        "f_m - f_ref moves the pose reference); hybrid (velocity, position output: a PI force loop on "
        "hybrid.selected_axes, the pose reference on the others); impedance (effort output: "
        "tau = J^T (K x~ + D x~' - f_ref) + g(q), or inertia shaping with impedance.mass).",
        choices=FORCE_MODES,
    ),
    ParameterSpec(
        "control.frame.id",
        "",
        "The task frame whose axes the per-axis force parameters act along (its rotation at the current q); "
        "empty: the base frame.",
    ),
    ParameterSpec(
        "admittance.selected_axes",
        [True, True, True, True, True, True],
        f"Admittance: the axes it acts on, {AXES_NOTE}; the others follow the pose reference.",
    ),
    ParameterSpec(
        "admittance.mass",
        [5.0, 5.0, 5.0, 0.5, 0.5, 0.5],
        f"Admittance: M [kg, kg m^2] > 0, {AXES_NOTE}.",
    ),
    ParameterSpec(
        "admittance.damping_ratio",
        [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
        f"Admittance: zeta >= 0, D = 2 zeta sqrt(M K) (0 where K = 0, as ros2_controllers), {AXES_NOTE}.",
    ),
    ParameterSpec(
        "admittance.stiffness",
        [500.0, 500.0, 500.0, 50.0, 50.0, 50.0],
        f"Admittance: K [N/m, N m/rad] >= 0, {AXES_NOTE}; at rest e = (f_m - f_ref) / K.",
    ),
    ParameterSpec(
        "hybrid.selected_axes",
        [False, False, True, False, False, False],
        f"Hybrid: the force-controlled axes (the selection matrix S), {AXES_NOTE}; the others follow the pose "
        "reference.",
    ),
    ParameterSpec(
        "hybrid.proportional_gain",
        [0.002, 0.002, 0.002, 0.02, 0.02, 0.02],
        f"Hybrid: k_P of e' = k_P (f_m - f_ref) + k_I integral [m/s per N, rad/s per N m] >= 0, {AXES_NOTE}.",
    ),
    ParameterSpec(
        "hybrid.integral_gain",
        [0.01, 0.01, 0.01, 0.1, 0.1, 0.1],
        f"Hybrid: k_I [m/s per N s, rad/s per N m s] >= 0, {AXES_NOTE}.",
    ),
    ParameterSpec(
        "hybrid.max_velocity",
        [0.02, 0.02, 0.02, 0.2, 0.2, 0.2],
        f"Hybrid: v_max [m/s, rad/s] > 0 of the force loop's e', {AXES_NOTE}; beyond it the integral stops "
        "(anti-windup), so a contact is met at most at v_max.",
    ),
    ParameterSpec(
        "impedance.stiffness",
        [500.0, 500.0, 500.0, 5.0, 5.0, 5.0],
        f"Impedance: K_p [N/m, N m/rad] >= 0, {AXES_NOTE}; 0 on an axis: the contact wrench there is f_ref.",
    ),
    ParameterSpec(
        "impedance.damping",
        [20.0, 20.0, 20.0, 0.2, 0.2, 0.2],
        f"Impedance: K_d [N s/m, N m s/rad] >= 0, {AXES_NOTE}.",
    ),
    ParameterSpec(
        "impedance.mass",
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        f"Impedance: M_d [kg, kg m^2], {AXES_NOTE}; all 0: the robot's own inertia stays; all > 0: inertia "
        "shaping in operational space, tau = J^T (Lambda (xdd_d - Jdot qd) + Lambda M_d^-1 (K x~ + D x~' - f_ref) "
        "+ (Lambda M_d^-1 - I) f_m) + C qd + g + the joint losses, so that M_d e'' + D e' + K e = f_m - f_ref.",
    ),
    ParameterSpec(
        "impedance.force_axes",
        [False, False, False, False, False, False],
        f"Impedance with impedance.mass: the force-controlled axes, {AXES_NOTE}; a PI force loop with the "
        "hybrid.* gains moves the impedance's reference along them until f_m = f_ref.",
    ),
    ParameterSpec(
        "wrench_timeout",
        0.1,
        "Seconds (of the joint_states stamps) after the newest `wrench` that it is stale: admittance and hybrid "
        "hold their offset until a fresh one comes.",
        minimum=1e-6,
        maximum=3600.0,
    ),
    ParameterSpec(
        "max_wrench",
        10000.0,
        "A `wrench` or `wrench_reference` with a force [N] or moment [N m] component beyond this is refused.",
        minimum=1e-6,
        maximum=1e9,
    ),
)
