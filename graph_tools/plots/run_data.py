"""A recorded run read from a rosbag2 bag (rosbags, Jazzy message types, no ROS needed):
the task error r(t), the commands u(t), joint_states, the URDF, the reference and the
target poses, each as arrays timed in seconds from the run's start (the first task_error
or command message; bag timestamps, i.e. receive times; with use_sim_time, the sim's clock).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from control_core.references.pose_reference import PoseReference
from graph_tools.recording.bags import open_bag
from ros_adapters.messages import MessageRejected, MissingJoints, joint_indices, reference_samples, time_ns

TASK_ERROR, COMMANDS = "task_error", "velocity_commands"
JOINT_STATES, DESCRIPTION, REFERENCE, TARGET_POSE = "joint_states", "robot_description", "reference", "target_pose"
#: The wrist sensor's reading (in its frame) and force control's f_ref (in header.frame_id's axes).
WRENCH, WRENCH_REFERENCE = "wrench", "wrench_reference"
WRENCH_STAMPED = "geometry_msgs/msg/WrenchStamped"
#: The command topics plot_run knows, in order of preference, with the unit of their values.
COMMAND_TOPICS = {"velocity_commands": "rad/s", "position_commands": "rad", "effort_commands": "N m"}
FLOAT_ARRAY = "std_msgs/msg/Float64MultiArray"
MESSAGE_TYPES = {
    JOINT_STATES: "sensor_msgs/msg/JointState",
    DESCRIPTION: "std_msgs/msg/String",
    REFERENCE: "trajectory_msgs/msg/MultiDOFJointTrajectory",
    TARGET_POSE: "geometry_msgs/msg/PoseStamped",
    WRENCH: WRENCH_STAMPED,
    WRENCH_REFERENCE: WRENCH_STAMPED,
}
#: Limits beyond this are pinocchio's "unbounded" (continuous joints): not drawn.
UNBOUNDED = 1e10


class PlotRunError(Exception):
    """A bag that cannot be plotted; the text is the one-line reason."""


@dataclass
class Series:
    """Samples of one topic: times [s from the run's start], rows, names."""

    times: np.ndarray
    values: np.ndarray  # (samples, components), NaN where a message was shorter
    names: list[str] = field(default_factory=list)

    @property
    def count(self) -> int:
        return len(self.times)


@dataclass
class JointSeries:
    """joint_states, one sample per distinct header stamp (the sim repeats its state while idle)."""

    times: np.ndarray  # bag time of each sample's first message [s from the run's start]
    stamps: np.ndarray  # header stamps [s], for derivatives
    positions: np.ndarray  # (samples, joints)
    velocities: np.ndarray | None  # (samples, joints), None when the messages had none
    names: list[str]

    def positions_in(self, joint_names: list[str]) -> np.ndarray:
        """q (samples, len(joint_names)) in that joint order; MissingJoints if joint_states lacks any."""
        return self.positions[:, joint_indices(self.names, joint_names, "joint_states")]


@dataclass
class WrenchSeries:
    """WrenchStamped samples: times [s from the run's start], header stamps [s], the wrenches
    (samples, 6) [fx, fy, fz, mx, my, mz] [N, N m] in the axes of each sample's frame_id."""

    times: np.ndarray
    stamps: np.ndarray
    values: np.ndarray
    frames: list[str]

    @property
    def count(self) -> int:
        return len(self.times)


@dataclass
class Run:
    """What plot_run read from a bag."""

    errors: Series | None = None
    commands: Series | None = None
    command_topic: str = COMMANDS
    joints: JointSeries | None = None
    urdf: str | None = None
    reference_path: np.ndarray | None = None  # (samples, 3) [m]
    reference_stamps: np.ndarray | None = None  # header stamp + time_from_start of each sample [s]
    reference_rotations: np.ndarray | None = None  # (samples, 3, 3): R_d of each sample
    target_positions: np.ndarray | None = None  # (samples, 3) [m]
    wrench: WrenchSeries | None = None  # the sensor's reading, in its frame
    wrench_reference: WrenchSeries | None = None  # f_ref, in header.frame_id's axes (empty: the base frame)
    counts: dict[str, int] = field(default_factory=dict)  # topic name: messages
    notes: list[str] = field(default_factory=list)  # what is missing or could not be used


def _rows(rows: list[list[float]]) -> np.ndarray:
    width = max((len(row) for row in rows), default=0)
    array = np.full((len(rows), width), np.nan)
    for index, row in enumerate(rows):
        array[index, : len(row)] = row
    return array


def _position(translation) -> list[float]:
    return [translation.x, translation.y, translation.z]


def read_bag(bag_path: str | Path) -> Run:
    """Every topic plot_run uses, timed from the first task_error or command message."""
    path = Path(bag_path)
    if not path.exists():
        raise PlotRunError(f"{path} does not exist")
    run = Run()
    with open_bag(path) as reader:
        by_name: dict[str, list] = {}
        for connection in reader.connections:
            by_name.setdefault(connection.topic.rsplit("/", 1)[-1], []).append(connection)
            name = connection.topic.rsplit("/", 1)[-1]
            run.counts[name] = run.counts.get(name, 0) + connection.msgcount
        recorded = [topic for topic in COMMAND_TOPICS if topic in by_name]
        run.command_topic = recorded[0] if recorded else COMMANDS
        if len(recorded) > 1:
            run.notes.append(f"several command topics ({', '.join(recorded)}): {run.command_topic} drawn")
        wanted = {}
        for name in (TASK_ERROR, run.command_topic, *MESSAGE_TYPES):
            connections = by_name.get(name, [])
            topics = sorted({c.topic for c in connections})
            if len(topics) > 1:
                raise PlotRunError(f"{path} has several {name} topics: {', '.join(topics)}")
            expected = MESSAGE_TYPES.get(name, FLOAT_ARRAY)
            for connection in connections:
                if connection.msgtype != expected:
                    raise PlotRunError(f"{connection.topic} is {connection.msgtype}, not {expected}")
                wanted[connection.id] = name
        if not any(by_name.get(name) for name in (TASK_ERROR, run.command_topic, JOINT_STATES)):
            raise PlotRunError(f"{path} has no {TASK_ERROR}, {COMMANDS} or {JOINT_STATES} messages")
        stamps: dict[str, list[int]] = {TASK_ERROR: [], run.command_topic: [], JOINT_STATES: []}
        rows: dict[str, list[list[float]]] = {TASK_ERROR: [], run.command_topic: []}
        labels = ""
        states: dict[int, tuple[int, object]] = {}  # header stamp: (bag time, message), first of each stamp
        references: list[tuple[int, PoseReference]] = []
        targets: list[list[float]] = []
        wrenches: dict[str, list[tuple[int, object]]] = {WRENCH: [], WRENCH_REFERENCE: []}
        selected = [c for c in reader.connections if c.id in wanted]
        for connection, stamp, data in reader.messages(selected):
            topic = wanted[connection.id]
            message = reader.deserialize(data, connection.msgtype)
            if topic in rows:
                stamps[topic].append(stamp)
                rows[topic].append(list(message.data))
                if topic == TASK_ERROR and message.layout.dim:
                    labels = message.layout.dim[0].label
            elif topic == JOINT_STATES:
                stamps[JOINT_STATES].append(stamp)
                states.setdefault(time_ns(message.header.stamp) or stamp, (stamp, message))
            elif topic == DESCRIPTION:
                run.urdf = message.data
            elif topic == REFERENCE:
                references += _reference_samples(message, run.notes)
            elif topic == TARGET_POSE:
                targets.append(_position(message.pose.position))
            elif topic in wrenches:
                wrenches[topic].append((stamp, message))
    times = [s[0] for topic, s in stamps.items() if s and topic != JOINT_STATES] or [min(stamps[JOINT_STATES])]
    start = min(times)
    for topic in rows:
        if stamps[topic]:
            values = _rows(rows[topic])
            series = Series((np.asarray(stamps[topic], dtype=np.int64) - start) * 1e-9, values)
            if topic == TASK_ERROR:
                width = values.shape[1]
                names = labels.split(",") if labels else []
                series.names = names if len(names) == width else [f"r_{i + 1}" for i in range(width)]
                run.errors = series
            else:
                series.names = [f"u_{i + 1}" for i in range(values.shape[1])]
                run.commands = series
    if states:
        run.joints = _joint_series(states, start, run.notes)
        if run.joints.times[0] < 0 and (run.errors is not None or run.commands is not None):
            run.joints = _from_start(run.joints)
    if references:
        references.sort(key=lambda sample: sample[0])
        run.reference_path = np.array([sample.position for _, sample in references])
        run.reference_stamps = np.array([stamp for stamp, _ in references], dtype=np.int64) * 1e-9
        run.reference_rotations = np.array([sample.rotation for _, sample in references])
    if targets:
        run.target_positions = np.array(targets)
    if wrenches[WRENCH]:
        run.wrench = _wrench_series(wrenches[WRENCH], start)
    if wrenches[WRENCH_REFERENCE]:
        run.wrench_reference = _wrench_series(wrenches[WRENCH_REFERENCE], start)
    missing = []
    for name, what in (
        (TASK_ERROR, "no r(t): the task and overview r panels are empty"),
        (run.command_topic, "no u(t)"),
        (JOINT_STATES, "no q(t), joint speed, jerk or end-effector path"),
        (DESCRIPTION, "no joint limits or end-effector path"),
    ):
        if not run.counts.get(name):
            missing.append(f"{name} ({what})")
    if not run.counts.get(REFERENCE) and not run.counts.get(TARGET_POSE):
        missing.append(f"{REFERENCE} and {TARGET_POSE} (no reference path)")
    run.notes[:0] = missing
    return run


def _wrench_series(samples: list[tuple[int, object]], start: int) -> WrenchSeries:
    def vector(wrench) -> list[float]:
        force, torque = wrench.force, wrench.torque
        return [force.x, force.y, force.z, torque.x, torque.y, torque.z]

    return WrenchSeries(
        times=(np.array([t for t, _ in samples], dtype=np.int64) - start) * 1e-9,
        stamps=np.array([time_ns(m.header.stamp) or t for t, m in samples], dtype=np.int64) * 1e-9,
        values=np.array([vector(m.wrench) for _, m in samples], dtype=float).reshape(len(samples), 6),
        frames=[m.header.frame_id for _, m in samples],
    )


def forces_in_base(wrenches: WrenchSeries, joints: JointSeries, robot, by_stamp: bool) -> tuple[np.ndarray, np.ndarray]:
    """Each sample's force in the base frame, f_base = R_F(q) f_F, and its frame's origin o_F(q) [m]
    (samples, 3) each: R_F, o_F by forward kinematics of the robot at the joint_states sample
    of the same header stamp (`by_stamp`, the sensor's reading is stamped like joint_states) or
    else the last one received at or before it; an empty frame_id is the base frame.

    Raises:
        MissingJoints: joint_states lacks a joint of the robot.
        ValueError: a frame_id that is not a frame of the robot.
    """
    from control_core.model.robot_model import Kinematics

    positions = joints.positions_in(robot.joint_names)
    sample_times, joint_times = (wrenches.stamps, joints.stamps) if by_stamp else (wrenches.times, joints.times)
    # the last joint sample at or before each wrench (1 ns of slack for the float stamps)
    rows = np.clip(np.searchsorted(joint_times, sample_times + 1e-9, side="right") - 1, 0, len(joint_times) - 1)
    kinematics = Kinematics(robot)
    forces, origins = np.empty((wrenches.count, 3)), np.empty((wrenches.count, 3))
    for index, (row, frame) in enumerate(zip(rows, wrenches.frames, strict=True)):
        kinematics.update(positions[row])
        placement = kinematics.placement(robot.frame_id(frame or robot.base_frame))
        forces[index] = placement.rotation @ wrenches.values[index, :3]
        origins[index] = placement.translation
    return forces, origins


@dataclass
class Forces:
    """What plot_run draws of force: f [N] (samples, 3) in `frame`'s axes, measured (`wrench`)
    and desired (`wrench_reference`), None when not recorded (or not expressible in `frame`)."""

    frame: str
    times: np.ndarray | None = None
    measured: np.ndarray | None = None
    reference_times: np.ndarray | None = None
    reference: np.ndarray | None = None


def forces(run: Run, robot, notes: list[str]) -> Forces:
    """The run's forces in the robot's base frame (`forces_in_base`) when the bag has the URDF and
    joint_states; else each as recorded, in the sensor frame (the reading's frame_id) and the
    reference only if it is in that frame too; what could not be used goes to `notes`."""
    measured, reference = run.wrench, run.wrench_reference
    if robot is not None and run.joints is not None:
        try:
            result = Forces(robot.base_frame)
            if measured is not None:
                result.times, result.measured = measured.times, forces_in_base(measured, run.joints, robot, True)[0]
            if reference is not None:
                result.reference_times = reference.times
                result.reference = forces_in_base(reference, run.joints, robot, False)[0]
            return result
        except (MissingJoints, ValueError) as error:
            notes.append(f"forces in the base frame ({' '.join(str(error).split())}): drawn as recorded")
    frames = sorted({*(measured.frames if measured else []), *(reference.frames if reference else [])})
    result = Forces(frames[0] if len(frames) == 1 else (measured.frames[0] if measured else frames[0]))
    if measured is not None:
        result.times, result.measured = measured.times, measured.values[:, :3]
    if reference is not None:
        if set(reference.frames) == {result.frame}:
            result.reference_times, result.reference = reference.times, reference.values[:, :3]
        else:
            notes.append(f"{WRENCH_REFERENCE} in the base frame (no robot_description or joint_states to express it)")
    return result


def _reference_samples(message, notes: list[str]) -> list[tuple[int, PoseReference]]:
    try:
        return reference_samples(message)
    except MessageRejected as error:
        notes.append(f"a reference message ({error})")
        return []


def _joint_series(states: dict[int, tuple[int, object]], start: int, notes: list[str]) -> JointSeries:
    ordered = [states[stamp] for stamp in sorted(states)]
    names = list(ordered[0][1].name)
    keep = [(t, m) for t, m in ordered if list(m.name) == names and len(m.position) == len(names)]
    if len(keep) < len(ordered):
        notes.append(f"{len(ordered) - len(keep)} joint_states with other joints than the first (ignored)")
    velocities = None
    if all(len(m.velocity) == len(names) for _, m in keep):
        velocities = np.array([m.velocity for _, m in keep], dtype=float).reshape(len(keep), len(names))
    return JointSeries(
        times=(np.array([t for t, _ in keep], dtype=np.int64) - start) * 1e-9,
        stamps=np.array([time_ns(m.header.stamp) or t for t, m in keep], dtype=np.int64) * 1e-9,
        positions=np.array([m.position for _, m in keep], dtype=float).reshape(len(keep), len(names)),
        velocities=velocities,
        names=names,
    )


def _from_start(joints: JointSeries) -> JointSeries:
    """The samples from the last one before the loop's first message (the sim's state while
    it idled before the controller came is not the run)."""
    first = int(np.flatnonzero(joints.times <= 0)[-1])
    return JointSeries(
        times=joints.times[first:],
        stamps=joints.stamps[first:],
        positions=joints.positions[first:],
        velocities=joints.velocities[first:] if joints.velocities is not None else None,
        names=joints.names,
    )
