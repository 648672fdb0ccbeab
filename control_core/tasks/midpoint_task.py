"""The notes' midpoint task between two frames, r_B of Example 3 (000)."""

from __future__ import annotations

import numpy as np

from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.tasks.task import Task, TaskEvaluation


class MidpointTask(Task):
    r"""The point halfway between two frames follows the reference position (the ball's centre):

        r_B(q, t) = (s_a(q) + s_b(q)) / 2 - s_d(t)

    with s_a, s_b the positions [m] of the two frames in world coordinates and s_d the
    reference's position (the notes' s_bd(t), with a the left hand E and b the right hand D).
    Differentiating in time:

        J_r = (J_v,a + J_v,b) / 2        dr/dt = -ds_d/dt

    On one model of both arms this J_r is the notes' [J_vE / 2  J_vD / 2]. Only the
    reference's position and linear velocity are read; its orientation is not.

    Args:
        robot: the model holding both frames.
        frame_a, frame_b: the two frames' names.
    """

    #: The prefix of this task's components in a `StackedTask`.
    name = "midpoint"
    component_names = ("position_x", "position_y", "position_z")

    def __init__(self, robot: RobotModel, frame_a: str, frame_b: str) -> None:
        self.frame_a, self.frame_b = frame_a, frame_b
        self.frame_a_id, self.frame_b_id = robot.frame_id(frame_a), robot.frame_id(frame_b)

    def evaluate(self, kinematics: Kinematics, reference: PoseReference) -> TaskEvaluation:
        # three-vectors in plain floats: numpy's per-call cost dwarfs the arithmetic here
        s_a = kinematics.placement(self.frame_a_id).translation.tolist()
        s_b = kinematics.placement(self.frame_b_id).translation.tolist()
        s_d = reference.position.tolist()
        value = np.array([0.5 * (a + b) - d for a, b, d in zip(s_a, s_b, s_d, strict=True)])
        jacobian = 0.5 * (kinematics.jacobian(self.frame_a_id)[:3] + kinematics.jacobian(self.frame_b_id)[:3])
        return TaskEvaluation(value, jacobian, -reference.linear_velocity)

    def __repr__(self) -> str:
        return f"MidpointTask(frame_a={self.frame_a!r}, frame_b={self.frame_b!r})"
