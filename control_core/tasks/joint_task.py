"""The joint-space task r = q - q_d(t) (notes 000, the first task-function candidate r_1)."""

from __future__ import annotations

import numpy as np

from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.joint_reference import JointReference
from control_core.tasks.task import Task, TaskEvaluation


class JointTask(Task):
    """Track a joint trajectory q_d(t):

        r(q, t) = q - q_d(t),   J_r = I_n,   dr/dt = -dq_d/dt

    so the control law gives u = (1 + eps)^{-1} (F(q - q_d) + dq_d/dt). As the notes remark, it
    is a task function only for the task "be at q_d": used for an end-effector pose it
    excludes the other configurations that reach that pose. g = n, one component per joint,
    in the robot's joint order.

    Args:
        robot: the model; its joints must all have one coordinate (nq = nv), as revolute and
            prismatic joints do, so that q - q_d is a velocity-space difference.
    """

    def __init__(self, robot: RobotModel) -> None:
        if robot.model.nq != robot.model.nv:
            raise ValueError(
                f"a joint task needs one coordinate per joint, but {robot.name} has nq = {robot.model.nq} "
                f"and nv = {robot.model.nv} (continuous or free joints)"
            )
        self.robot_name = robot.name
        self._jacobian = np.eye(robot.nq)
        self._jacobian.setflags(write=False)
        self.component_names = tuple(f"joint_{name}" for name in robot.joint_names)

    def evaluate(self, kinematics: Kinematics, reference: JointReference) -> TaskEvaluation:
        """r, J_r and dr/dt at the snapshot's q and the joint reference's time."""
        if not isinstance(reference, JointReference):
            raise TypeError(f"a joint task reads a JointReference, got {type(reference).__name__}")
        if reference.positions.shape != (self.dimension,):
            raise ValueError(
                f"the joint reference has {reference.positions.shape[0]} joints, the task {self.dimension}"
            )
        return TaskEvaluation(kinematics.q - reference.positions, self._jacobian, -reference.velocities)

    def __repr__(self) -> str:
        return f"JointTask(robot={self.robot_name!r}, joints={self.dimension})"
