"""path_tracking_plot: path velocity control against plain tracking of the nominal timing, as a PNG.

The two-link arm of notes 003 times a path around the notes' disc optimally (toppra, the
URDF's torque limits), then runs it on drives that give only `--torque-fraction` of that
torque, plus an optional load on joint 1 (`--load` N m from 0.2 s to 0.5 s), twice, in the core
(1 ms cycles): computed torque along the nominal q_d(t), and path velocity control
(`control_core.control.path_velocity_control`). It draws the joint paths on the C-space with
the disc, the distance from the path over time, the path parameter over time (the timing
stretching) and the phase plane with the nominal profile.

    path_tracking_plot [--torque-fraction 0.5] [--load 0] [--output path_tracking.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from control_core.control.joint_control import ComputedTorqueControl
from control_core.control.path_velocity_control import PathVelocityControl, path_error
from control_core.joint_loop import run_drive_limited_loop
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from control_core.model.two_link import TwoLinkArm
from control_core.references.time_optimal import TimeOptimalParametrization

DT = 1e-3
KP, KD = 400.0, 40.0
#: Around the notes' disc: a PRM path (test/test_path_planner.py's start and goal); the spline
#: through it keeps 0.179 m from the disc.
WAYPOINTS = np.array([[-0.2, 0.2], [-0.4, 1.412], [1.4, 2.5]])
#: The notes' disc r = 0.5 m at (-1, 1), and the two-link URDF's link and mass radii [m].
DISC_CENTRE, DISC_RADIUS, LINK_RADIUS, MASS_RADIUS = np.array([-1.0, 1.0]), 0.5, 0.04, 0.08


def run(torque_fraction: float, load: float) -> dict:
    """Both runs: t, q, the path error, and sigma (PVC) or the nominal s(t) (plain)."""
    robot = RobotModel.shipped("two_link_planar")
    dynamics = RigidBodyDynamics(robot)
    trajectory = TimeOptimalParametrization(robot).parametrize(WAYPOINTS)
    limit = torque_fraction * robot.effort_limit
    cycles = round((3.0 * trajectory.duration + 0.5) / DT)

    def disturbance(t: float) -> np.ndarray:
        return np.array([-load, 0.0]) if 0.2 <= t < 0.5 else np.zeros(2)

    tracking = ComputedTorqueControl(dynamics, KP, KD, compensate_losses=True)

    def plain(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        q_d, qd_d, qdd_d = (value[0] for value in trajectory.sample(np.array([t])))
        return tracking.torque(q, qd, q_d, qd_d, qdd_d)

    controller = PathVelocityControl(dynamics, trajectory, KP, KD, limit, DT)
    sigma = [0.0]

    def pvc(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        tau = controller.torque(q, qd)
        sigma.append(controller.sigma)
        return tau

    plain_run = run_drive_limited_loop(dynamics, plain, WAYPOINTS[0], limit, DT, cycles, disturbance)
    pvc_run = run_drive_limited_loop(dynamics, pvc, WAYPOINTS[0], limit, DT, cycles, disturbance)
    nominal_s = np.interp(plain_run.time, trajectory.times, trajectory.grid)
    return {
        "trajectory": trajectory,
        "t": pvc_run.time,
        "plain": (plain_run.positions, path_error(trajectory, plain_run.positions), nominal_s),
        "pvc": (pvc_run.positions, path_error(trajectory, pvc_run.positions), np.array(sigma)),
        "scale": controller.profile_scale,
    }


def plot(result: dict, title: str, output: Path) -> None:
    trajectory, t = result["trajectory"], result["t"]
    figure, ((cspace, error), (timing, phase)) = plt.subplots(2, 2, figsize=(12, 9))
    grid = np.linspace(-np.pi, np.pi, 241)
    theta_1, theta_2 = np.meshgrid(grid, grid, indexing="ij")
    clearance = TwoLinkArm().circle_clearance(
        np.stack([theta_1, theta_2], axis=-1), DISC_CENTRE, DISC_RADIUS, LINK_RADIUS, MASS_RADIUS
    )
    cspace.contourf(theta_1, theta_2, clearance < 0.0, levels=[0.5, 1.5], colors=["0.7"])
    path = trajectory.path(np.linspace(0.0, 1.0, 500))
    cspace.plot(path[:, 0], path[:, 1], "k--", label="path f(s)")
    for key, style, label in (("plain", "C3", "plain tracking"), ("pvc", "C0", "path velocity control")):
        positions, distance, parameter = result[key]
        cspace.plot(positions[:, 0], positions[:, 1], style, label=label)
        error.semilogy(t, np.maximum(distance, 1e-7), style, label=f"{label}: max {distance.max():.3g} rad")
        timing.plot(t, parameter, style, label="nominal s(t)" if key == "plain" else "PVC sigma(t)")
    cspace.set(xlabel="theta_1 [rad]", ylabel="theta_2 [rad]", title="joint paths (grey: the disc in C-space)")
    cspace.legend(loc="lower left")
    error.set(xlabel="t [s]", ylabel="min_s |q(t) - f(s)| [rad]", title="distance from the path")
    error.legend()
    timing.set(xlabel="t [s]", ylabel="path parameter", title="timing: nominal against PVC")
    timing.legend()
    sigma = result["pvc"][2]
    phase.plot(trajectory.grid, np.sqrt(trajectory.squared_speed), "k--", label="nominal s'(s)")
    phase.plot(sigma[1:], np.diff(sigma) / DT, "C0", label=f"PVC sigma' (profile scaled to {result['scale']:.2f})")
    phase.set(xlabel="s", ylabel="s' [1/s]", title="phase plane")
    phase.legend()
    figure.suptitle(title)
    figure.tight_layout()
    output.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(output, dpi=100)
    plt.close(figure)


def main(args: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--torque-fraction", type=float, default=0.5, help="the drives' torque / the URDF's")
    parser.add_argument("--load", type=float, default=0.0, help="load on joint 1 from 0.2 s to 0.5 s [N m]")
    parser.add_argument("--output", type=Path, default=Path("path_tracking.png"), help="the PNG written")
    options = parser.parse_args(args)
    if not 0.0 < options.torque_fraction <= 1.0:
        parser.error(f"--torque-fraction must be in (0, 1], got {options.torque_fraction}")
    result = run(options.torque_fraction, options.load)
    duration = result["trajectory"].duration
    title = (
        f"two-link arm, drives at {options.torque_fraction:.0%} of the torque the timing (T = {duration:.3f} s) "
        f"assumed, load {options.load:g} N m"
    )
    plot(result, title, options.output)
    print(
        f"largest path error: plain {result['plain'][1].max():.4g} rad, PVC {result['pvc'][1].max():.4g} rad; "
        f"{options.output}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
