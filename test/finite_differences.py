"""Central finite differences of a task function r(q, t), for checking J_r and dr/dt."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from control_core.model.robot_model import Kinematics
from control_core.tasks import Task

STEP = 1e-6


def task_value(task: Task, kinematics: Kinematics, q: np.ndarray, reference: object) -> np.ndarray:
    kinematics.update(q)
    return task.evaluate(kinematics, reference).value


def numeric_jacobian(task: Task, kinematics: Kinematics, q: np.ndarray, reference: object) -> np.ndarray:
    """dr/dq at fixed t, column by column."""
    return np.column_stack(
        [
            (
                task_value(task, kinematics, q + STEP * e, reference)
                - task_value(task, kinematics, q - STEP * e, reference)
            )
            / (2 * STEP)
            for e in np.eye(q.size)
        ]
    )


def numeric_feedforward(
    task: Task, kinematics: Kinematics, q: np.ndarray, sample: Callable[[float], object], t: float
) -> np.ndarray:
    """dr/dt at fixed q, from the reference sampled at t +- h."""
    return (task_value(task, kinematics, q, sample(t + STEP)) - task_value(task, kinematics, q, sample(t - STEP))) / (
        2 * STEP
    )
