"""region_of_attraction: where the LQR balances the acrobot, as a PNG map.

A grid of initial offsets (dtheta_1, dtheta_2) from the upright equilibrium, at rest, each
simulated in the core (SimulatedRobot's effort interface, dt = 1 ms, one sub-step) under
the LQR (`LqrRegulator`, Q and R as given, |u| within the torque limit). A start counts as
balanced when |x - x*| < tolerance within the horizon, as fallen as soon as an angle error
passes pi/2. The summary gives the fraction balanced and the largest offset r such that
every grid start with max(|dtheta_1|, |dtheta_2|) <= r balanced.

    region_of_attraction [--robot acrobot_spong] [--extent 0.5] [--points 21] [--output roa.png]
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from control_core.control.lqr import LqrRegulator
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from control_core.simulation.simulator import SimulatedRobot

UPRIGHT = np.array([np.pi / 2, 0.0])
DT = 0.001


@dataclass(frozen=True)
class AttractionMap:
    """balanced[i, j]: the start UPRIGHT + (offsets[i], offsets[j]) at rest balanced."""

    robot: str
    offsets: np.ndarray
    balanced: np.ndarray

    @property
    def fraction(self) -> float:
        return float(self.balanced.mean())

    def largest_safe_offset(self) -> float:
        """The largest r [rad] of the grid with every start of max(|o_1|, |o_2|) <= r balanced (0: none)."""
        o1, o2 = np.meshgrid(self.offsets, self.offsets, indexing="ij")
        size = np.maximum(np.abs(o1), np.abs(o2))
        safe = 0.0
        for radius in np.unique(size):
            if not self.balanced[size <= radius].all():
                break
            safe = float(radius)
        return safe


def balances(
    regulator: LqrRegulator, dynamics: RigidBodyDynamics, offset: np.ndarray, horizon: float, tolerance: float
) -> bool:
    """True when the LQR brings the start UPRIGHT + offset (at rest) within `tolerance` of x* in `horizon` s."""
    sim = SimulatedRobot(
        dynamics.robot, DT, initial_positions=UPRIGHT + offset, enforce_limits=False, dynamics=dynamics
    )
    for _ in range(round(horizon / DT)):
        error = regulator.state_error(sim.q, sim.velocity)
        if np.linalg.norm(error) < tolerance:
            return True
        if np.abs(error[:2]).max() > np.pi / 2:
            return False
        sim.set_effort_command(regulator.torque(sim.q, sim.velocity))
        sim.step()
    return False


def attraction_map(
    robot: str,
    offsets: np.ndarray,
    Q: object,
    R: object,
    torque_limit: float | None = None,
    horizon: float = 10.0,
    tolerance: float = 1e-3,
) -> AttractionMap:
    dynamics = RigidBodyDynamics(RobotModel.shipped(robot), substeps=1)
    regulator = LqrRegulator(dynamics, UPRIGHT, Q, R, torque_limit)
    balanced = np.array(
        [[balances(regulator, dynamics, np.array([a, b]), horizon, tolerance) for b in offsets] for a in offsets]
    )
    return AttractionMap(robot, np.asarray(offsets, dtype=float), balanced)


def plot(result: AttractionMap, path: Path) -> None:
    step = result.offsets[1] - result.offsets[0] if result.offsets.size > 1 else 1.0
    edges = [result.offsets[0] - step / 2, result.offsets[-1] + step / 2]
    figure, axes = plt.subplots(figsize=(5.5, 5))
    axes.imshow(result.balanced.T, origin="lower", extent=[*edges, *edges], cmap="RdYlGn", vmin=0, vmax=1)
    safe = result.largest_safe_offset()
    axes.add_patch(plt.Rectangle((-safe, -safe), 2 * safe, 2 * safe, fill=False, edgecolor="k", linestyle="--"))
    axes.set_xlabel("theta_1 - pi/2 at start [rad]")
    axes.set_ylabel("theta_2 at start [rad]")
    axes.set_title(
        f"{result.robot}: the LQR balances {100 * result.fraction:.0f} % (green)\n"
        f"every start within +-{safe:.3f} rad (dashed) balances"
    )
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def main(args: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", default="acrobot_spong")
    parser.add_argument("--extent", type=float, default=0.5, help="offsets in [-extent, extent] rad")
    parser.add_argument("--points", type=int, default=21, help="grid points per axis")
    parser.add_argument("--Q", type=float, nargs=4, default=[10.0, 10.0, 1.0, 1.0])
    parser.add_argument("--R", type=float, default=1.0)
    parser.add_argument("--output", type=Path, default=Path("region_of_attraction.png"))
    options = parser.parse_args(args)
    offsets = np.linspace(-options.extent, options.extent, options.points)
    result = attraction_map(options.robot, offsets, options.Q, options.R)
    plot(result, options.output)
    print(
        f"{options.robot}: {100 * result.fraction:.1f} % of {result.balanced.size} starts balanced; every start "
        f"within +-{result.largest_safe_offset():.4f} rad on both joints balanced; map in {options.output}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
