"""What every task function gives the control law: r, J_r and the feedforward dr/dt."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np

from control_core.model.robot_model import Kinematics
from control_core.references.pose_reference import PoseReference


class TaskEvaluation(NamedTuple):
    """One task function evaluated at (q, t).

    Attributes:
        value: r(q, t), shape (g,).
        jacobian: J_r(q, t) = dr/dq, shape (g, n).
        feedforward: the task feedforward, the partial derivative dr/dt at fixed q, shape (g,).
        motion_jacobian: where J_r = A J_m, with J_m the Jacobian of the frame motions the task
            reads and A the task's own map, J_m (rows, n); None: J_r itself (A = I). A
            singularity of the robot is one of J_m; A may lose rank where the robot has none:
            the pose task's axis rows (a_d x a_e)^T J_w vanish at their goal. The
            singularity-robust damping measures sigma_min on J_m.
    """

    value: np.ndarray
    jacobian: np.ndarray
    feedforward: np.ndarray
    motion_jacobian: np.ndarray | None = None

    @property
    def singularity_jacobian(self) -> np.ndarray:
        """J_m, or J_r where the task has no map of its own."""
        return self.jacobian if self.motion_jacobian is None else self.motion_jacobian


class Task(ABC):
    """A task function r(q, t) (notes 000): r = 0 exactly on the task set, differentiable.

    Subclasses read frame poses and Jacobians from a `Kinematics` snapshot that the caller
    has updated at q, and the desired motion from a `PoseReference` sampled at t.
    """

    #: Names of the components of r, in order (for logs, plots and bags).
    component_names: tuple[str, ...]

    @property
    def dimension(self) -> int:
        """g, the number of components of r."""
        return len(self.component_names)

    @abstractmethod
    def evaluate(self, kinematics: Kinematics, reference: PoseReference) -> TaskEvaluation:
        """r, J_r and dr/dt at the snapshot's q and the reference's time."""
