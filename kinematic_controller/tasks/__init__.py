"""Task functions r(q, t) with their Jacobians and feedforwards, one class per task."""

from kinematic_controller.tasks.joint_task import JointTask
from kinematic_controller.tasks.midpoint_task import MidpointTask
from kinematic_controller.tasks.pose_task import PoseTask
from kinematic_controller.tasks.relative_position_task import RelativePositionTask
from kinematic_controller.tasks.stacked_task import StackedTask
from kinematic_controller.tasks.task import Task, TaskEvaluation

__all__ = ["JointTask", "MidpointTask", "PoseTask", "RelativePositionTask", "StackedTask", "Task", "TaskEvaluation"]
