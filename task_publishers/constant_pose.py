"""constant_pose_publisher: a constant pose, absolute or an offset from the start pose.

Absolute: H_d = Trans(position) Rot(orientation_rpy). Relative to the start
(relative_to_start): H_d = Trans(position) H_e(q_0) Rot(orientation_rpy), H_e(q_0) the
end-effector pose in the first joint_states received; Example 1 of the notes is
position [-0.3, 0.2, -0.3] relative to the start.
"""

from __future__ import annotations

from typing import Any

import pinocchio as pin
from sensor_msgs.msg import JointState

from control_core.model.robot_model import Kinematics, RobotModelError
from control_core.references.trajectories import ConstantPose, offset_pose
from ros_adapters.joint_order import JointOrder
from ros_adapters.messages import MessageRejected
from ros_adapters.node_support import load_robot, run_node
from task_publishers.parameters import CONSTANT_POSE, CONSTANT_POSE_PARAMETERS
from task_publishers.reference_publisher import ReferencePublisherNode, vector


class ConstantPosePublisherNode(ReferencePublisherNode):
    def __init__(self, **kwargs: Any) -> None:
        self.start_subscription = None
        super().__init__("constant_pose_publisher", CONSTANT_POSE_PARAMETERS, **kwargs)
        if self.parameter_values["relative_to_start"]:
            self.robot = load_robot(self.parameter_values)
            self.joint_order = JointOrder(self.robot.joint_names)
            self.start_subscription = self.create_subscription(JointState, "joint_states", self.on_start_state, 10)

    def configure(self, values: dict[str, Any]) -> None:
        position = vector(values["position"], "position")
        rpy = vector(values["orientation_rpy"], "orientation_rpy")
        self.position, self.rpy = position, rpy
        if not values["relative_to_start"]:
            self.trajectory = ConstantPose(position, pin.rpy.rpyToMatrix(rpy))
        elif self.trajectory is not None:
            self.trajectory = offset_pose(self.start_pose, position, rpy)

    def on_start_state(self, message: JointState) -> None:
        if self.trajectory is not None:
            return  # states already queued when the subscription was destroyed
        try:
            q = self.joint_order.positions(message)
            frame = self.parameter_values["end_effector_frame"] or self.robot.default_end_effector
            kinematics = Kinematics(self.robot)
            kinematics.update(q)
            self.start_pose = kinematics.pose(self.robot.frame_id(frame))
        except (MessageRejected, RobotModelError) as error:
            self.refusal_warnings.warning(f"cannot take the start pose: {error}")
            return
        self.destroy_subscription(self.start_subscription)
        self.trajectory = offset_pose(self.start_pose, self.position, self.rpy)
        self.get_logger().info(f"start pose at {self.start_pose.position.tolist()}; target {self.trajectory!r}")
        self.publish_pending()


def main(args: list[str] | None = None) -> int:
    return run_node(ConstantPosePublisherNode, args, CONSTANT_POSE)


if __name__ == "__main__":
    raise SystemExit(main())
