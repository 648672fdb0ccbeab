"""The notes' differentiable pose task function, whole or in part (notes 000)."""

from __future__ import annotations

import numpy as np

from kinematic_control.pose_reference import PoseReference
from kinematic_control.robot_model import Kinematics, RobotModel
from kinematic_controller.tasks.task import Task, TaskEvaluation

AXES = "xyz"


def skew(v: np.ndarray) -> np.ndarray:
    """S(v), with S(v) w = v x w."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class PoseTask(Task):
    r"""Position components of s_e - s_d and axis terms 1 - a_d^T a_e of one frame.

    With all components (the notes' full-pose task, g = 6):

        r(q, t) = [ s_e(q) - s_d(t) ;  1 - x_d(t)^T x_e(q) ;  1 - y_d^T y_e ;  1 - z_d^T z_e ]

    where s_e and [x_e y_e z_e] are the position [m] and axes of the frame, s_d and
    [x_d y_d z_d] those of the reference. Differentiating in time, with
    dx_e/dt = omega x x_e = -S(x_e) J_w qdot:

        J_r = [ J_v ;  x_d^T S(x_e) J_w ;  y_d^T S(y_e) J_w ;  z_d^T S(z_e) J_w ]
        dr/dt = [ -ds_d/dt ;  -(dx_d/dt)^T x_e ;  ... ]   with dx_d/dt = omega_d x x_d.

    A partial pose keeps only some rows: `position_components` picks among x, y, z of
    s_e - s_d, `aligned_axes` among the axis terms. Example 2 of the notes is
    position "xyz" with aligned axis "z".
    """

    def __init__(
        self,
        robot: RobotModel,
        frame: str,
        position_components: str = "xyz",
        aligned_axes: str = "xyz",
    ) -> None:
        for label, chosen in (("position_components", position_components), ("aligned_axes", aligned_axes)):
            if any(c not in AXES for c in chosen) or len(set(chosen)) != len(chosen):
                raise ValueError(f"{label} must be distinct letters among 'xyz', got '{chosen}'")
        if not position_components and not aligned_axes:
            raise ValueError("a pose task needs at least one position component or aligned axis")
        self.frame = frame
        self.frame_id = robot.frame_id(frame)
        self._position_rows = [AXES.index(c) for c in position_components]
        self._axis_columns = [AXES.index(c) for c in aligned_axes]
        self.component_names = tuple(f"position_{c}" for c in position_components) + tuple(
            f"axis_{c}" for c in aligned_axes
        )

    def evaluate(self, kinematics: Kinematics, reference: PoseReference) -> TaskEvaluation:
        pose = kinematics.pose(self.frame_id)
        jacobian = kinematics.jacobian(self.frame_id)
        rows = self._position_rows
        value = [pose.position[rows] - reference.position[rows]]
        task_jacobian = [jacobian[rows, :]]
        feedforward = [-reference.linear_velocity[rows]]
        if self._axis_columns:
            axes_rates = reference.axes_rates()
            angular_jacobian = jacobian[3:, :]
            for column in self._axis_columns:
                a_e = pose.rotation[:, column]
                a_d = reference.rotation[:, column]
                value.append([1.0 - a_d @ a_e])
                task_jacobian.append((a_d @ skew(a_e) @ angular_jacobian)[np.newaxis, :])
                feedforward.append([-(axes_rates[:, column] @ a_e)])
        return TaskEvaluation(
            np.concatenate(value), np.vstack(task_jacobian), np.concatenate(feedforward)
        )

    def __repr__(self) -> str:
        return f"PoseTask(frame={self.frame!r}, components={list(self.component_names)})"
