"""The notes' differentiable pose task function, whole or in part (notes 000)."""

from __future__ import annotations

import numpy as np

from kinematic_control.pose_reference import PoseReference
from kinematic_control.robot_model import Kinematics, RobotModel
from kinematic_controller.tasks.task import Task, TaskEvaluation

AXES = "xyz"


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors (np.cross costs ten times more on vectors this small)."""
    a1, a2, a3 = a.tolist()
    b1, b2, b3 = b.tolist()
    return np.array([a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1])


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
        rows, columns = self._position_rows, self._axis_columns
        count = len(rows)
        value = np.empty(self.dimension)
        task_jacobian = np.empty((self.dimension, jacobian.shape[1]))
        feedforward = np.empty(self.dimension)
        value[:count] = pose.position[rows] - reference.position[rows]
        task_jacobian[:count] = jacobian[rows]
        feedforward[:count] = -reference.linear_velocity[rows]
        angular_jacobian = jacobian[3:]
        for row, column in enumerate(columns, start=count):
            a_e = pose.rotation[:, column]
            a_d = reference.rotation[:, column]
            value[row] = 1.0 - a_d @ a_e
            # a_d^T S(a_e) J_w = (a_d x a_e)^T J_w;  d a_d/dt = omega_d x a_d
            task_jacobian[row] = cross(a_d, a_e) @ angular_jacobian
            feedforward[row] = -(cross(reference.angular_velocity, a_d) @ a_e)
        return TaskEvaluation(value, task_jacobian, feedforward)

    def __repr__(self) -> str:
        return f"PoseTask(frame={self.frame!r}, components={list(self.component_names)})"
