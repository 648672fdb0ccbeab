"""PID joint control on the notes' two-link arm under gravity: the integrator removes the
steady-state error PD leaves, and the anti-windup keeps the integral bounded in saturation."""

from __future__ import annotations

import numpy as np
import pytest

from control_core.control.joint_control import PDControl, PIDControl
from control_core.joint_loop import run_effort_loop
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from control_core.simulation.simulator import SimulatedRobot

G_ACC = 9.81
#: The notes' experiment (as test_dynamics.py): hanging at rest, sent to theta*, k_P = -50, k_D = -20.
START = np.array([-np.pi / 2, 0.0])
TARGET = np.array([np.pi / 6, np.pi / 6])
KP, KD, KI = 50.0, 20.0, 20.0
DT = 0.001


def notes_gravity(theta: np.ndarray) -> np.ndarray:
    """The notes' G(theta) for m1 = m2 = 1 kg, l1 = l2 = 1 m, written out by hand."""
    c1, c12 = np.cos(theta[0]), np.cos(theta[0] + theta[1])
    return np.array([2.0 * G_ACC * c1 + G_ACC * c12, G_ACC * c12])


def pd_steady_state_error() -> np.ndarray:
    """e with Kp e = G(theta* - e), PD's rest point, by fixed-point iteration (a contraction:
    |dG/dtheta| <= 3 g sqrt 2 < Kp)."""
    error = np.zeros(2)
    for _ in range(200):
        error = notes_gravity(TARGET - error) / KP
    return error


@pytest.fixture(scope="module")
def dynamics() -> RigidBodyDynamics:
    return RigidBodyDynamics(RobotModel.shipped("two_link_planar"), substeps=1)


def run(dynamics: RigidBodyDynamics, torque_of, seconds: float):
    """tau = torque_of(q, qd) every DT from START, on the sim's effort interface (no position limits)."""
    sim = SimulatedRobot(dynamics.robot, DT, initial_positions=START, enforce_limits=False, dynamics=dynamics)
    return run_effort_loop(torque_of, sim, round(seconds / DT))


def test_pd_leaves_the_closed_form_error_and_pid_removes_it(dynamics):
    expected = pd_steady_state_error()
    np.testing.assert_allclose(expected, [0.5804, 0.1887], atol=1e-4)  # the figure
    pd = run(dynamics, PDControl(KP, KD, TARGET).torque, 10.0)
    np.testing.assert_allclose(TARGET - pd.positions[-1], expected, atol=1e-5)

    pid = PIDControl(KP, KI, KD, TARGET, DT, torque_limit=dynamics.robot.effort_limit)
    history = run(dynamics, pid.torque, 16.0)
    error = np.abs(TARGET - history.positions).max(axis=1)
    # measured: below 1e-4 rad from 13.11 s on; 8e-7 rad at 20 s
    assert error[history.time >= 14.0].max() < 1e-4, f"|e| after 14 s up to {error[history.time >= 14.0].max()}"
    # at rest the integral term holds the arm: Ki I = G(theta*)
    np.testing.assert_allclose(KI * pid.integral, notes_gravity(TARGET), rtol=1e-3)
    travel = np.sign(TARGET - START)
    overshoot = np.maximum((history.positions - TARGET) * travel, 0.0).max(axis=0) / np.abs(TARGET - START)
    # measured: 3.4 % (joint 1) and 12.2 % (joint 2) of the travel
    assert np.all(overshoot < 0.15), f"overshoot {overshoot * 100} % of the travel"
    print(
        f"PID: |e| < 1e-4 rad from {history.time[np.flatnonzero(error >= 1e-4)[-1] + 1]:.3f} s, "
        f"overshoot {np.round(overshoot * 100, 2)} %"
    )


def test_anti_windup_keeps_the_integral_to_the_holding_torque_and_the_overshoot_small():
    """With 30 N m motors the swing up saturates joint 1 for a while. A plain integrator (no limit
    known to the PID; the sim clamps) winds up beyond Ki I = G(theta*) and overshoots; the clamped
    one never integrates past what it will hold at rest."""
    urdf = RobotModel.shipped("two_link_planar").urdf.replace('effort="100.0"', 'effort="30.0"')
    weak = RigidBodyDynamics(RobotModel(urdf), substeps=1)
    results = {}
    for name, limit in (("plain", None), ("anti-windup", 30.0)):
        pid = PIDControl(KP, KI, KD, TARGET, DT, torque_limit=limit)
        integrals = []

        def torque(q, qd, pid=pid, integrals=integrals):
            integrals.append(pid.integral[0])
            return pid.torque(q, qd)

        history = run(weak, torque, 15.0)
        overshoot = max(0.0, (history.positions[:, 0] - TARGET[0]).max())
        results[name] = (np.abs(integrals).max(), overshoot, np.abs(TARGET - history.positions[-1]).max())
    holding = notes_gravity(TARGET)[0] / KI  # I_1 at rest at theta*: 1.095 rad s
    (plain_peak, plain_overshoot, _), (peak, overshoot, final) = results["plain"], results["anti-windup"]
    # measured: peak I_1 1.455 vs 1.095 rad s; overshoot 0.289 vs 0.002 rad; anti-windup |e| 4e-6 at 15 s
    assert peak <= holding * 1.001 < plain_peak / 1.2, f"peak I_1: {peak} clamped, {plain_peak} plain"
    assert overshoot < 0.01 < 0.2 < plain_overshoot, f"overshoot of joint 1: {overshoot} vs {plain_overshoot} rad"
    assert final < 1e-4, f"|e| at 15 s = {final} rad"
    print(
        f"windup: peak I_1 {peak:.3f} (plain {plain_peak:.3f}) rad s, overshoot {overshoot:.4f} (plain "
        f"{plain_overshoot:.3f}) rad"
    )


def test_bad_pid_settings_are_refused_with_the_name():
    for make, name in (
        (lambda: PIDControl(50.0, -1.0, 20.0, TARGET, DT), "ki"),
        (lambda: PIDControl(50.0, np.nan, 20.0, TARGET, DT), "ki"),
        (lambda: PIDControl(50.0, 1.0, 20.0, TARGET, 0.0), "dt"),
        (lambda: PIDControl(50.0, 1.0, 20.0, TARGET, DT, torque_limit=0.0), "torque_limit"),
    ):
        with pytest.raises(ValueError, match=name):
            make()
