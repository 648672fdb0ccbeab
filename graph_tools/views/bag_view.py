"""bag_view: a recorded run in 3D, as one self-contained HTML file (and live, if asked).

    bag_view BAG [--html run.html] [--robot NAME | --robot-description-file URDF] [--force-scale M_PER_N] [--serve]

Reads the bag as plot_run does (rosbags, no ROS needed) and writes a meshcat scene: the robot
(its URDF's <visual> elements) moving along `joint_states` (an animation at 30 frames per
second of the header stamps' time, played once on opening; the controls' "Animations" folder
replays it), the target frame H_d along `reference`, the measured force (`wrench`, the wrist
sensor's reading rotated into the base frame at the joint_states of its stamp) as an arrow
from the sensor frame's origin, --force-scale metres per newton (0.01, as live_view's
force_scale), the end-effector path (FK of joint_states) and the reference path. The
file holds meshcat's JavaScript client and the whole scene: it opens from disk (file://)
with no server and no network. The robot is --robot or --robot-description-file if given
(for a bag whose robot_description has no visuals), else the bag's `robot_description`.

With --serve the same scene also goes to a meshcat server on 127.0.0.1, whose URL is printed,
until Ctrl-C.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from control_core.model.robot_model import RobotModel, RobotModelError
from control_core.world.description import World, world_named
from graph_tools.plots.run_data import PlotRunError, Run, forces_in_base, read_bag
from graph_tools.recording.bags import BagReadError
from graph_tools.views import meshcat_server
from graph_tools.views.scene import DEFAULT_FORCE_SCALE, RecordedRun, RobotScene, SceneRecorder, export_run
from ros_adapters.messages import MissingJoints


class BagViewError(Exception):
    """A bag that cannot be viewed; the text is the one-line reason."""


def recorded_run(run: Run, robot: RobotModel, force_scale: float = DEFAULT_FORCE_SCALE) -> RecordedRun:
    """q(t) in the robot's joint order, H_d(t) and the measured force f(t) (base frame, at the
    sensor's origin), timed from the first joint_states stamp [s]."""
    joints = run.joints
    if joints is None:
        raise BagViewError("the bag has no joint_states")
    try:
        joint_positions = joints.positions_in(robot.joint_names)
    except MissingJoints as error:
        raise BagViewError(f"joint_states lacks the robot's joints {error.missing}") from error
    start = float(joints.stamps[0])
    if run.reference_stamps is not None:
        target_times, rotations, positions = run.reference_stamps - start, run.reference_rotations, run.reference_path
    else:
        target_times, rotations, positions = np.zeros(0), np.zeros((0, 3, 3)), np.zeros((0, 3))
    force_times, forces, origins = np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3))
    if run.wrench is not None:
        try:
            forces, origins = forces_in_base(run.wrench, joints, robot, by_stamp=True)
        except ValueError as error:  # a frame_id the robot does not have
            raise BagViewError(f"the bag's wrench: {' '.join(str(error).split())}") from error
        force_times = run.wrench.stamps - start
    return RecordedRun(
        times=joints.stamps - start,
        joint_positions=joint_positions,
        target_times=target_times,
        target_rotations=rotations,
        target_positions=positions,
        force_times=force_times,
        force_origins=origins,
        forces=forces,
        force_scale=force_scale,
    )


def load(
    bag: str | Path, robot: RobotModel | None = None, run: Run | None = None, force_scale: float = DEFAULT_FORCE_SCALE
) -> tuple[RobotModel, RecordedRun]:
    """The robot (`robot` if given, else the bag's robot_description) and the run of a bag
    (`run` if read_bag read it already)."""
    if run is None:
        try:
            run = read_bag(bag)
        except (PlotRunError, BagReadError) as error:
            raise BagViewError(str(error)) from error
    if robot is None and run.urdf is not None:
        try:
            robot = RobotModel(run.urdf)
        except RobotModelError as error:
            raise BagViewError(f"the bag's robot_description is unusable: {error}") from error
    if robot is None:
        raise BagViewError(f"{bag} has no robot_description: name the robot (--robot or --robot-description-file)")
    return robot, recorded_run(run, robot, force_scale)


def bag_view(
    bag: str | Path,
    output: str | Path,
    robot: RobotModel | None = None,
    run: Run | None = None,
    world: World | None = None,
) -> tuple[Path, int]:
    """Write the bag's animated scene (with `world`'s objects) to `output` (HTML); returns the file
    and its frame count.

    `run`: the bag as read_bag read it already (the bag is then not read again).
    """
    return write_view(bag, *load(bag, robot, run), output, world)


def write_view(
    bag: str | Path, robot: RobotModel, run: RecordedRun, output: str | Path, world: World | None = None
) -> tuple[Path, int]:
    """Write the loaded run's animated scene to `output` (HTML); returns the file and its frame count."""
    return export_run(robot, run, output, f"{Path(bag).name}: {robot.name}", world=world)


def serve_view(robot: RobotModel, run: RecordedRun, world: World | None = None) -> None:
    """Show the animated scene on a meshcat server (127.0.0.1) until Ctrl-C."""
    window = meshcat_server.start()
    try:
        RobotScene(robot, SceneRecorder(forward_to=window), world=world).animate(run)
        print(f"bag_view: open {window.web_url} (Ctrl-C ends)", flush=True)
        while window.server_proc.poll() is None:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        meshcat_server.stop(window)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bag_view", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", help="the rosbag2 bag directory")
    parser.add_argument("--html", help="the HTML file to write (default: <bag>.html next to the bag)")
    parser.add_argument("--robot", help="a shipped robot, instead of the bag's robot_description")
    parser.add_argument("--robot-description-file", help="a URDF file, instead of the bag's robot_description")
    parser.add_argument("--world", default="", help="a shipped world by name, or a world file, to draw")
    parser.add_argument(
        "--force-scale",
        type=float,
        default=DEFAULT_FORCE_SCALE,
        help=f"length of the measured force's arrow per newton [m/N] (default {DEFAULT_FORCE_SCALE})",
    )
    parser.add_argument("--serve", action="store_true", help="also show it on a meshcat server until Ctrl-C")
    arguments = parser.parse_args(argv)
    output = arguments.html or str(Path(arguments.bag.rstrip("/")).with_suffix(".html"))
    try:
        robot = None
        if arguments.robot_description_file:
            robot = RobotModel.from_file(arguments.robot_description_file)
        elif arguments.robot:
            robot = RobotModel.shipped(arguments.robot)
        world = world_named(arguments.world)
        start = time.monotonic()
        robot, run = load(arguments.bag, robot, force_scale=arguments.force_scale)  # kept for --serve
        path, frames = write_view(arguments.bag, robot, run, output, world)
        size, seconds = path.stat().st_size / 1e6, time.monotonic() - start
        print(f"bag_view: wrote {path} ({size:.1f} MB, {frames} frames, {seconds:.2f} s)")
        if arguments.serve:
            serve_view(robot, run, world)
    except (BagViewError, RobotModelError, ValueError) as error:  # WorldError is a ValueError
        print(f"bag_view: error: {' '.join(str(error).split())}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
