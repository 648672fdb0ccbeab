"""Tasks and control functions built from parameter values (never from code strings)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from control_core.control.control_functions import (
    ArctanControl,
    ControlFunction,
    LinearControl,
    PowerControl,
    SaturatedLinearControl,
)
from control_core.model.robot_model import RobotModel, RobotModelError
from control_core.tasks import JointTask, MidpointTask, PoseTask, RelativePositionTask, StackedTask, Task

TASKS = ("pose", "position", "position_and_axis", "partial_pose", "joint")
CONTROL_FUNCTIONS = ("linear", "saturated", "arctan", "power")


def make_task(
    robot: RobotModel,
    task: str,
    frame: str,
    aligned_axis: str = "z",
    position_components: str = "xyz",
    aligned_axes: str = "xyz",
) -> Task:
    """pose: the full pose (g = 6); position: s_e - s_d (g = 3); position_and_axis: the
    position and 1 - a_d^T a_e for the axis `aligned_axis` of the frame (g = 4, Example 2);
    partial_pose: the `position_components` of s_e - s_d and the axis terms of `aligned_axes`;
    joint: q - q_d(t) (g = n), followed from a joint reference."""
    if task == "pose":
        return PoseTask(robot, frame)
    if task == "position":
        return PoseTask(robot, frame, aligned_axes="")
    if task == "position_and_axis":
        if aligned_axis not in ("x", "y", "z"):
            raise ValueError(f"aligned_axis must be x, y or z, got '{aligned_axis}'")
        return PoseTask(robot, frame, aligned_axes=aligned_axis)
    if task == "partial_pose":
        return PoseTask(robot, frame, position_components, aligned_axes)
    if task == "joint":
        return JointTask(robot)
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


#: The kinds of task a stack entry can be (`<name>.type`); not the joint task, as the entries
#: of a stack share one pose reference.
TASK_TYPES = (*(task for task in TASKS if task != "joint"), "relative_position", "midpoint")
TWO_FRAME_TYPES = ("relative_position", "midpoint")


@dataclass(frozen=True)
class TaskSettings:
    """One entry of a task stack, as the parameters `<name>.*` give it.

    Attributes:
        frames: one frame for the pose types (empty: the URDF's last frame), two for the
            two-frame types (frame a, frame b).
        offset: relative_position's s_ab0 [m]; empty: s_a - s_b at the first measured state.
        gain, saturation, tolerance: this task's F parameters, applied to its rows.
    """

    name: str
    type: str
    frames: tuple[str, ...] = ()
    aligned_axis: str = "z"
    position_components: str = "xyz"
    aligned_axes: str = "xyz"
    offset: tuple[float, ...] = ()
    gain: float = 2.0
    saturation: float = 0.25
    tolerance: float = 0.01

    @property
    def needs_start(self) -> bool:
        """True when the task takes its offset from the first measured state."""
        return self.type == "relative_position" and not self.offset


def make_stacked_task(robot: RobotModel, settings: Sequence[TaskSettings], start: np.ndarray | None) -> StackedTask:
    """The stack r = [r_1; r_2; ...] of the entries, in order (`start`: the first measured q)."""
    tasks = {}
    for entry in settings:
        if entry.type not in TASK_TYPES:
            raise ValueError(f"{entry.name}.type must be one of {', '.join(TASK_TYPES)}, got '{entry.type}'")
        try:
            tasks[entry.name] = _make_entry(robot, entry, start)
        except RobotModelError as error:
            raise ValueError(f"{entry.name}.frames: {error}") from error
    return StackedTask(tasks)


def _make_entry(robot: RobotModel, entry: TaskSettings, start: np.ndarray | None) -> Task:
    if entry.type not in TWO_FRAME_TYPES:
        if len(entry.frames) > 1:
            raise ValueError(f"{entry.name}.frames: a {entry.type} task acts on one frame, got {list(entry.frames)}")
        frame = entry.frames[0] if entry.frames else robot.default_end_effector
        return make_task(robot, entry.type, frame, entry.aligned_axis, entry.position_components, entry.aligned_axes)
    if len(entry.frames) != 2:
        raise ValueError(f"{entry.name}.frames: a {entry.type} task needs two frames, got {list(entry.frames)}")
    frame_a, frame_b = entry.frames
    if entry.type == "midpoint":
        return MidpointTask(robot, frame_a, frame_b)
    if entry.offset:
        return RelativePositionTask(robot, frame_a, frame_b, np.array(entry.offset))
    if start is None:
        raise ValueError(f"{entry.name} takes its offset from the first measured state, which has not come yet")
    return RelativePositionTask.from_configuration(robot, frame_a, frame_b, start)


def stack_control_function(
    name: str, stack: StackedTask, settings: Sequence[TaskSettings], sharpness: float, exponent: float
) -> ControlFunction:
    """F with each entry's gain, saturation and tolerance on that entry's rows."""
    rows = [task.dimension for task in stack.tasks]  # in the order of `settings`

    def per_row(field: str) -> np.ndarray:
        return np.repeat([getattr(entry, field) for entry in settings], rows)

    return make_control_function(
        name, per_row("gain"), per_row("saturation"), per_row("tolerance"), sharpness, exponent
    )
