"""Time-varying LQR along the acrobot's swing-up: the Riccati recursion's fixed point is the
algebraic Riccati equation's, and the tracked runs from perturbed starts return to the nominal
while open-loop playback of the nominal torques does not."""

from __future__ import annotations

import numpy as np
import pytest

from control_core.control.lqr import LqrRegulator
from control_core.control.swing_up import SpongSwingUp
from control_core.control.tvlqr import NominalTrajectory, TimeVaryingLqr
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from control_core.simulation.simulator import SimulatedRobot

UPRIGHT = np.array([np.pi / 2, 0.0])
DT = 0.001
Q, R = [10.0, 10.0, 1.0, 1.0], 1.0
HORIZON = 10000  # 10 s: the swing-up is caught for good at 7.2 s


@pytest.fixture(scope="module")
def dynamics() -> RigidBodyDynamics:
    return RigidBodyDynamics(RobotModel.shipped("acrobot_spong"), substeps=1)


@pytest.fixture(scope="module")
def balance(dynamics) -> LqrRegulator:
    return LqrRegulator(dynamics, UPRIGHT, Q, R, torque_limit=20.0)


@pytest.fixture(scope="module")
def swing_up(dynamics, balance) -> NominalTrajectory:
    """Spong's swing-up from rest 0.1 rad off hanging down, recorded: x0_k and u0_k = tau_2."""
    controller = SpongSwingUp(dynamics, balance)
    sim = SimulatedRobot(dynamics.robot, DT, initial_positions=[-np.pi / 2 + 0.1, -0.1], dynamics=dynamics)
    states, inputs = [np.concatenate([sim.q, sim.velocity])], []
    for _ in range(HORIZON):
        tau = controller.torque(sim.q, sim.velocity)
        sim.set_effort_command(tau)
        sim.step()
        states.append(np.concatenate([sim.q, sim.velocity]))
        inputs.append(tau[1:])
    return NominalTrajectory(DT, np.array(states), np.array(inputs))


def test_at_rest_upright_the_recursion_keeps_the_algebraic_riccati_solution(dynamics, balance):
    """A nominal that sits at x* with u0 = 0: S_k must stay at the CARE's S (to O(dt))."""
    still = NominalTrajectory(DT, np.tile(np.concatenate([UPRIGHT, [0.0, 0.0]]), (1001, 1)), np.zeros((1000, 1)))
    tracker = TimeVaryingLqr(dynamics, still, Q, R, balance)
    S = balance.gains.S
    assert np.abs(tracker.cost_to_go[0] - S).max() / np.abs(S).max() < 1e-2
    np.testing.assert_allclose(tracker.gains[0], balance.gains.K, rtol=2e-2)


def deviation(nominal: NominalTrajectory, k: int, q: np.ndarray, qd: np.ndarray) -> float:
    error = np.concatenate([q, qd]) - nominal.states[k]
    error[:2] = (error[:2] + np.pi) % (2 * np.pi) - np.pi
    return float(np.linalg.norm(error))


@pytest.mark.parametrize(("start", "offset"), [(0, (0.1, 0.0)), (0, (0.0, 0.1)), (4000, (0.1, 0.1))])
def test_tvlqr_brings_perturbed_starts_back_to_the_swing_up_and_playback_does_not(
    dynamics, balance, swing_up, start, offset
):
    tracker = TimeVaryingLqr(dynamics, swing_up, Q, R, balance)
    result = {}
    for name in ("tracked", "open loop"):
        sim = SimulatedRobot(
            dynamics.robot, DT, initial_positions=swing_up.states[start][:2] + offset, dynamics=dynamics
        )
        sim.velocity = swing_up.states[start][2:].copy()
        largest = 0.0
        for k in range(start, HORIZON):
            if name == "tracked":
                tau = tracker.torque(k, sim.q, sim.velocity)
            else:
                tau = np.concatenate([[0.0], swing_up.inputs[k]])
            sim.set_effort_command(tau)
            sim.step()
            largest = max(largest, deviation(swing_up, k + 1, sim.q, sim.velocity))
        result[name] = (largest, deviation(swing_up, HORIZON, sim.q, sim.velocity))
    # measured (10 s nominal): tracked back within 2e-3 of x0(T), open loop 4 to 14 away
    assert result["tracked"][1] < 1e-2 < 1.0 < result["open loop"][1], result
    print(
        f"start {start * DT:.0f} s + {offset}: max |x - x0| tracked {result['tracked'][0]:.3g}, open loop "
        f"{result['open loop'][0]:.3g}; at 10 s {result['tracked'][1]:.3g} vs {result['open loop'][1]:.3g}"
    )
