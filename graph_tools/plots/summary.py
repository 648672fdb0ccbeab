"""A run's summary: final max|r_i|, settle time, peak |u_i|, peak joint speed max|qdot| (from
joint_states velocities, else from u, else from differences of q), jerk RMS, message
counts, what the bag lacked, and the figures written."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from control_core.metrics import TOLERANCE, jerk_rms, peak_difference_speed, peak_magnitude, settling_time
from graph_tools.plots.run_data import COMMAND_TOPICS, COMMANDS, TASK_ERROR, Run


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


def summarize(bag_path: str | Path, run: Run) -> RunSummary:
    """The summary of `run`, read from `bag_path` (no figures yet)."""
    errors, commands = run.errors, run.commands
    commands_count = commands.count if commands is not None else 0
    summary = RunSummary(
        bag=str(bag_path),
        task_errors=errors.count if errors is not None else 0,
        commands=commands_count,
        components=errors.names if errors is not None else [],
        final_error=peak_magnitude(errors.values[-1]) if errors is not None else None,
        final_task_value=[float(v) for v in errors.values[-1]] if errors is not None else [],
        settling_time=settling_time(errors.times, errors.values) if errors is not None else None,
        peak_command=peak_magnitude(commands.values) if commands_count else None,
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
        summary.peak_joint_speed, summary.peak_joint_speed_source = (
            peak_difference_speed(joints.stamps, joints.positions),
            "differences of joint_states positions",
        )
    if joints is not None:
        summary.jerk_rms = jerk_rms(joints.stamps, joints.positions)
    return summary
