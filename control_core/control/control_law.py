"""The kinematic control law of the notes (000):

    u = qdot_d = J_r^{+(eps)} ( F(r) - dr/dt )

F(r) is the rate the task function should fall at; with F(r) = -K r this is the notes'
u = -J_r^{+(eps)} (K r + dr/dt). J_r^{+(eps)} = (J_r^T J_r + eps I)^{-1} J_r^T is the damped
pseudoinverse; it equals J_r^T (J_r J_r^T + eps I)^{-1}, and the smaller of the two systems
is solved.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import eigenpy
import numpy as np

from control_core.control.control_functions import ControlFunction
from control_core.model.robot_model import Kinematics
from control_core.references.pose_reference import PoseReference
from control_core.tasks import Task, TaskEvaluation

DEFAULT_DAMPING = 1e-3


def damped_pinv_solve(matrix: np.ndarray, b: np.ndarray, damping: float = DEFAULT_DAMPING) -> np.ndarray:
    """x = A^{+(eps)} b, the minimizer of ||A x - b||^2 + eps ||x||^2.

    Args:
        matrix: A, shape (m, n).
        b: shape (m,).
        damping: eps > 0.
    """
    rows, columns = matrix.shape
    transpose = matrix.T
    # J J^T + eps I (or J^T J + eps I) is symmetric positive definite: Eigen's Cholesky
    # solves it in half the time of numpy's general LU, most of which is call overhead.
    # ndarray.dot and an in-place sum: on these sizes matmul's dispatch and a temporary
    # cost more than the products.
    if rows <= columns:
        normal = matrix.dot(transpose)
        normal += _damping_matrix(rows, damping)
        return transpose.dot(eigenpy.LLT(normal).solve(b))
    normal = transpose.dot(matrix)
    normal += _damping_matrix(columns, damping)
    return eigenpy.LLT(normal).solve(transpose.dot(b))


@functools.lru_cache(maxsize=64)
def _damping_matrix(size: int, damping: float) -> np.ndarray:
    """eps I, made once per size and eps (read-only: it is shared)."""
    matrix = damping * np.eye(size)
    matrix.setflags(write=False)
    return matrix


class SingularityDiagnostics(NamedTuple):
    """What an adaptive law used in one cycle: sigma_min of the task's motion Jacobian and the eps it chose."""

    sigma_min: float
    damping: float


class ControlStep(NamedTuple):
    """What one control cycle computed: the command u (n,) and the task value r (g,)."""

    command: np.ndarray
    task_value: np.ndarray


class KinematicControlLaw:
    """u = J_r^{+(eps)} (F(r) - dr/dt) for one task and one control function.

    Args:
        task: the task function r(q, t).
        control_function: F.
        damping: eps of the damped pseudoinverse, > 0 (default 1e-3, as the notes).
    """

    def __init__(self, task: Task, control_function: ControlFunction, damping: float = DEFAULT_DAMPING) -> None:
        if not np.isfinite(damping) or damping <= 0.0:
            raise ValueError(f"damping must be finite and > 0, got {damping}")
        self.task = task
        self.control_function = control_function
        self.damping = float(damping)

    def compute(self, kinematics: Kinematics, reference: PoseReference) -> ControlStep:
        """u for the configuration `kinematics` was updated at and the reference sample."""
        evaluation = self.task.evaluate(kinematics, reference)
        return ControlStep(self.task_command(evaluation), evaluation.value)

    def task_command(self, evaluation: TaskEvaluation) -> np.ndarray:
        """u = J_r^{+(eps)} (F(r) - dr/dt) for one evaluation of the task."""
        rate = self.control_function(evaluation.value) - evaluation.feedforward
        return damped_pinv_solve(evaluation.jacobian, rate, self.damping_for(evaluation))

    def damping_for(self, evaluation: TaskEvaluation) -> float:
        """eps for this evaluation: the constant `damping` (laws that adapt eps override this)."""
        return self.damping

    @property
    def singularity(self) -> SingularityDiagnostics | None:
        """sigma_min and the eps used in the latest cycle, for laws that adapt eps; else None."""
        return None

    def __repr__(self) -> str:
        return f"KinematicControlLaw({self.task!r}, {self.control_function!r}, damping={self.damping})"
