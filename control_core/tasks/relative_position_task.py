"""The notes' relative task between two frames, r_A of Example 3 (000)."""

from __future__ import annotations

import numpy as np

from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.tasks.task import Task, TaskEvaluation


class RelativePositionTask(Task):
    r"""Keep the vector from frame b to frame a constant (the ball held between two hands):

        r_A(q) = s_a(q) - s_b(q) - s_ab0

    with s_a, s_b the positions [m] of the two frames in world coordinates and s_ab0 the
    constant `offset` [m] (the notes' s_ED0 = s_E(q_0) - s_D(q_0), with a the left hand E and
    b the right hand D). Differentiating in time, s_ab0 being constant:

        J_r = J_v,a - J_v,b        dr/dt = 0

    On one model of both arms, J_v,a has zero columns for the joints of b's arm and J_v,b for
    a's, so J_r is the notes' [J_vE  -J_vD]. The reference is not read.

    Args:
        robot: the model holding both frames.
        frame_a, frame_b: the two frames' names (distinct).
        offset: s_ab0 [m], shape (3,); `from_configuration` takes it from a configuration.
    """

    #: The prefix of this task's components in a `StackedTask`.
    name = "relative_position"
    component_names = ("position_x", "position_y", "position_z")

    def __init__(self, robot: RobotModel, frame_a: str, frame_b: str, offset: np.ndarray) -> None:
        if frame_a == frame_b:
            raise ValueError(f"a relative task needs two distinct frames, got '{frame_a}' twice")
        offset = np.array(offset, dtype=float)
        if offset.shape != (3,) or not np.all(np.isfinite(offset)):
            raise ValueError(f"offset must be 3 finite numbers [m], got {offset.tolist()}")
        self.frame_a, self.frame_b = frame_a, frame_b
        self.frame_a_id, self.frame_b_id = robot.frame_id(frame_a), robot.frame_id(frame_b)
        self.offset = offset
        self.offset.setflags(write=False)
        self._offset = offset.tolist()
        self._feedforward = np.zeros(3)

    @classmethod
    def from_configuration(
        cls, robot: RobotModel, frame_a: str, frame_b: str, q: np.ndarray | None = None
    ) -> RelativePositionTask:
        """The task that holds the offset s_a(q) - s_b(q) of configuration q (default the robot's
        initial positions): the notes' s_ED0, taken at the start."""
        kinematics = Kinematics(robot)
        kinematics.update(robot.initial_positions if q is None else q)
        offset = relative_position(kinematics, robot.frame_id(frame_a), robot.frame_id(frame_b))
        return cls(robot, frame_a, frame_b, offset)

    def evaluate(self, kinematics: Kinematics, reference: PoseReference) -> TaskEvaluation:
        # three-vectors in plain floats: numpy's per-call cost dwarfs the arithmetic here
        s_a = kinematics.placement(self.frame_a_id).translation.tolist()
        s_b = kinematics.placement(self.frame_b_id).translation.tolist()
        value = np.array([a - b - offset for a, b, offset in zip(s_a, s_b, self._offset, strict=True)])
        jacobian = kinematics.jacobian(self.frame_a_id)[:3] - kinematics.jacobian(self.frame_b_id)[:3]
        return TaskEvaluation(value, jacobian, self._feedforward.copy())

    def __repr__(self) -> str:
        return (
            f"RelativePositionTask(frame_a={self.frame_a!r}, frame_b={self.frame_b!r}, offset={self.offset.tolist()})"
        )


def relative_position(kinematics: Kinematics, frame_a_id: int, frame_b_id: int) -> np.ndarray:
    """s_a - s_b [m], world coordinates, at the configuration `kinematics` was updated at."""
    return kinematics.placement(frame_a_id).translation - kinematics.placement(frame_b_id).translation
