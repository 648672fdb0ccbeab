"""Task functions r(q, t) with their Jacobians and feedforwards, one class per task."""

from control_core.tasks.joint_task import JointTask
from control_core.tasks.midpoint_task import MidpointTask
from control_core.tasks.pose_task import PoseTask
from control_core.tasks.relative_position_task import RelativePositionTask
from control_core.tasks.stacked_task import StackedTask
from control_core.tasks.task import Task, TaskEvaluation

__all__ = ["JointTask", "MidpointTask", "PoseTask", "RelativePositionTask", "StackedTask", "Task", "TaskEvaluation"]
