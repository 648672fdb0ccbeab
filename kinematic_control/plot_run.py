"""plot_run: the task function r(t) and the action u(t) of a recorded run, as one PNG.

Reads `task_error` and `velocity_commands` (std_msgs/Float64MultiArray) from a rosbag2
bag with rosbags and draws the notes' two panels: r(t) per component and u(t) per joint,
time in seconds from the first of those messages (bag timestamps, i.e. receive times).

    plot_run BAG [--output file.png]
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag2 import ReaderError
from rosbags.typesys import Stores, get_typestore

TASK_ERROR, COMMANDS = "task_error", "velocity_commands"
#: Converged when every |r_i| stays below this (the controller's default convergence_tolerance).
TOLERANCE = 1e-3


class PlotRunError(Exception):
    """A bag that cannot be plotted; the text is the one-line reason."""


@dataclass
class Series:
    """Samples of one Float64MultiArray topic: times [s from the run's start], rows, names."""

    times: np.ndarray
    values: np.ndarray  # (samples, components), NaN where a message was shorter
    names: list[str] = field(default_factory=list)

    @property
    def count(self) -> int:
        return len(self.times)


@dataclass
class RunSummary:
    bag: str
    task_errors: int
    commands: int
    components: list[str]
    final_error: float  # max_i |r_i| of the last task_error
    final_task_value: list[float]
    settling_time: float | None  # from when every |r_i| stays below TOLERANCE; None: never
    peak_command: float | None  # max |u_i| over the run [rad/s]
    duration: float  # of the task_error series [s]

    def text(self) -> str:
        settled = (
            f"every |r_i| < {TOLERANCE:g} from t = {self.settling_time:.3f} s on"
            if self.settling_time is not None
            else f"|r_i| not settled below {TOLERANCE:g}"
        )
        peak = f"{self.peak_command:.4g} rad/s" if self.peak_command is not None else "n/a"
        return "\n".join(
            [
                f"bag: {self.bag}",
                f"messages: {self.task_errors} task_error, {self.commands} velocity_commands "
                f"over {self.duration:.3f} s",
                f"final max|r_i|: {self.final_error:.3e}",
                f"convergence: {settled}",
                f"peak |u_i|: {peak}",
            ]
        )

    def __str__(self) -> str:
        return self.text()


def settling_time(times: np.ndarray, values: np.ndarray, tolerance: float = TOLERANCE) -> float | None:
    """The first time from which every |r_i| stays below tolerance, or None."""
    outside = np.flatnonzero(~(np.nanmax(np.abs(values), axis=1) < tolerance))
    if outside.size == 0:
        return float(times[0])
    first_inside = outside[-1] + 1
    return float(times[first_inside]) if first_inside < len(times) else None


def _rows(rows: list[list[float]]) -> np.ndarray:
    width = max((len(row) for row in rows), default=0)
    array = np.full((len(rows), width), np.nan)
    for index, row in enumerate(rows):
        array[index, : len(row)] = row
    return array


def read_run(bag_path: str | Path) -> tuple[Series, Series]:
    """task_error and velocity_commands of the bag, timed from the first of their messages."""
    path = Path(bag_path)
    if not path.exists():
        raise PlotRunError(f"{path} does not exist")
    stamps: dict[str, list[int]] = {TASK_ERROR: [], COMMANDS: []}
    rows: dict[str, list[list[float]]] = {TASK_ERROR: [], COMMANDS: []}
    labels = ""
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        wanted = [c for c in reader.connections if c.topic.rsplit("/", 1)[-1] in stamps]
        for name in stamps:
            topics = sorted({c.topic for c in wanted if c.topic.rsplit("/", 1)[-1] == name})
            if len(topics) > 1:
                raise PlotRunError(f"{path} has several {name} topics: {', '.join(topics)}")
        for connection in wanted:
            if connection.msgtype != "std_msgs/msg/Float64MultiArray":
                raise PlotRunError(f"{connection.topic} is {connection.msgtype}, not std_msgs/msg/Float64MultiArray")
        if not wanted:
            raise PlotRunError(f"{path} has no {TASK_ERROR} messages")
        for connection, stamp, data in reader.messages(connections=wanted):
            topic = connection.topic.rsplit("/", 1)[-1]
            message = reader.deserialize(data, connection.msgtype)
            stamps[topic].append(stamp)
            rows[topic].append(list(message.data))
            if topic == TASK_ERROR and message.layout.dim:
                labels = message.layout.dim[0].label
    if not stamps[TASK_ERROR]:
        raise PlotRunError(f"{path} has no {TASK_ERROR} messages")
    start = min(s[0] for s in stamps.values() if s)
    series = {}
    for topic in stamps:
        values = _rows(rows[topic])
        series[topic] = Series((np.asarray(stamps[topic], dtype=np.int64) - start) * 1e-9, values)
    errors, commands = series[TASK_ERROR], series[COMMANDS]
    width = errors.values.shape[1]
    names = labels.split(",") if labels else []
    errors.names = names if len(names) == width else [f"r_{i + 1}" for i in range(width)]
    commands.names = [f"u_{i + 1}" for i in range(commands.values.shape[1])]
    return errors, commands


def summarize(bag_path: str | Path, errors: Series, commands: Series) -> RunSummary:
    last = errors.values[-1]
    return RunSummary(
        bag=str(bag_path),
        task_errors=errors.count,
        commands=commands.count,
        components=errors.names,
        final_error=float(np.nanmax(np.abs(last))),
        final_task_value=[float(v) for v in last],
        settling_time=settling_time(errors.times, errors.values),
        peak_command=float(np.nanmax(np.abs(commands.values))) if commands.count else None,
        duration=float(errors.times[-1] - errors.times[0]),
    )


def _label(name: str) -> str:
    if name.startswith(("r_", "u_")):
        return f"${name[0]}_{{{name[2:]}}}$"
    return name.replace("_", " ")


def draw(errors: Series, commands: Series, summary: RunSummary, output_png: str | Path) -> None:
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, constrained_layout=True)
    for index, name in enumerate(errors.names):
        top.plot(errors.times, errors.values[:, index], label=_label(name), linewidth=1.5)
    top.set_ylabel("Task function r")
    top.set_title("Task function r(t)")
    for index, name in enumerate(commands.names):
        bottom.plot(commands.times, commands.values[:, index], label=_label(name), linewidth=1.5)
    if not commands.count:
        bottom.text(0.5, 0.5, f"no {COMMANDS} in the bag", transform=bottom.transAxes, ha="center")
    bottom.set_ylabel("Action u (rad/s)")
    bottom.set_title("Action u(t)")
    bottom.set_xlabel("Time (s)")
    if summary.settling_time is not None:
        for axes in (top, bottom):
            axes.axvline(summary.settling_time, color="0.5", linestyle=":", linewidth=1.0)
        top.annotate(
            f"every $|r_i| < {TOLERANCE:g}$",
            (summary.settling_time, 0.5),
            xycoords=("data", "axes fraction"),
            xytext=(4, 0),
            textcoords="offset points",
            color="0.4",
            fontsize=8,
        )
    for axes in (top, bottom):
        axes.grid(True, alpha=0.4)
        if axes.lines:
            axes.legend(loc="upper right", fontsize=8, ncol=2)
    output = Path(output_png)
    output.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(output, dpi=120)
    plt.close(figure)


def plot_run(bag_path: str | Path, output_png: str | Path) -> RunSummary:
    """Write the r(t)/u(t) figure of the bag to output_png and return the run's summary.

    Raises:
        PlotRunError: the bag is missing, unreadable or has no task_error.
    """
    try:
        errors, commands = read_run(bag_path)
    except (AnyReaderError, ReaderError, OSError, ValueError, KeyError) as error:
        raise PlotRunError(f"cannot read the bag {bag_path}: {error}") from error
    summary = summarize(bag_path, errors, commands)
    draw(errors, commands, summary, output_png)
    return summary


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="plot_run", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", help="the rosbag2 bag directory")
    parser.add_argument("--output", help="the PNG to write (default: <bag>.png next to the bag)")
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
