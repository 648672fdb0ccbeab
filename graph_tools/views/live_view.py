"""live_view: the robot, its target frame and the paths in the browser, live.

Subscribes `joint_states` (the robot's pose), `reference` (the target frame H_d and the
reference path), `target_pose` (a constant target) and `joint_trajectory` (`trajectory_topic`:
path_planner's plans, drawn as their tool path by FK of their points, the latest replacing the
one before), and draws them in a meshcat scene
(graph_tools.views.scene) at most `rate` times per wall second. It starts meshcat's server
on 127.0.0.1 (graph_tools.views.meshcat_server) and logs the page to open,
http://127.0.0.1:7000/static/ (the next free port if that one is taken); with `zmq_url` it
draws on a server already running instead, and with `serve:=false` it keeps the scene
without a server (tests). The robot comes from the same parameters as the other nodes'.

    live_view --ros-args -p robot:=kuka_kr5
    live_view --ros-args -p robot:=two_link_planar -p world:=two_link_notes   # and path_planner's plans
"""

from __future__ import annotations

from typing import Any

import numpy as np
import rclpy.clock
from geometry_msgs.msg import PoseStamped, WrenchStamped
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

from control_core.model.robot_model import Kinematics
from control_core.references.pose_reference import PoseReference
from control_core.world.description import WorldError, world_named
from graph_tools.views import meshcat_server
from graph_tools.views.parameters import LIVE_VIEW, LIVE_VIEW_PARAMETERS
from graph_tools.views.scene import RobotScene, SceneRecorder
from ros_adapters.joint_order import JointOrder
from ros_adapters.messages import (
    MessageRejected,
    joint_reference_samples,
    pose_reference,
    reference_samples,
    wrench_vectors,
)
from ros_adapters.node_support import (
    OK,
    WARN,
    ConfiguredNode,
    Diagnostics,
    load_robot,
    run_node,
)


class LiveViewNode(ConfiguredNode):
    """joint_states, reference and target_pose into a meshcat scene, at a bounded rate."""

    def __init__(self, **kwargs: Any) -> None:
        self.window = None
        super().__init__("live_view", LIVE_VIEW_PARAMETERS, **kwargs)
        values = self.parameter_values
        if values["zmq_url"]:
            self.window = meshcat_server.connect(values["zmq_url"])
        elif values["serve"]:
            self.window = meshcat_server.start()
        self.scene = RobotScene(
            self.robot,
            SceneRecorder(forward_to=self.window),
            self.end_effector_frame,
            values["path_length"],
            world=self.world,
        )
        self.joint_order = JointOrder(self.robot.joint_names)
        self.pending_positions: np.ndarray | None = None
        self.pending_targets: list[PoseReference] = []
        self.pending_plan: np.ndarray | None = None  # (points, n) of the latest planned trajectory
        self.states = self.updates = self.plans = 0
        self.rejected = {"joint_states": 0, "reference": 0, "target_pose": 0, "wrench": 0, "joint_trajectory": 0}
        self.create_subscription(JointState, "joint_states", self.on_joint_states, 1)
        self.create_subscription(MultiDOFJointTrajectory, "reference", self.on_reference, 10)
        self.create_subscription(PoseStamped, "target_pose", self.on_target_pose, 10)
        self.create_subscription(WrenchStamped, "wrench", self.on_wrench, 1)
        self.create_subscription(JointTrajectory, values["trajectory_topic"], self.on_planned_trajectory, 10)
        self.kinematics = Kinematics(self.robot)
        self.shown_positions: np.ndarray | None = None
        self.pending_wrench: tuple[int, np.ndarray] | None = None
        self.timer = self.create_timer(1.0 / values["rate"], self.update, clock=rclpy.clock.Clock())
        self.diagnostics = Diagnostics(self, self.report)
        if self.url:
            self.get_logger().info(f"live view of {self.robot.name}: open {self.url}")

    @property
    def url(self) -> str | None:
        """The page to open, None without a server."""
        return self.scene.recorder.web_url

    def configure(self, values: dict[str, Any]) -> None:
        if not hasattr(self, "robot"):
            robot = load_robot(values)
            end_effector_frame = values["end_effector_frame"] or robot.default_end_effector
            try:
                robot.frame_id(end_effector_frame)
            except ValueError as error:
                raise ValueError(f"end_effector_frame: {error}") from error
            if values["path_length"] < 2:
                raise ValueError(f"path_length must be at least 2, got {values['path_length']}")
            try:
                world = world_named(values["world"])
            except WorldError as error:
                raise ValueError(f"world: {error}") from error
            self.robot, self.end_effector_frame, self.world = robot, end_effector_frame, world
            self.force_scale = values["force_scale"]

    def on_joint_states(self, message: JointState) -> None:
        try:
            self.pending_positions = self.joint_order.positions(message)
        except MessageRejected as error:
            self.refuse_input("joint_states", str(error))
            return
        self.states += 1

    def on_reference(self, message: MultiDOFJointTrajectory) -> None:
        try:
            self.pending_targets += [sample for _, sample in reference_samples(message)]
        except MessageRejected as error:
            self.refuse_input("reference", str(error))

    def on_target_pose(self, message: PoseStamped) -> None:
        try:
            self.pending_targets.append(pose_reference(message.pose))
        except MessageRejected as error:
            self.refuse_input("target_pose", str(error))

    def on_wrench(self, message: WrenchStamped) -> None:
        """The wrist sensor's reading: its force, drawn from the sensor frame's origin."""
        try:
            if message.header.frame_id not in self.robot.frame_names:
                raise MessageRejected(f"frame_id '{message.header.frame_id}' is not a frame of {self.robot.name}")
            force, _ = wrench_vectors(message.wrench)
        except MessageRejected as error:
            self.refuse_input("wrench", str(error))
            return
        self.pending_wrench = (self.robot.frame_id(message.header.frame_id), force)

    def on_planned_trajectory(self, message: JointTrajectory) -> None:
        try:
            samples = joint_reference_samples(message, self.robot.joint_names)
        except MessageRejected as error:
            self.refuse_input("joint_trajectory", str(error))
            return
        self.pending_plan = np.array([sample.positions for _, sample in samples])

    def update(self) -> None:
        """Draw what came since the last update: the newest q, every target sample's position, the
        newest measured force (at the newest q), the latest plan."""
        idle = self.pending_positions is None and not self.pending_targets and self.pending_wrench is None
        if idle and self.pending_plan is None:
            return
        if self.pending_plan is not None:
            self.scene.draw_planned_path(self.pending_plan)
            self.pending_plan = None
            self.plans += 1
        if self.pending_positions is not None:
            self.scene.show(self.pending_positions, trace=True)
            self.shown_positions = self.pending_positions
            self.pending_positions = None
        if self.pending_wrench is not None and self.shown_positions is not None:
            frame, force = self.pending_wrench
            self.kinematics.update(self.shown_positions)
            placement = self.kinematics.placement(frame)
            self.scene.show_force(placement.translation, placement.rotation @ force, self.force_scale)
            self.pending_wrench = None
        if self.pending_targets:
            *passed, newest = self.pending_targets
            for target in passed:
                self.scene.add_reference_point(target.position)
            self.scene.show_target(newest.rotation, newest.position, trace=True)
            self.pending_targets = []
        self.scene.draw_paths()
        self.updates += 1

    def report(self) -> tuple[int, str, dict[str, Any]]:
        values = {
            "url": self.url or "(no server)",
            "joint_states": self.states,
            "updates": self.updates,
            "planned_trajectories": self.plans,
            **{f"rejected_{topic}": count for topic, count in self.rejected.items()},
            "last_rejection": self.last_rejection,
        }
        if not self.states:
            return WARN, "waiting for joint_states", values
        return OK, "showing", values

    def destroy_node(self) -> None:
        meshcat_server.stop(self.window)
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    return run_node(LiveViewNode, args, LIVE_VIEW)


if __name__ == "__main__":
    raise SystemExit(main())
