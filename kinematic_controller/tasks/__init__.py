"""Task functions r(q, t) with their Jacobians and feedforwards, one class per task."""

from kinematic_controller.tasks.joint_task import JointTask
from kinematic_controller.tasks.pose_task import PoseTask
from kinematic_controller.tasks.task import Task, TaskEvaluation

__all__ = ["JointTask", "PoseTask", "Task", "TaskEvaluation"]
