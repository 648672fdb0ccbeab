"""acrobot_spong's swing-up against Drake's own example (not part of `make bench` or CI).

Drake (pydrake.examples: AcrobotPlant, AcrobotSpongController; k_e 5, k_p 50, k_d 5, LQR at
upright with Q = diag(10, 10, 1, 1), R = 1, switching below a cost to go of 1e3, |tau| <= 20 N m
as Drake clamps it) from Drake's run_swing_up start, theta = (0.1, -0.1), theta' = (0, 0.02),
with Drake's default simulator (error-controlled RK3), sampled every 1 ms; beside it
`SpongSwingUp` with the same gains and limits on `SimulatedRobot` (dt = 1 ms, semi-implicit Euler,
1 and 10 sub-steps). Drake's theta_1 is 0 hanging down, this package's q_1 = theta_1 - pi/2.

Drake needs Python >= 3.12 (its 1.58.0 wheels are cp312-abi3; this package's venv is 3.11), so
it runs in a venv of its own that this script calls:

    /root/.pyenv/versions/3.12.1/bin/python3 -m venv /tmp/drakevenv
    /tmp/drakevenv/bin/pip install drake==1.58.0
    .venv/bin/python -m benchmarks.acrobot_drake [--drake-python /tmp/drakevenv/bin/python] [--duration 30]

Reported: when each run is within 1e-3 of upright for good (|x - x*| < 1e-3 to the end, held
>= 10 s), the first hand-over to the LQR, the largest |theta - theta_Drake| over the first
0.25, 0.5 and 1 s, and, at 200 random states, the plant's xdot and the controller's tau against
Drake's (the closed loops are chaotic: 1e-3 apart at 0.25 s grows to radians by 1 s).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

DT = 0.001
DRAKE_START = np.array([0.1, -0.1, 0.0, 0.02])  # theta_1, theta_2, theta_1', theta_2' (run_swing_up.cc)
TOLERANCE = 1e-3


def run_drake(duration: float, output: Path) -> None:
    """Drake's AcrobotPlant under AcrobotSpongController, logged every DT into `output` (npz)."""
    from pydrake.examples import AcrobotPlant, AcrobotSpongController  # the Drake venv only
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput

    builder = DiagramBuilder()
    plant = builder.AddSystem(AcrobotPlant())
    controller = builder.AddSystem(AcrobotSpongController())
    builder.Connect(plant.get_output_port(0), controller.get_input_port(0))
    builder.Connect(controller.get_output_port(0), plant.get_input_port(0))
    states = LogVectorOutput(plant.get_output_port(0), builder, DT)
    torques = LogVectorOutput(controller.get_output_port(0), builder, DT)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant.GetMyMutableContextFromRoot(context).SetContinuousState(DRAKE_START)
    simulator.AdvanceTo(duration)
    state_log, torque_log = states.FindLog(context), torques.FindLog(context)
    # The plant's xdot and the controller's tau at the same random states (chaos-free checks).
    samples = random_states()
    plant_context, controller_context = plant.CreateDefaultContext(), controller.CreateDefaultContext()
    derivatives, laws = [], []
    for x, u in samples:
        plant_context.SetContinuousState(x)
        plant.get_input_port(0).FixValue(plant_context, [u])
        derivatives.append(plant.EvalTimeDerivatives(plant_context).CopyToVector())
        controller.get_input_port(0).FixValue(controller_context, x)
        laws.append(controller.get_output_port(0).Eval(controller_context)[0])
    np.savez(
        output,
        time=state_log.sample_times(),
        state=state_log.data().T,
        torque=torque_log.data().T,
        xdot=np.array(derivatives),
        law=np.array(laws),
    )


def random_states(count: int = 200) -> list[tuple[np.ndarray, float]]:
    """(x, u) in Drake's convention, the same in both venvs (a seeded generator); a quarter of them
    near upright, where the LQR acts."""
    rng = np.random.default_rng(14)
    samples = []
    for k in range(count):
        near = k % 4 == 0
        angles = np.array([np.pi, 0.0]) + rng.uniform(-0.05, 0.05, 2) if near else rng.uniform(-np.pi, np.pi, 2)
        rates = rng.uniform(-0.05, 0.05, 2) if near else rng.uniform(-5.0, 5.0, 2)
        samples.append((np.concatenate([angles, rates]), float(rng.uniform(-20.0, 20.0))))
    return samples


def acrobot_spong(substeps: int = 1) -> tuple[object, object]:
    """Our model of acrobot_spong (integrated at `substeps` per dt) and the swing-up with Drake's gains
    and limits."""
    from control_core.control.lqr import LqrRegulator
    from control_core.control.swing_up import SpongSwingUp
    from control_core.model.dynamics import RigidBodyDynamics
    from control_core.model.robot_model import RobotModel

    dynamics = RigidBodyDynamics(RobotModel.shipped("acrobot_spong"), substeps=substeps)
    balance = LqrRegulator(dynamics, np.array([np.pi / 2, 0.0]), [10.0, 10.0, 1.0, 1.0], 1.0, torque_limit=20.0)
    return dynamics, SpongSwingUp(dynamics, balance, k_e=5.0, k_p=50.0, k_d=5.0, threshold=1e3)


def compare_pointwise(drake: dict[str, np.ndarray]) -> tuple[float, float, float]:
    """max |xdot - xdot_Drake| / max |xdot_Drake| over the random (x, u), and the largest |tau - tau_Drake|
    [N m] of the swing-up law (clamped to 20) and of the LQR law, at the same states."""
    dynamics, controller = acrobot_spong()
    offset = np.array([np.pi / 2, 0.0])
    accelerations, swing, balance = [], [], []
    for (x, u), drake_law in zip(random_states(), drake["law"], strict=True):
        q, qd = x[:2] - offset, x[2:]
        accelerations.append(dynamics.acceleration(q, qd, np.array([0.0, u])))
        tau = controller.torque(q, qd)[1]
        (balance if controller.mode == "balance" else swing).append(abs(tau - drake_law))
    ours = np.hstack([np.array([x[2:] for x, _ in random_states()]), np.array(accelerations)])
    relative = np.abs(ours - drake["xdot"]).max() / np.abs(drake["xdot"]).max()
    return float(relative), max(swing, default=np.nan), max(balance, default=np.nan)


def run_ours(duration: float, substeps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """SpongSwingUp on SimulatedRobot from the same start: t_k, x_k in Drake's convention, tau_k, mode_k."""
    from control_core.simulation.simulator import SimulatedRobot

    dynamics, controller = acrobot_spong(substeps)
    offset = np.array([np.pi / 2, 0.0])
    sim = SimulatedRobot(dynamics.robot, DT, initial_positions=DRAKE_START[:2] - offset, dynamics=dynamics)
    sim.velocity = DRAKE_START[2:].copy()
    times, states, torques, modes = [0.0], [DRAKE_START.copy()], [], []
    for _ in range(round(duration / DT)):
        tau = controller.torque(sim.q, sim.velocity)
        torques.append(tau[1])
        modes.append(controller.mode)
        sim.set_effort_command(tau)
        sim.step()
        times.append(sim.time)
        states.append(np.concatenate([sim.q + offset, sim.velocity]))
    return np.array(times), np.array(states), np.array(torques), modes


def upright_error(state: np.ndarray) -> np.ndarray:
    """|x - x*| in Drake's convention (x* = (pi, 0, 0, 0)), angles wrapped into [-pi, pi)."""
    error = state - np.array([np.pi, 0.0, 0.0, 0.0])
    error[:, :2] = (error[:, :2] + np.pi) % (2.0 * np.pi) - np.pi
    return np.linalg.norm(error, axis=1)


def balanced_from(time: np.ndarray, state: np.ndarray) -> float | None:
    """The time from which |x - x*| < TOLERANCE to the end of the run, if that lasts >= 10 s."""
    outside = np.flatnonzero(upright_error(state) >= TOLERANCE)
    start = time[outside[-1] + 1] if outside.size else time[0]
    if outside.size and outside[-1] + 1 >= time.size:
        return None
    return float(start) if time[-1] - start >= 10.0 else None


def main(args: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--drake-python", default="/tmp/drakevenv/bin/python")
    parser.add_argument("--duration", type=float, default=30.0)
    parser.add_argument("--drake-only", type=Path, help=argparse.SUPPRESS)  # the Drake venv's half
    options = parser.parse_args(args)
    if options.drake_only is not None:
        run_drake(options.duration, options.drake_only)
        return 0
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "drake.npz"
        command = [options.drake_python, __file__, "--duration", str(options.duration), "--drake-only", str(path)]
        subprocess.run(command, check=True, cwd=folder)
        drake = dict(np.load(path))
    relative, swing, balance = compare_pointwise(drake)
    print(
        f"same states, {len(drake['law'])} random (x, u): max |xdot - xdot_Drake| / max |xdot_Drake| = {relative:.3g}; "
        f"max |tau - tau_Drake| swing-up law {swing:.3g} N m, LQR law {balance:.3g} N m"
    )
    drake_from = balanced_from(drake["time"], drake["state"])
    print(
        f"Drake: within {TOLERANCE} from {drake_from} s; max |tau| {np.abs(drake['torque']).max():.3f} N m; "
        f"{drake['time'].size} samples"
    )
    for substeps in (1, 10):
        time, state, torque, modes = run_ours(options.duration, substeps)
        ours_from = balanced_from(time, state)
        first_balance = next((k * DT for k, mode in enumerate(modes) if mode == "balance"), None)
        samples = min(time.size, drake["time"].size)
        np.testing.assert_allclose(time[:samples], drake["time"][:samples], atol=1e-9)
        deviations = []
        for horizon in (0.25, 0.5, 1.0):
            window = slice(0, round(horizon / DT) + 1)
            deviations.append(np.abs(state[window, :2] - drake["state"][window, :2]).max())
        print(
            f"ours, {substeps} sub-step(s): within {TOLERANCE} from {ours_from} s; first hand-over to the LQR at "
            f"{first_balance} s; max |tau| {np.abs(torque).max():.3f} N m; "
            "max |theta - theta_Drake| over 0.25 / 0.5 / 1 s: " + " / ".join(f"{d:.3g}" for d in deviations) + " rad"
        )
    return 0


if __name__ == "__main__":
    if "--drake-only" not in sys.argv:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    raise SystemExit(main())
