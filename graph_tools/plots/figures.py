"""The figures of a run, as PNGs (matplotlib, Agg): the overview r(t) over u(t), the task
error in linear and log scale, the commands, q(t) per joint with the URDF's limits, and the
end-effector path in 3D against the reference; see plot_run for which file holds which."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from control_core.metrics import TOLERANCE
from graph_tools.plots.run_data import COMMAND_TOPICS, TASK_ERROR, JointSeries, Run, Series
from graph_tools.plots.summary import RunSummary

#: Limits beyond this are pinocchio's "unbounded" (continuous joints): not drawn.
UNBOUNDED = 1e10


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
    """The PNGs plot_run writes for output_png: overview, task, commands, joints, path, force."""
    output = Path(output_png)
    paths = {"overview": output}
    for kind in ("task", "commands", "joints", "path", "force"):
        paths[kind] = output.with_name(f"{output.stem}_{kind}{output.suffix or '.png'}")
    return paths


def draw_force(
    times: np.ndarray | None,
    measured: np.ndarray | None,
    reference_times: np.ndarray | None,
    reference: np.ndarray | None,
    frame: str,
    output: Path,
) -> Path:
    """f(t) per axis x, y, z [N] in `frame`: measured (`wrench`) solid, desired (`wrench_reference`) dashed."""
    figure, grid = plt.subplots(3, 1, figsize=(9, 7), sharex=True, constrained_layout=True)
    for axis, axes in enumerate(grid):
        if measured is not None:
            axes.plot(times, measured[:, axis], linewidth=1.5, label="measured (wrench)")
        if reference is not None:
            axes.step(
                reference_times, reference[:, axis], where="post", linestyle="--", label="desired (wrench_reference)"
            )
        axes.set_ylabel(f"$f_{'xyz'[axis]}$ (N)")
        _finish(axes)
    grid[-1].set_xlabel("Time (s)")
    figure.suptitle(f"Force on the tool by the environment, {frame} axes")
    return _save(figure, output)
