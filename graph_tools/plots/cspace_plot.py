"""cspace_plot: the configuration space of a two-joint arm in its world, a planned path through
it, and the phase plane of the path's time-optimal parametrization, as PNGs (notes 003's
"Obstacles in configuration space" and PRM/RRT figures, notes 001's s-s' phase plane).

`cspace_plot --output cspace.png` writes

- cspace.png: left, the C-space map over (theta_1, theta_2): free and colliding configurations
  on a grid (the collision checker with the margin), the planner's roadmap (PRM) or tree (the
  RRTs), the path and its start and goal; right, the task space: the world's objects cut by
  the arm's plane, the arm at configurations along the path;
- cspace_phase_plane.png: s' against s of the time-optimal parametrization (toppra, the
  robot's velocity and torque limits) of a spline through the path's waypoints, under its
  limit curve (the largest s' each s allows).

Defaults: two_link_planar around the notes' obstacle (r = 0.5 at (-1, 1)) with PRM, its
joints bounded by their limits, from (1.0, 2.6) to (1.3, 0.3) rad: the elbow folds open around
the region where link 2 would sweep through the obstacle. With --wrap both joints are
continuous (the notes' torus): from (2.9, -0.3), the arm under the obstacle, to (1.2, 1.2),
the tip above it, the path goes the long way round.

    cspace_plot [--robot NAME] [--world NAME|FILE] [--planner PRM] [--start A B] [--goal A B] [--wrap]
                [--margin 0.01] [--time-limit 1] [--roadmap-time 1] [--grid-step 1.0] [--seed 1]
                [--output cspace.png]
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection

from control_core.model.robot_model import Kinematics, RobotModel, RobotModelError
from control_core.planning.collision import CollisionChecker, CollisionModelError
from control_core.planning.planner import PLANNERS, Graph, JointSpacePlanner, PlanningError
from control_core.references.time_optimal import ParametrizationError, TimeOptimalParametrization
from control_core.world.description import World, WorldError, world_named
from control_core.world.geometry import contains

FULL_TURN = 2.0 * math.pi
ARM_POSES = 9  # arms drawn along the path in the task space


class CspacePlotError(ValueError):
    """Arguments the pictures cannot be drawn from, with the reason."""


def cspace_grid(planner: JointSpacePlanner, step: float) -> tuple[list[np.ndarray], np.ndarray]:
    """Cell centres per joint and free[i, j] (the checker with the margin) over the joints' ranges."""
    robot = planner.checker.robot
    axes = []
    for index, wraps in enumerate(planner.continuous):
        low, high = (-math.pi, math.pi) if wraps else (robot.lower[index], robot.upper[index])
        axes.append(np.arange(low, high + (0.0 if wraps else 0.5 * step), step))
    free = np.array([[planner.checker.is_free(np.array([a, b])) for b in axes[1]] for a in axes[0]])
    return axes, free


def _wrapped_polylines(points: np.ndarray, continuous: np.ndarray) -> list[np.ndarray]:
    """The polyline (k, 2) with continuous joints wrapped into [-pi, pi), cut where it wraps."""
    wrapped = points.copy()
    wrapped[:, continuous] = (wrapped[:, continuous] + math.pi) % FULL_TURN - math.pi
    jumps = np.flatnonzero(np.any(np.abs(np.diff(wrapped, axis=0)) > math.pi, axis=1)) + 1
    return [piece for piece in np.split(wrapped, jumps) if len(piece) > 1]


def _densified(path: np.ndarray, per_segment: int = 24) -> np.ndarray:
    parts = [
        a + np.linspace(0.0, 1.0, per_segment, endpoint=False)[:, None] * (b - a) for a, b in itertools.pairwise(path)
    ]
    return np.vstack([*parts, path[-1:]])


def draw_cspace(axis, planner: JointSpacePlanner, axes, free, graph: Graph, path: np.ndarray) -> None:
    """The C-space map with the planner's graph and the path, angles in degrees."""
    names = planner.checker.robot.joint_names
    step = axes[0][1] - axes[0][0]
    extent = np.degrees([axes[0][0] - step / 2, axes[0][-1] + step / 2, axes[1][0] - step / 2, axes[1][-1] + step / 2])
    axis.imshow(free.T, origin="lower", extent=extent, cmap="Greys_r", vmin=-0.6, vmax=1.0, aspect="auto")
    short = np.where(planner.continuous, 1.0, 0.0)
    segments = []
    for i, j in graph.edges:
        a, b = graph.vertices[i], graph.vertices[j]
        delta = b - a
        delta = np.where(short > 0, (delta + math.pi) % FULL_TURN - math.pi, delta)
        edge = a + np.linspace(0.0, 1.0, 8)[:, None] * delta
        segments += [np.degrees(piece) for piece in _wrapped_polylines(edge, planner.continuous)]
    axis.add_collection(LineCollection(segments, colors="tab:blue", linewidths=0.4, alpha=0.5))
    if len(graph.vertices):
        axis.plot(*np.degrees(graph.vertices).T, ".", color="tab:blue", markersize=2, label=f"{planner.name} graph")
    for index, piece in enumerate(_wrapped_polylines(_densified(path), planner.continuous)):
        axis.plot(*np.degrees(piece).T, color="tab:red", linewidth=2.2, label="path" if index == 0 else None)
    start, goal = (np.degrees((q + math.pi) % FULL_TURN - math.pi) for q in (path[0], path[-1]))
    axis.plot(*start, "o", color="tab:green", markersize=9, label="start")
    axis.plot(*goal, "*", color="gold", markeredgecolor="black", markersize=14, label="goal")
    axis.set(xlabel=f"{names[0]} [deg]", ylabel=f"{names[1]} [deg]", xlim=extent[:2], ylim=extent[2:])
    axis.set_title(f"configuration space: free (white), colliding (grey), margin {planner.checker.margin:g} m")
    axis.legend(loc="upper right", fontsize=8, framealpha=0.9)


def _plane_axes(robot: RobotModel) -> tuple[int, int, float]:
    """The two world axes the arm moves along most, and the mean third coordinate (the plane's offset)."""
    kinematics, rng = Kinematics(robot), np.random.default_rng(0)
    points = []
    for q in rng.uniform(robot.lower, robot.upper, (20, robot.nq)):
        kinematics.update(q)
        points += [kinematics.placement(i).translation.copy() for i in range(len(robot.frame_names))]
    points = np.array(points)
    first, second = sorted(np.argsort(points.var(axis=0))[-2:])
    third = 3 - first - second
    return int(first), int(second), float(points[:, third].mean())


def draw_task_space(axis, robot: RobotModel, world: World, path: np.ndarray) -> None:
    """The world cut by the arm's plane and the arm (its joint origins and last frame) along the path."""
    first, second, offset = _plane_axes(robot)
    reach = 1.15 * sum(float(np.linalg.norm(p.translation)) for p in robot.model.jointPlacements) + 0.2
    reach = max(
        reach, 1.15 * float(np.linalg.norm(Kinematics(robot).placement(len(robot.frame_names) - 1).translation))
    )
    grid = np.linspace(-reach, reach, 400)
    u, v = np.meshgrid(grid, grid)
    points = np.zeros((*u.shape, 3))
    points[..., first], points[..., second], points[..., 3 - first - second] = u, v, offset
    for item in world.objects:
        axis.contourf(u, v, contains(item, points).astype(float), levels=[0.5, 1.5], colors=["tab:orange"], alpha=0.8)
        axis.plot([], [], "s", color="tab:orange", label=item.name)
    kinematics = Kinematics(robot)
    frames = [robot.model.getFrameId(robot.model.names[j]) for j in range(1, robot.model.njoints)]
    frames.append(robot.frame_id(robot.default_end_effector))
    dense = _densified(path, 40)
    for index, fraction in enumerate(np.linspace(0.0, 1.0, ARM_POSES)):
        kinematics.update(dense[round(fraction * (len(dense) - 1))])
        chain = np.array([kinematics.placement(f).translation[[first, second]] for f in frames])
        chain = np.vstack([[0.0, 0.0], chain])
        colour = plt.cm.viridis(fraction)
        axis.plot(*chain.T, "-o", color=colour, linewidth=3 if index in (0, ARM_POSES - 1) else 1.5, markersize=4)
    tip = []
    for q in dense:
        kinematics.update(q)
        tip.append(kinematics.placement(frames[-1]).translation[[first, second]].copy())
    axis.plot(*np.array(tip).T, ":", color="tab:red", label="tip path")
    labels = "xyz"
    axis.set(xlabel=f"{labels[first]} [m]", ylabel=f"{labels[second]} [m]", xlim=(-reach, reach), ylim=(-reach, reach))
    axis.set_aspect("equal")
    axis.set_title("task space: the arm along the path (start dark, goal yellow)")
    axis.legend(loc="lower left", fontsize=8)


def draw_phase_plane(axis, parametrization: TimeOptimalParametrization, path: np.ndarray) -> float:
    """s' against s of the time-optimal parametrization and its limit curve; the duration [s]."""
    trajectory = parametrization.parametrize(path)
    limit = trajectory.limit_curve()
    axis.fill_between(trajectory.grid, limit, limit.max() * 1.1, color="grey", alpha=0.3, label="beyond the limits")
    axis.plot(trajectory.grid, limit, color="black", linewidth=1.2, label="limit curve (max s' at each s)")
    axis.plot(
        trajectory.grid, np.sqrt(trajectory.squared_speed), color="tab:red", linewidth=2, label="time-optimal s'(s)"
    )
    axis.set(
        xlabel="path parameter s [-]", ylabel="path speed s' [1/s]", xlim=(0.0, 1.0), ylim=(0.0, limit.max() * 1.1)
    )
    axis.set_title(
        f"phase plane: time-optimal, T = {trajectory.duration:.3f} s\n"
        "along a spline through the path's waypoints, the robot's velocity and torque limits"
    )
    axis.legend(loc="lower center", fontsize=8)
    return trajectory.duration


def cspace_plot(arguments: argparse.Namespace) -> str:
    """Draw both figures; a one-paragraph summary."""
    try:
        robot = RobotModel.shipped(arguments.robot)
        world = world_named(arguments.world)
        checker = CollisionChecker(robot, world, margin=arguments.margin)
        continuous = robot.joint_names if arguments.wrap else ()
        planner = JointSpacePlanner(checker, arguments.planner, continuous_joints=continuous, seed=arguments.seed)
    except (RobotModelError, WorldError, CollisionModelError, PlanningError, ValueError) as error:
        raise CspacePlotError(str(error)) from error
    if robot.nq != 2:
        raise CspacePlotError(f"a C-space map needs a robot of 2 joints, '{robot.name}' has {robot.nq}")
    if planner.name == "PRM" and arguments.roadmap_time > 0.0:
        planner.grow_roadmap(arguments.roadmap_time)
    result = planner.plan(np.array(arguments.start), np.array(arguments.goal), arguments.time_limit)
    if not result.success:
        raise CspacePlotError(f"no path to draw: {result.reason}")
    axes, free = cspace_grid(planner, math.radians(arguments.grid_step))
    figure, (left, right) = plt.subplots(1, 2, figsize=(15, 6.8))
    draw_cspace(left, planner, axes, free, planner.graph(), result.path)
    draw_task_space(right, robot, world, result.path)
    figure.suptitle(f"{robot.name} in '{arguments.world}': {planner.name} path in {result.planning_time * 1e3:.0f} ms")
    figure.tight_layout()
    output = Path(arguments.output)
    output.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(output, dpi=110)
    plt.close(figure)
    phase_output = output.with_name(f"{output.stem}_phase_plane{output.suffix}")
    figure, axis = plt.subplots(figsize=(9, 5.5))
    try:
        duration = draw_phase_plane(axis, TimeOptimalParametrization(robot), result.path)
    except ParametrizationError as error:
        plt.close(figure)
        raise CspacePlotError(f"no time-optimal parametrization of the path: {error}") from error
    figure.tight_layout()
    figure.savefig(phase_output, dpi=110)
    plt.close(figure)
    return (
        f"{planner.name}: {len(result.path)} waypoints in {result.planning_time * 1e3:.1f} ms, "
        f"{len(planner.graph().vertices)} graph vertices; free {100 * free.mean():.1f} % of a "
        f"{free.shape[0]} x {free.shape[1]} grid; time-optimal duration {duration:.3f} s\n"
        f"figures: {output}, {phase_output}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="cspace_plot", description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", default="two_link_planar", help="a shipped robot with 2 joints")
    parser.add_argument("--world", default="two_link_notes", help="a shipped world by name, or a world YAML file")
    parser.add_argument("--planner", default="PRM", choices=list(PLANNERS))
    parser.add_argument("--start", type=float, nargs=2, default=[1.0, 2.6], metavar=("Q1", "Q2"), help="[rad]")
    parser.add_argument("--goal", type=float, nargs=2, default=[1.3, 0.3], metavar=("Q1", "Q2"), help="[rad]")
    parser.add_argument(
        "--wrap", action="store_true", help="both joints continuous (SO2, the notes' torus) instead of bounded"
    )
    parser.add_argument("--margin", type=float, default=0.01, help="clearance kept from the world [m]")
    parser.add_argument("--time-limit", type=float, default=1.0, help="planning time limit [s]")
    parser.add_argument("--roadmap-time", type=float, default=1.0, help="PRM: roadmap growing before the query [s]")
    parser.add_argument("--grid-step", type=float, default=1.0, help="C-space map cell size [deg]")
    parser.add_argument("--seed", type=int, default=1, help="OMPL's random seed")
    parser.add_argument("--output", default="cspace.png", help="the C-space PNG; the phase plane is written beside it")
    arguments = parser.parse_args(argv)
    if not 0.1 <= arguments.grid_step <= 10.0:
        parser.error(f"--grid-step must be within [0.1, 10] deg, got {arguments.grid_step}")
    try:
        print(cspace_plot(arguments))
    except CspacePlotError as error:
        print(f"cspace_plot: error: {' '.join(str(error).split())}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
