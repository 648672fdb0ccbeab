"""Several task functions stacked into one, as the notes stack r_A and r_B in Example 3 (000)."""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

import numpy as np

from control_core.model.robot_model import Kinematics
from control_core.references.pose_reference import PoseReference
from control_core.tasks.task import Task, TaskEvaluation


class StackedTask(Task):
    r"""r = [r_1; r_2; ...], all sub-tasks at the same (q, t):

        r(q, t) = [ r_1(q, t) ; ... ; r_k(q, t) ]
        J_r = [ J_r1 ; ... ; J_rk ]        dr/dt = [ dr_1/dt ; ... ; dr_k/dt ]

    (and J_m = [ J_m1 ; ... ; J_mk ] when a sub-task has a map of its own, see TaskEvaluation)

    Every sub-task reads the same kinematics snapshot and the same reference sample. The
    control law then solves for all of them at once (no priorities: the damped least-squares
    compromise when they conflict). Example 3 is StackedTask([RelativePositionTask(...),
    MidpointTask(...)]), g = 6.

    Args:
        tasks: the sub-tasks, in order: a sequence, each named by its `name` attribute (else
            its class name in snake case without "Task", e.g. "pose"), or a mapping
            name -> task. Component names are "<name>.<sub-task component>", e.g.
            "midpoint.position_x"; two sub-tasks with the same name need the mapping form.
    """

    name = "stacked"

    def __init__(self, tasks: Sequence[Task] | Mapping[str, Task]) -> None:
        named = list(tasks.items()) if isinstance(tasks, Mapping) else [(task_name(task), task) for task in tasks]
        if not named:
            raise ValueError("a stacked task needs at least one sub-task")
        for name, task in named:
            if not isinstance(task, Task):
                raise TypeError(f"sub-task '{name}' is a {type(task).__name__}, not a Task")
        names = [name for name, _ in named]
        repeated = sorted({name for name in names if names.count(name) > 1})
        if repeated:
            raise ValueError(f"sub-task names {repeated} repeat; pass a mapping name -> task to name them apart")
        self.names = tuple(names)
        self.tasks = tuple(task for _, task in named)
        self.component_names = tuple(
            f"{name}.{component}" for name, task in named for component in task.component_names
        )

    def evaluate(self, kinematics: Kinematics, reference: PoseReference) -> TaskEvaluation:
        evaluations = [task.evaluate(kinematics, reference) for task in self.tasks]
        values, jacobians, feedforwards, motions = zip(*evaluations, strict=True)
        motion = None
        if any(jacobian is not None for jacobian in motions):
            motion = np.concatenate([evaluation.singularity_jacobian for evaluation in evaluations])
        # concatenate along rows rather than vstack: the same result without vstack's per-call
        # wrapping, which costs more than the copy on these sizes
        return TaskEvaluation(np.concatenate(values), np.concatenate(jacobians), np.concatenate(feedforwards), motion)

    def __repr__(self) -> str:
        inner = ", ".join(f"{name}={task!r}" for name, task in zip(self.names, self.tasks, strict=True))
        return f"StackedTask({inner})"


def task_name(task: Task) -> str:
    """A task's `name` attribute, else its class name in snake case without "Task"."""
    name = getattr(task, "name", None)
    if isinstance(name, str) and name:
        return name
    stem = type(task).__name__.removesuffix("Task") or type(task).__name__
    return re.sub(r"(?<!^)(?=[A-Z])", "_", stem).lower()
