"""plot_run: the figures of a recorded run, as PNGs, and its summary.

Reads a rosbag2 bag with rosbags (Jazzy message types) and draws the notes' figures. Time
is in seconds from the first task_error or command message (bag timestamps, i.e. receive
times; with use_sim_time, the sim's clock).

`plot_run BAG --output run.png` writes:

- run.png: the overview the demo shows, r(t) per component and u(t) per joint;
- run_task.png: r(t) per component in linear scale and |r_i(t)| in log scale with the
  convergence tolerance 1e-3 (`task_error`);
- run_commands.png: u(t) per joint from whichever *_commands topic was recorded
  (velocity rad/s, position rad, effort N m);
- run_joints.png: q(t) per joint from `joint_states`, one panel per joint, with the joint
  limits of the URDF recorded on `robot_description` (no limit lines without it);
- run_path.png: the end-effector path in 3D, by forward kinematics of the recorded
  joint_states with the URDF's default end effector, against the reference path
  (`reference` positions, and `target_pose` positions) if recorded.

A figure whose topics were not recorded is not written; the summary says what is missing.
The summary: final max|r_i|, settle time, peak |u_i|, peak joint speed max|qdot| (from
joint_states velocities, else from u, else from differences of q), jerk RMS (third
divided difference of q over time, RMS over joints and samples, rad/s^3), message counts.

    plot_run BAG [--output file.png]
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from control_core.references.pose_reference import PoseReference
from graph_tools.recording.bags import BagReadError, open_bag
from ros_adapters.messages import MessageRejected, MissingJoints, joint_indices, reference_samples, time_ns

TASK_ERROR, COMMANDS = "task_error", "velocity_commands"
JOINT_STATES, DESCRIPTION, REFERENCE, TARGET_POSE = "joint_states", "robot_description", "reference", "target_pose"
#: The command topics plot_run knows, in order of preference, with the unit of their values.
COMMAND_TOPICS = {"velocity_commands": "rad/s", "position_commands": "rad", "effort_commands": "N m"}
#: Converged when every |r_i| stays below this (the controller's default convergence_tolerance).
TOLERANCE = 1e-3
FLOAT_ARRAY = "std_msgs/msg/Float64MultiArray"
MESSAGE_TYPES = {
    JOINT_STATES: "sensor_msgs/msg/JointState",
    DESCRIPTION: "std_msgs/msg/String",
    REFERENCE: "trajectory_msgs/msg/MultiDOFJointTrajectory",
    TARGET_POSE: "geometry_msgs/msg/PoseStamped",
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
    counts: dict[str, int] = field(default_factory=dict)  # topic name: messages
    notes: list[str] = field(default_factory=list)  # what is missing or could not be used


@dataclass
class RunSummary:
    bag: str
    task_errors: int
    commands: int
    components: list[str]
    final_error: float | None  # max_i |r_i| of the last task_error; None: no task_error
    final_task_value: list[float]
    settling_time: float | None  # from when every |r_i| stays below TOLERANCE; None: never
    peak_command: float | None  # max |u_i| over the run [command_unit]
    duration: float  # of the task_error series [s]
    command_topic: str = COMMANDS
    peak_joint_speed: float | None = None  # max |qdot| [rad/s]
    peak_joint_speed_source: str = ""
    jerk_rms: float | None = None  # [rad/s^3]
    counts: dict[str, int] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)

    @property
    def command_unit(self) -> str:
        return COMMAND_TOPICS.get(self.command_topic, "")

    def text(self) -> str:
        if self.final_error is None:
            settled = "n/a (no task_error)"
        elif self.settling_time is not None:
            settled = f"every |r_i| < {TOLERANCE:g} from t = {self.settling_time:.3f} s on"
        else:
            settled = f"|r_i| not settled below {TOLERANCE:g} (settle time: never)"
        peak = f"{self.peak_command:.4g} {self.command_unit}" if self.peak_command is not None else "n/a"
        speed = (
            f"{self.peak_joint_speed:.4g} rad/s (from {self.peak_joint_speed_source})"
            if self.peak_joint_speed is not None
            else "n/a"
        )
        jerk = (
            f"{self.jerk_rms:.4g} rad/s^3 (third difference of q over dt, RMS over joints and time)"
            if self.jerk_rms is not None
            else "n/a (fewer than 4 joint_states)"
        )
        others = ", ".join(
            f"{count} {topic}" for topic, count in sorted(self.counts.items()) if topic not in (TASK_ERROR, COMMANDS)
        )
        lines = [
            f"bag: {self.bag}",
            f"messages: {self.task_errors} task_error, {self.commands} {self.command_topic} "
            f"over {self.duration:.3f} s" + (f"; {others}" if others else ""),
            f"final max|r_i|: {self.final_error:.3e}" if self.final_error is not None else "final max|r_i|: n/a",
            f"convergence: {settled}",
            f"peak |u_i|: {peak}",
            f"peak joint speed max|qdot|: {speed}",
            f"jerk RMS: {jerk}",
        ]
        lines += [f"missing: {note}" for note in self.notes]
        if self.figures:
            lines.append(f"figures: {', '.join(str(f) for f in self.figures)}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.text()


def settling_time(times: np.ndarray, values: np.ndarray, tolerance: float = TOLERANCE) -> float | None:
    """The first time from which every |r_i| stays below tolerance, or None."""
    outside = np.flatnonzero(~(np.nanmax(np.abs(values), axis=1) < tolerance))
    if outside.size == 0:
        return float(times[0])
    first_inside = outside[-1] + 1
    return float(times[first_inside]) if first_inside < len(times) else None


def jerk_rms(stamps: np.ndarray, positions: np.ndarray) -> float | None:
    """RMS over joints and samples of the third divided difference of q(t) [rad/s^3].

    For uniform sampling this is (q_{k+3} - 3 q_{k+2} + 3 q_{k+1} - q_k) / dt^3.
    """
    if len(stamps) < 4:
        return None
    t, derivative = np.asarray(stamps, dtype=float), np.asarray(positions, dtype=float)
    for _ in range(3):
        dt = np.diff(t)
        derivative = np.diff(derivative, axis=0) / dt[:, None]
        t = 0.5 * (t[1:] + t[:-1])
    return float(np.sqrt(np.mean(derivative**2)))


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


def summarize(bag_path: str | Path, run: Run) -> RunSummary:
    errors, commands = run.errors, run.commands
    commands_count = commands.count if commands is not None else 0
    summary = RunSummary(
        bag=str(bag_path),
        task_errors=errors.count if errors is not None else 0,
        commands=commands_count,
        components=errors.names if errors is not None else [],
        final_error=float(np.nanmax(np.abs(errors.values[-1]))) if errors is not None else None,
        final_task_value=[float(v) for v in errors.values[-1]] if errors is not None else [],
        settling_time=settling_time(errors.times, errors.values) if errors is not None else None,
        peak_command=float(np.nanmax(np.abs(commands.values))) if commands_count else None,
        duration=float(errors.times[-1] - errors.times[0]) if errors is not None else 0.0,
        command_topic=run.command_topic,
        counts=dict(run.counts),
        notes=list(run.notes),
    )
    joints = run.joints
    if joints is not None and joints.velocities is not None:
        summary.peak_joint_speed, summary.peak_joint_speed_source = (
            float(np.max(np.abs(joints.velocities))),
            "joint_states velocities",
        )
    elif commands_count and run.command_topic == COMMANDS:
        summary.peak_joint_speed, summary.peak_joint_speed_source = summary.peak_command, "velocity_commands"
    elif joints is not None and len(joints.stamps) >= 2:
        speeds = np.diff(joints.positions, axis=0) / np.diff(joints.stamps)[:, None]
        summary.peak_joint_speed, summary.peak_joint_speed_source = (
            float(np.max(np.abs(speeds))),
            "differences of joint_states positions",
        )
    if joints is not None:
        summary.jerk_rms = jerk_rms(joints.stamps, joints.positions)
    return summary


def _label(name: str) -> str:
    if name.startswith(("r_", "u_", "q_")):
        return f"${name[0]}_{{{name[2:]}}}$"
    return name.replace("_", " ")


def _save(figure, output: Path) -> Path:
    output.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(output, dpi=120)
    plt.close(figure)
    return output


def _finish(axes, legend: bool = True) -> None:
    axes.grid(True, alpha=0.4)
    if legend and axes.lines:
        axes.legend(loc="best", fontsize=8, ncol=2)


def _empty(axes, text: str) -> None:
    axes.text(0.5, 0.5, text, transform=axes.transAxes, ha="center", color="0.4")


def _settle_line(axes: list, summary: RunSummary, annotate) -> None:
    if summary.settling_time is None:
        return
    for each in axes:
        each.axvline(summary.settling_time, color="0.5", linestyle=":", linewidth=1.0)
    annotate.annotate(
        f"every $|r_i| < {TOLERANCE:g}$",
        (summary.settling_time, 0.5),
        xycoords=("data", "axes fraction"),
        xytext=(4, 0),
        textcoords="offset points",
        color="0.4",
        fontsize=8,
    )


def _draw_errors(axes, errors: Series | None) -> None:
    if errors is None:
        _empty(axes, f"no {TASK_ERROR} in the bag")
    else:
        for index, name in enumerate(errors.names):
            axes.plot(errors.times, errors.values[:, index], label=_label(name), linewidth=1.5)
    axes.set_ylabel("Task function r (m, rad)")
    axes.set_title("Task function r(t)")


def _draw_commands(axes, commands: Series | None, topic: str) -> None:
    if commands is None:
        _empty(axes, f"no {topic} in the bag")
    else:
        for index, name in enumerate(commands.names):
            axes.plot(commands.times, commands.values[:, index], label=_label(name), linewidth=1.5)
    axes.set_ylabel(f"Action u ({COMMAND_TOPICS.get(topic, '')})")
    axes.set_title(f"Action u(t) ({topic})")


def draw(errors: Series | None, commands: Series | None, summary: RunSummary, output_png: str | Path) -> Path:
    """The overview: r(t) over u(t)."""
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, constrained_layout=True)
    _draw_errors(top, errors)
    _draw_commands(bottom, commands, summary.command_topic)
    bottom.set_xlabel("Time (s)")
    _settle_line([top, bottom], summary, top)
    for axes in (top, bottom):
        _finish(axes)
    return _save(figure, Path(output_png))


def draw_task(errors: Series, summary: RunSummary, output: Path) -> Path:
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, constrained_layout=True)
    _draw_errors(top, errors)
    top.set_title("Task function r(t), linear scale")
    for index, name in enumerate(errors.names):
        magnitude = np.abs(errors.values[:, index])
        bottom.semilogy(errors.times, np.where(magnitude > 0, magnitude, np.nan), label=_label(name), linewidth=1.5)
    bottom.axhline(TOLERANCE, color="k", linestyle="--", linewidth=1.0, label=f"tolerance {TOLERANCE:g}")
    magnitudes = np.abs(errors.values)
    smallest = float(np.nanmin(magnitudes[magnitudes > 0])) if np.any(magnitudes > 0) else TOLERANCE
    bottom.set_ylim(bottom=max(smallest, TOLERANCE * 1e-4) / 2)  # not down to a round-off zero at the start
    bottom.set_ylabel("|r_i| (m, rad), log scale")
    bottom.set_title("|r_i(t)|, log scale")
    bottom.set_xlabel("Time (s)")
    _settle_line([top, bottom], summary, top)
    for axes in (top, bottom):
        _finish(axes)
    return _save(figure, output)


def draw_commands(commands: Series, topic: str, output: Path) -> Path:
    figure, axes = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    _draw_commands(axes, commands, topic)
    axes.set_xlabel("Time (s)")
    _finish(axes)
    return _save(figure, output)


def _limits(robot, names: list[str]) -> dict[str, tuple[float, float]]:
    if robot is None:
        return {}
    limits = {}
    for index, name in enumerate(robot.joint_names):
        lower, upper = float(robot.lower[index]), float(robot.upper[index])
        if name in names and abs(lower) < UNBOUNDED and abs(upper) < UNBOUNDED:
            limits[name] = (lower, upper)
    return limits


def draw_joints(joints: JointSeries, robot, output: Path) -> Path:
    count = len(joints.names)
    columns = 1 if count <= 3 else 2 if count <= 8 else 4
    rows = math.ceil(count / columns)
    figure, grid = plt.subplots(
        rows, columns, figsize=(4.5 * columns, 1.9 * rows + 1.0), sharex=True, squeeze=False, constrained_layout=True
    )
    limits = _limits(robot, joints.names)
    for index, axes in enumerate(grid.flat):
        if index >= count:
            axes.set_visible(False)
            continue
        name = joints.names[index]
        axes.plot(joints.times, joints.positions[:, index], linewidth=1.5, label="q")
        if name in limits:
            for value, which in zip(limits[name], ("lower", "upper"), strict=True):
                axes.axhline(value, color="tab:red", linestyle="--", linewidth=1.0, label=f"{which} limit")
        axes.set_title(name, fontsize=9)
        axes.set_ylabel("q (rad)")
        axes.grid(True, alpha=0.4)
        if index == 0:
            axes.legend(loc="best", fontsize=7)
    for axes in grid.flat[max(count - columns, 0) : count]:
        axes.set_xlabel("Time (s)")
        axes.xaxis.set_tick_params(labelbottom=True)
    suffix = " (no joint limits: no robot_description)" if robot is None else ", limits from the URDF"
    figure.suptitle(f"Joint positions q(t) from joint_states{suffix}")
    return _save(figure, output)


def draw_path(path: np.ndarray, run: Run, robot, output: Path) -> Path:
    figure = plt.figure(figsize=(8, 7), constrained_layout=True)
    axes = figure.add_subplot(projection="3d")
    axes.plot(*path.T, linewidth=1.8, label=f"end effector ({robot.default_end_effector}), FK of joint_states")
    axes.scatter(*path[0], marker="o", color="tab:blue", s=30, label="start")
    axes.scatter(*path[-1], marker="s", color="tab:blue", s=30, label="end")
    points = [path]
    if run.reference_path is not None:
        reference = run.reference_path
        if np.all(np.ptp(reference, axis=0) < 1e-9):  # a constant reference: one point
            axes.scatter(*reference[-1], marker="x", color="tab:orange", s=80, label="reference (constant)")
        else:
            axes.plot(*reference.T, color="tab:orange", linestyle="--", linewidth=1.5, label="reference")
        points.append(reference)
    if run.target_positions is not None:
        axes.scatter(*run.target_positions.T, marker="*", color="tab:green", s=80, label="target_pose")
        points.append(run.target_positions)
    everything = np.vstack(points)
    low, high = everything.min(axis=0), everything.max(axis=0)
    middle, half = (low + high) / 2, max(float(np.max(high - low)) / 2, 0.05) * 1.1
    axes.set_xlim(middle[0] - half, middle[0] + half)
    axes.set_ylim(middle[1] - half, middle[1] + half)
    axes.set_zlim(middle[2] - half, middle[2] + half)
    axes.set_box_aspect((1, 1, 1))
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.set_zlabel("z (m)")
    axes.set_title(f"End-effector path in {robot.base_frame} vs the reference")
    axes.legend(loc="upper left", fontsize=8)
    return _save(figure, output)


def figure_paths(output_png: str | Path) -> dict[str, Path]:
    """The PNGs plot_run writes for output_png: overview, task, commands, joints, path."""
    output = Path(output_png)
    paths = {"overview": output}
    for kind in ("task", "commands", "joints", "path"):
        paths[kind] = output.with_name(f"{output.stem}_{kind}{output.suffix or '.png'}")
    return paths


def plot_run(bag_path: str | Path, output_png: str | Path, run: Run | None = None) -> RunSummary:
    """Write the figures of the bag (output_png, the overview, and its siblings; see the module).

    Returns the run's summary, with the figures written and what the bag lacked. `run`: the
    bag as read_bag read it already (the bag is then not read again).

    Raises:
        PlotRunError: the bag is missing, unreadable or has none of task_error, the
            commands and joint_states.
    """
    if run is None:
        try:
            run = read_bag(bag_path)
        except BagReadError as error:  # a broken bag: cut short, garbage, unknown definitions
            raise PlotRunError(str(error)) from error
    summary = summarize(bag_path, run)
    paths = figure_paths(output_png)
    robot = None
    if run.urdf is not None:
        from control_core.model.robot_model import RobotModel, RobotModelError

        try:
            robot = RobotModel(run.urdf)
        except RobotModelError as error:
            summary.notes.append(f"a usable robot_description ({' '.join(str(error).split())})")
    summary.figures.append(draw(run.errors, run.commands, summary, paths["overview"]))
    if run.errors is not None:
        summary.figures.append(draw_task(run.errors, summary, paths["task"]))
    if run.commands is not None:
        summary.figures.append(draw_commands(run.commands, run.command_topic, paths["commands"]))
    if run.joints is not None:
        summary.figures.append(draw_joints(run.joints, robot, paths["joints"]))
        if robot is not None:
            try:
                positions = run.joints.positions_in(robot.joint_names)
            except MissingJoints as error:
                summary.notes.append(f"joints {error.missing} of the URDF in joint_states (no end-effector path)")
            else:
                from graph_tools.views.scene import end_effector_path

                path = end_effector_path(robot, positions)
                summary.figures.append(draw_path(path, run, robot, paths["path"]))
    return summary


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="plot_run", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", help="the rosbag2 bag directory")
    parser.add_argument(
        "--output", help="the overview PNG to write, the other figures beside it (default: <bag>.png next to the bag)"
    )
    arguments = parser.parse_args(argv)
    output = arguments.output or str(Path(arguments.bag.rstrip("/")).with_suffix(".png"))
    try:
        summary = plot_run(arguments.bag, output)
    except PlotRunError as error:
        print(f"plot_run: error: {' '.join(str(error).split())}", file=sys.stderr)
        return 2
    print(summary.text())
    print(f"figure: {output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
