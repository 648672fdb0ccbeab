"""joint_trajectory_publisher: joint configurations at given times joined by minimum-jerk segments.

Publishes `joint_reference` (trajectory_msgs/JointTrajectory, one point: q_d, dq_d/dt,
d2q_d/dt2, stamped on the clock in use; with `points_per_message` several ticks' points, as
the pose streams) for the controller's joint task (task:=joint).
`times` [s] are strictly increasing, `positions` holds n values per waypoint in the robot's
joint order; the last configuration is held after the end.
"""

from __future__ import annotations

from typing import Any

from trajectory_msgs.msg import JointTrajectory

from control_core.references.joint_reference import JointReference
from control_core.references.trajectories import JointTrajectory as JointTrajectoryCurve
from ros_adapters.codecs import JOINT, Stamp
from ros_adapters.messages import joint_point_numbers
from ros_adapters.node_support import load_robot, run_node
from task_publishers.parameters import JOINT_TRAJECTORY, JOINT_TRAJECTORY_PARAMETERS
from task_publishers.reference_publisher import ReferencePublisherNode, timed_waypoints, vectors


class JointTrajectoryPublisherNode(ReferencePublisherNode):
    """The same timing as the pose streams; only the message differs."""

    topic = "joint_reference"
    message_type = JointTrajectory

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("joint_trajectory_publisher", JOINT_TRAJECTORY_PARAMETERS, **kwargs)

    def configure(self, values: dict[str, Any]) -> None:
        robot = self.robot if hasattr(self, "robot") else load_robot(values)
        configurations = vectors(values["positions"], "positions", robot.nq)
        note = f" (positions holds {robot.nq} values per waypoint)"
        trajectory = JointTrajectoryCurve(timed_waypoints(values["times"], {"positions": configurations}, note))
        self.robot, self.trajectory = robot, trajectory

    def encode(self, samples: list[tuple[int, JointReference]], stamp_ns: int) -> bytes:
        """The bytes of `joint_reference_points_message(samples, stamp_ns, the robot's joint names)`."""
        encoder = self.encoder(JOINT, self.robot.joint_names, "")
        return encoder.encode(Stamp.from_ns(stamp_ns), [joint_point_numbers(s, offset) for offset, s in samples])


def main(args: list[str] | None = None) -> int:
    return run_node(JointTrajectoryPublisherNode, args, JOINT_TRAJECTORY)


if __name__ == "__main__":
    raise SystemExit(main())
