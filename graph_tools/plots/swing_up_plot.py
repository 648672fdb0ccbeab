"""swing_up_plot: the acrobot's swing-up in the core, as a PNG of theta(t), tau(t) and E(t) - E*.

Runs `SpongSwingUp` (Drake's gains and weights, |tau_2| <= 20 N m) on SimulatedRobot's effort
interface (dt = 1 ms, one sub-step) from rest 0.1 rad off hanging straight down, and draws
the joint angles' errors from upright (wrapped), the elbow torque and the energy error, with
the stretches where the LQR balances shaded.

    swing_up_plot [--robot acrobot_spong] [--duration 20] [--output swing_up.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from control_core.control.lqr import LqrRegulator
from control_core.control.swing_up import BALANCE, SpongSwingUp
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from control_core.simulation.simulator import SimulatedRobot

UPRIGHT = np.array([np.pi / 2, 0.0])
DT = 0.001


def simulate(robot: str, duration: float) -> dict[str, np.ndarray]:
    """t, the state errors x - x* (wrapped), tau_2, E - E* and the balance mask, per step."""
    dynamics = RigidBodyDynamics(RobotModel.shipped(robot), substeps=1)
    controller = SpongSwingUp(dynamics, LqrRegulator(dynamics, UPRIGHT, [10.0, 10.0, 1.0, 1.0], 1.0, 20.0))
    sim = SimulatedRobot(dynamics.robot, DT, initial_positions=[-np.pi / 2 + 0.1, -0.1], dynamics=dynamics)
    steps = round(duration / DT)
    errors, torques, energy, balancing = np.empty((steps, 4)), np.empty(steps), np.empty(steps), np.empty(steps, bool)
    for k in range(steps):
        errors[k] = controller.balance.state_error(sim.q, sim.velocity)
        energy[k] = dynamics.energy(sim.q, sim.velocity) - controller.target_energy
        tau = controller.torque(sim.q, sim.velocity)
        torques[k], balancing[k] = tau[1], controller.mode == BALANCE
        sim.set_effort_command(tau)
        sim.step()
    return {"t": np.arange(steps) * DT, "errors": errors, "tau": torques, "energy": energy, "balancing": balancing}


def plot(robot: str, run: dict[str, np.ndarray], path: Path) -> None:
    t = run["t"]
    figure, (angles, torque, energy) = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    angles.plot(t, run["errors"][:, 0], label="theta_1 - pi/2")
    angles.plot(t, run["errors"][:, 1], label="theta_2")
    angles.set_ylabel("angle from upright [rad]")
    angles.legend(loc="upper right")
    torque.plot(t, run["tau"], color="tab:red")
    torque.set_ylabel("tau_2 [N m]")
    energy.plot(t, run["energy"], color="tab:green")
    energy.set_ylabel("E - E* [J]")
    energy.set_xlabel("t [s]")
    for axes in (angles, torque, energy):
        axes.fill_between(t, 0, 1, where=run["balancing"], color="0.85", transform=axes.get_xaxis_transform())
        axes.grid(True, alpha=0.3)
    angles.set_title(f"{robot}: Spong swing-up, then LQR (shaded: balancing)")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def main(args: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", default="acrobot_spong")
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--output", type=Path, default=Path("swing_up.png"))
    options = parser.parse_args(args)
    run = simulate(options.robot, options.duration)
    plot(options.robot, run, options.output)
    distance = np.linalg.norm(run["errors"], axis=1)
    outside = np.flatnonzero(distance >= 1e-3)
    settled = (
        "never" if outside.size and outside[-1] == distance.size - 1 else f"from {run['t'][outside[-1] + 1]:.3f} s"
    )
    print(
        f"{options.robot}: |x - x*| < 1e-3 {settled}; max |tau_2| {np.abs(run['tau']).max():.2f} N m; {options.output}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
