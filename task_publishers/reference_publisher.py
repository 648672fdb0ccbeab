"""The shell every reference stream shares: it samples a core `Trajectory` and publishes
`reference` (trajectory_msgs/MultiDOFJointTrajectory, one point: pose, twist, acceleration).

With use_sim_time it publishes one sample for every `/clock` tick, stamped at the tick,
so a lockstep graph gets the reference for each state's own time. In wall time it
publishes at `publish_rate`. The trajectory's time starts at the first sample published.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory

from kinematic_control.messages import reference_message, time_ns
from kinematic_control.node_support import OK, WARN, ConfiguredNode, Diagnostics, ParameterSpec
from kinematic_control.pose_reference import PoseReference
from kinematic_control.time import seconds
from task_publishers.trajectories import Trajectory

COMMON_PARAMETERS = (
    ParameterSpec(
        "end_effector_frame", "", "The frame the reference is for (joint_names); empty: the controller's own."
    ),
    ParameterSpec("frame_id", "base_link", "The world frame the poses are expressed in.", read_only=True),
    ParameterSpec(
        "publish_rate",
        100.0,
        "Samples per second in wall time (with use_sim_time: one per /clock tick).",
        minimum=0.1,
        maximum=10_000.0,
        read_only=True,
    ),
)


def vectors(values: list[float], name: str, size: int = 3) -> np.ndarray:
    """A parameter's flat list as rows of `size` finite numbers, or a ValueError naming it."""
    array = np.asarray(values, dtype=float)
    if array.size == 0 or array.size % size or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite numbers, {size} per entry, got {list(values)}")
    return array.reshape(-1, size)


def vector(values: list[float], name: str, size: int = 3) -> np.ndarray:
    """A parameter of exactly `size` finite numbers."""
    array = np.asarray(values, dtype=float)
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be {size} finite numbers, got {list(values)}")
    return array


class ReferencePublisherNode(ConfiguredNode):
    """Subclasses set `self.trajectory` in `configure` (or later, then call `publish_pending`);
    a joint-space stream also overrides `topic`, `message_type` and `message`."""

    topic = "reference"
    message_type = MultiDOFJointTrajectory

    def __init__(self, name: str, specs: tuple[ParameterSpec, ...], **kwargs: Any) -> None:
        self.trajectory: Trajectory | None = None
        super().__init__(name, COMMON_PARAMETERS + specs, **kwargs)
        self.publisher = self.create_publisher(self.message_type, self.topic, 10)
        self.origin_ns: int | None = None
        self.pending_ns: int | None = None
        self.published = 0
        if self.get_parameter("use_sim_time").value:
            self.create_subscription(Clock, "/clock", self.on_clock, 10)
        else:
            self.create_timer(1.0 / self.parameter_values["publish_rate"], self.on_timer)
        self.diagnostics = Diagnostics(self, self.report)

    def on_clock(self, message: Clock) -> None:
        self.publish_at(time_ns(message.clock))

    def on_timer(self) -> None:
        self.publish_at(self.get_clock().now().nanoseconds)

    def publish_at(self, stamp_ns: int) -> None:
        if self.trajectory is None:
            self.pending_ns = stamp_ns
            return
        if self.origin_ns is None:
            self.origin_ns = stamp_ns
        sample = self.trajectory.sample(seconds(stamp_ns - self.origin_ns))
        self.publisher.publish(self.message(sample, stamp_ns))
        self.published += 1

    def message(self, sample: PoseReference, stamp_ns: int) -> MultiDOFJointTrajectory:
        values = self.parameter_values
        return reference_message(sample, stamp_ns, values["frame_id"], values["end_effector_frame"])

    def publish_pending(self) -> None:
        """Publish the sample a tick asked for before the trajectory was known."""
        if self.pending_ns is not None:
            stamp, self.pending_ns = self.pending_ns, None
            self.publish_at(stamp)

    def report(self) -> tuple[int, str, dict[str, Any]]:
        values = {"trajectory": repr(self.trajectory), "published": self.published}
        if self.trajectory is None:
            return WARN, "waiting for what the trajectory needs", values
        return OK, "publishing", values
