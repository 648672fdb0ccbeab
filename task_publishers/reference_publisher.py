"""The shell every reference stream shares: it samples a core `Trajectory` and publishes
`reference` (trajectory_msgs/MultiDOFJointTrajectory; each point: pose, twist, acceleration).

With use_sim_time it publishes the sample for every `/clock` tick, stamped at the tick,
so a lockstep graph gets the reference for each state's own time. In wall time it
publishes one sample at `publish_rate`. The trajectory's time starts at the first sample
published.

`points_per_message` N > 1 (sim time only) sends N ticks' samples in one message: at a tick
t that no earlier message covers, the samples at t, t + dt, ..., t + (N-1) dt with
time_from_start 0, dt, ..., the header stamped t; the ticks it covers publish nothing. dt
is the spacing of the last two distinct `/clock` ticks, so it always is the sim's own step
and needs no parameter of its own; until two ticks have come (the first tick) a message
holds one sample. Each sample is the one a one-point message for its tick would carry (the
same `trajectory.sample(t)` call; its time in integer ns, t + k dt, is that tick's stamp
when the ticks are evenly spaced, as the lockstep sim's k dt_ns are). A tick that is not
where the message said (uneven ticks, time going back) starts a new message, and a repeated
tick (the lockstep sim resending its state) is answered again, for subscribers that came
late, so nothing waits on a sample that was never sent. A live parameter change (a new
trajectory) starts a new message at the next tick, whose samples replace the ones sent
before (the controller keeps the last sample of each time; it may already have used that
tick's earlier one). In wall time N is ignored: timer ticks are not evenly spaced, and the
controller takes the latest sample anyway.

The reference goes out as the CDR bytes rclpy would send for its message
(ros_adapters.codecs), and `/clock` comes in on a raw subscription: no message objects per tick.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory

from control_core.references.pose_reference import PoseReference
from control_core.references.trajectories import Trajectory, rotation_with_z_along
from control_core.time import seconds
from ros_adapters.codecs import CodecError, Stamp, TrajectoryEncoder, TrajectoryLayout, decode_clock_ns
from ros_adapters.codecs.trajectories import MultiDOFPointsEncoder
from ros_adapters.messages import ReferencePointValues
from ros_adapters.node_support import OK, WARN, ConfiguredNode, Diagnostics, ParameterSpec, wire_bytes
from ros_adapters.sim_time import SimTime
from task_publishers.parameters import COMMON_PARAMETERS


def fixed_rotation(values: dict[str, Any]) -> np.ndarray:
    """The constant R_d of the planar curves (task_publishers.parameters): the world z axis turned onto fixed_axis."""
    return rotation_with_z_along(vector(values["fixed_axis"], "fixed_axis"))


def timed_waypoints(times: list[float], columns: dict[str, Sequence[Any]], note: str = "") -> list[tuple[Any, ...]]:
    """(t_k, one row of each column) per waypoint; a column whose count is not the times' is a
    ValueError naming every count (and `note`)."""
    counts = [len(times)] + [len(rows) for rows in columns.values()]
    if any(count != counts[0] for count in counts):
        names = ["times", *columns]
        raise ValueError(
            f"{_and(names)} must give the same number of waypoints, got {_and([str(c) for c in counts])}{note}"
        )
    return list(zip(times, *columns.values(), strict=True))


def _and(words: list[str]) -> str:
    """a, b and c."""
    return ", ".join(words[:-1]) + " and " + words[-1]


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
    a joint-space stream also overrides `topic`, `message_type` and `encode`."""

    topic = "reference"
    message_type = MultiDOFJointTrajectory

    def __init__(self, name: str, specs: tuple[ParameterSpec, ...], **kwargs: Any) -> None:
        self.trajectory: Trajectory | None = None
        super().__init__(name, COMMON_PARAMETERS + specs, **kwargs)
        self.publisher = self.create_publisher(self.message_type, self.topic, 10)
        self.origin_ns: int | None = None
        self.pending_ns: int | None = None
        self.published = 0
        self.last_tick_ns: int | None = None
        self.tick_period_ns: int | None = None  # the spacing of the last two distinct /clock ticks
        self.covered = range(0)  # the tick times the last message carried (evenly spaced)
        self.covered_trajectory: Trajectory | None = None  # the trajectory it carried them of
        self._encoder: TrajectoryEncoder | None = None
        self._encoder_header: tuple[TrajectoryLayout, tuple[str, ...], str] | None = None
        self._points_encoder: MultiDOFPointsEncoder | None = None
        self._points_header: tuple[tuple[str, ...], str] | None = None
        self._point_values = ReferencePointValues()
        self.sim_time: SimTime | None = None
        if self.get_parameter("use_sim_time").value:
            self.sim_time = SimTime(self)  # the ticks taken once: this subscription sets the node's time too
            self.create_subscription(Clock, "/clock", self.on_clock, 10, raw=True)
        else:
            self.create_timer(1.0 / self.parameter_values["publish_rate"], self.on_timer)
        self.diagnostics = Diagnostics(self, self.report)

    def on_clock(self, message: bytes | Clock) -> None:
        try:
            stamp_ns = decode_clock_ns(wire_bytes(message))
        except CodecError as error:
            self.refuse_input("/clock", str(error))
            return
        if self.sim_time is not None:
            self.sim_time.set(stamp_ns)
        previous, self.last_tick_ns = self.last_tick_ns, stamp_ns
        if previous is not None and stamp_ns > previous:
            self.tick_period_ns = stamp_ns - previous
        if stamp_ns != previous and stamp_ns in self.covered and self.trajectory is self.covered_trajectory:
            return  # a later tick the last message already carried, of the trajectory in use
        self.publish_at(stamp_ns, self.parameter_values["points_per_message"])

    def on_timer(self) -> None:
        self.publish_at(self.get_clock().now().nanoseconds)

    def publish_at(self, stamp_ns: int, points: int = 1) -> None:
        """Publish the samples of `points` ticks from stamp_ns (one while the tick period is unknown)."""
        if self.trajectory is None:
            self.pending_ns = stamp_ns
            return
        if self.origin_ns is None:
            self.origin_ns = stamp_ns
        period = self.tick_period_ns
        offsets = range(0, points * period, period) if period and points > 1 else range(1)
        sample, start = self.trajectory.sample, stamp_ns - self.origin_ns
        self.publisher.publish(self.encode([(offset, sample(seconds(start + offset))) for offset in offsets], stamp_ns))
        self.covered = range(stamp_ns, stamp_ns + offsets[-1] + 1, offsets.step)
        self.covered_trajectory = self.trajectory
        self.published += 1

    def encode(self, samples: list[tuple[int, PoseReference]], stamp_ns: int) -> bytes:
        """The bytes of `reference_points_message(samples, stamp_ns, frame_id, end_effector_frame)`:
        samples (time_from_start [ns], sample) after stamp_ns."""
        values = self.parameter_values
        frame = values["end_effector_frame"]
        header = ((frame,) if frame else (), values["frame_id"])
        if header != self._points_header:  # a live parameter change gives a new header: laid out again
            self._points_encoder, self._points_header = MultiDOFPointsEncoder(*header), header
        point_values = self._point_values
        return self._points_encoder.encode(
            Stamp.from_ns(stamp_ns), [(point_values(sample), Stamp.from_ns(offset)) for offset, sample in samples]
        )

    def encoder(self, layout: TrajectoryLayout, joint_names: list[str], frame_id: str) -> TrajectoryEncoder:
        """The encoder of this header, made again when a live parameter change gives a new one."""
        header = (layout, tuple(joint_names), frame_id)
        if header != self._encoder_header:
            self._encoder, self._encoder_header = TrajectoryEncoder(layout, joint_names, frame_id), header
        return self._encoder

    def publish_pending(self) -> None:
        """Publish the sample a tick asked for before the trajectory was known."""
        if self.pending_ns is not None:
            stamp, self.pending_ns = self.pending_ns, None
            sim_time = self.get_parameter("use_sim_time").value
            self.publish_at(stamp, self.parameter_values["points_per_message"] if sim_time else 1)

    def report(self) -> tuple[int, str, dict[str, Any]]:
        values = {
            "trajectory": repr(self.trajectory),
            "published": self.published,
            "rejected_clock_ticks": self.rejected.get("/clock", 0),  # bytes on /clock that are no Clock
            "last_rejection": self.last_rejection,
        }
        if self.trajectory is None:
            return WARN, "waiting for what the trajectory needs", values
        return OK, "publishing", values
