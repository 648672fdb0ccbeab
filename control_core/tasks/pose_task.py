"""The notes' differentiable pose task function, whole or in part (notes 000)."""

from __future__ import annotations

import numpy as np

from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.tasks.task import Task, TaskEvaluation

AXES = "xyz"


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

    With axis terms the evaluation also carries J_m = [chosen rows of J_v; J_w], the frame's
    motion before the axis map (a_d x a_e)^T, which vanishes at the goal: there J_r loses
    rank while the robot does not.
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
        rows = [AXES.index(c) for c in position_components]
        self._position_indices = rows
        self._all_positions = rows == [0, 1, 2]
        self._position_rows = slice(0, 3) if self._all_positions else rows  # a slice reads without copying
        self._axis_columns = [AXES.index(c) for c in aligned_axes]
        # J_r = A J with A = [the rows of I that pick J_v's chosen rows ; (a_d x a_e)^T on J_w]:
        # the position rows are constant, the first of A's row-major entries.
        self._map_shape = (len(rows) + len(self._axis_columns), 6)
        self._position_map = [1.0 if column == row else 0.0 for row in rows for column in range(6)]
        self.component_names = tuple(f"position_{c}" for c in position_components) + tuple(
            f"axis_{c}" for c in aligned_axes
        )

    def evaluate(self, kinematics: Kinematics, reference: PoseReference) -> TaskEvaluation:
        # Three-vectors in plain floats and J_r in one product: numpy's per-call cost (about
        # a microsecond) dwarfs the arithmetic on these sizes.
        placement = kinematics.placement(self.frame_id)
        jacobian = kinematics.jacobian(self.frame_id)
        if self._axis_columns:  # the columns of H_e = [R_e s_e; 0 1]: x_e, y_e, z_e, s_e (and H_e's last row)
            columns_e = placement.homogeneous.T.tolist()
            s_e = columns_e[3]
        else:
            s_e = placement.translation.tolist()
        s_d, ds_d = reference.position.tolist(), reference.linear_velocity.tolist()
        value = [s_e[i] - s_d[i] for i in self._position_indices]
        feedforward = [-ds_d[i] for i in self._position_indices]
        if not self._axis_columns:  # a copy: the rows are a view of the snapshot's Jacobian
            return TaskEvaluation(np.array(value), jacobian[self._position_rows].copy(), np.array(feedforward))
        axes_d = reference.rotation.T.tolist()
        w1, w2, w3 = reference.angular_velocity.tolist()
        task_map = self._position_map.copy()
        for column in self._axis_columns:
            (e1, e2, e3, _), (d1, d2, d3) = columns_e[column], axes_d[column]
            c1, c2, c3 = d2 * e3 - d3 * e2, d3 * e1 - d1 * e3, d1 * e2 - d2 * e1
            value.append(1.0 - (d1 * e1 + d2 * e2 + d3 * e3))
            # with d a_d/dt = omega_d x a_d:  -(d a_d/dt)^T a_e = -omega_d^T (a_d x a_e)
            feedforward.append(-(w1 * c1 + w2 * c2 + w3 * c3))
            task_map += (0.0, 0.0, 0.0, c1, c2, c3)  # a_d^T S(a_e) J_w = (a_d x a_e)^T J_w
        task_jacobian = np.array(task_map).reshape(self._map_shape).dot(jacobian)
        # J_m: the position rows and the whole J_w, which the axis rows map by (a_d x a_e)^T
        motion = jacobian if self._all_positions else np.concatenate([jacobian[self._position_rows], jacobian[3:]])
        return TaskEvaluation(np.array(value), task_jacobian, np.array(feedforward), motion)

    def __repr__(self) -> str:
        return f"PoseTask(frame={self.frame!r}, components={list(self.component_names)})"
