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
  (`reference` positions, and `target_pose` positions) if recorded;
- run_force.png: f_x, f_y, f_z against time, measured (`wrench`, the wrist sensor) and desired
  (`wrench_reference`), in the base frame: each reading rotated by R_S(q) of its frame at the
  joint_states of the same stamp (forward kinematics of the recorded URDF), each reference by
  its frame_id's rotation at the latest joint_states; without the URDF or joint_states, in the
  sensor frame as recorded.

A figure whose topics were not recorded is not written; the summary says what is missing.
The summary: final max|r_i|, settle time, peak |u_i|, peak joint speed max|qdot| (from
joint_states velocities, else from u, else from differences of q), jerk RMS (third
divided difference of q over time, RMS over joints and samples, rad/s^3), message counts.

    plot_run BAG [--output file.png]

The parts, by role: `graph_tools.plots.run_data` reads the bag into a `Run`,
`control_core.metrics` holds the metrics (pure numpy), `graph_tools.plots.summary` the
`RunSummary`, `graph_tools.plots.figures` draws; this module is the command line.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from control_core.metrics import TOLERANCE, jerk_rms, settling_time
from graph_tools.plots.figures import (
    draw,
    draw_commands,
    draw_force,
    draw_joints,
    draw_path,
    draw_task,
    figure_paths,
)
from graph_tools.plots.run_data import PlotRunError, Run, forces, read_bag
from graph_tools.plots.summary import RunSummary, summarize
from graph_tools.recording.bags import BagReadError
from ros_adapters.messages import MissingJoints

# The names importers of plot_run used before its split, kept working.
__all__ = [
    "TOLERANCE",
    "PlotRunError",
    "Run",
    "RunSummary",
    "figure_paths",
    "jerk_rms",
    "main",
    "plot_run",
    "read_bag",
    "settling_time",
]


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
    if run.wrench is not None or run.wrench_reference is not None:
        force = forces(run, robot, summary.notes)
        summary.figures.append(
            draw_force(force.times, force.measured, force.reference_times, force.reference, force.frame, paths["force"])
        )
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
