"""Tasks and control functions built from parameter values (never from code strings)."""

from __future__ import annotations

from kinematic_control.robot_model import RobotModel
from kinematic_controller.control_functions import (
    ArctanControl,
    ControlFunction,
    LinearControl,
    PowerControl,
    SaturatedLinearControl,
)
from kinematic_controller.tasks import PoseTask, Task

TASKS = ("pose", "position", "position_and_axis")
CONTROL_FUNCTIONS = ("linear", "saturated", "arctan", "power")


def make_task(robot: RobotModel, task: str, frame: str, aligned_axis: str = "z") -> Task:
    """pose: the full pose (g = 6); position: s_e - s_d (g = 3); position_and_axis: the
    position and 1 - a_d^T a_e for the axis `aligned_axis` of the frame (g = 4, Example 2)."""
    if task == "pose":
        return PoseTask(robot, frame)
    if task == "position":
        return PoseTask(robot, frame, aligned_axes="")
    if task == "position_and_axis":
        if aligned_axis not in ("x", "y", "z"):
            raise ValueError(f"aligned_axis must be x, y or z, got '{aligned_axis}'")
        return PoseTask(robot, frame, aligned_axes=aligned_axis)
    raise ValueError(f"task must be one of {', '.join(TASKS)}, got '{task}'")


def make_control_function(
    name: str,
    gain: float,
    saturation: float,
    tolerance: float,
    sharpness: float = 1.0,
    exponent: float = 0.5,
) -> ControlFunction:
    """linear: F(r) = -gain r; saturated: the notes' saturated-linear F with A = saturation, w_tol = tolerance;
    arctan: F(r) = -gain arctan(sharpness r); power: F(r) = -gain |r|^(exponent - 1) r (finite time for exponent < 1).
    """
    if name == "linear":
        return LinearControl(gain)
    if name == "saturated":
        return SaturatedLinearControl(saturation, tolerance)
    if name == "arctan":
        return ArctanControl(gain, sharpness)
    if name == "power":
        return PowerControl(gain, exponent)
    raise ValueError(f"control_function must be one of {', '.join(CONTROL_FUNCTIONS)}, got '{name}'")
