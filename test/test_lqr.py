"""LQR at the acrobot's upright equilibrium: the Riccati solution checked independently, the
closed loop stable, bad weights and unstabilizable systems refused, and the regulator balancing
the nonlinear acrobot on the sim's effort interface at 1 kHz."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from control_core.control.linearization import linearize
from control_core.control.lqr import LqrRefused, LqrRegulator, lqr
from control_core.joint_loop import run_effort_loop
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from control_core.simulation.simulator import SimulatedRobot

UPRIGHT = np.array([np.pi / 2, 0.0])
#: Drake's acrobot example (AcrobotSpongController): Q = diag(10, 10, 1, 1), R = 1.
Q_DRAKE, R_DRAKE = [10.0, 10.0, 1.0, 1.0], 1.0


@pytest.fixture(scope="module", params=["acrobot", "acrobot_spong"])
def linear(request):
    return linearize(RigidBodyDynamics(RobotModel.shipped(request.param)), UPRIGHT)


def test_riccati_residual_gain_and_closed_loop_poles(linear):
    A, B = linear.A, linear.B
    Q, R = np.diag(Q_DRAKE), np.array([[R_DRAKE]])
    gains = lqr(A, B, Q_DRAKE, R_DRAKE)
    S = gains.S
    residual = A.T @ S + S @ A - S @ B @ np.linalg.solve(R, B.T) @ S + Q
    scale = np.linalg.norm(A.T @ S) * 2 + np.linalg.norm(S @ B @ np.linalg.solve(R, B.T) @ S) + np.linalg.norm(Q)
    assert np.linalg.norm(residual) / scale <= 1e-9, f"relative Riccati residual {np.linalg.norm(residual) / scale}"
    np.testing.assert_allclose(gains.K, np.linalg.solve(R, B.T @ S), rtol=1e-9)
    # python-control solves with scipy underneath: this checks the wrapper, the residual checks the math
    np.testing.assert_allclose(S, scipy.linalg.solve_continuous_are(A, B, Q, R), rtol=1e-8)
    poles = np.linalg.eigvals(A - B @ gains.K)
    assert poles.real.max() < 0.0, f"closed-loop poles {poles}"
    np.testing.assert_allclose(np.sort_complex(gains.poles), np.sort_complex(poles), rtol=1e-9)


@pytest.mark.parametrize(
    ("Q", "R", "reason"),
    [
        ([10.0, -1.0, 1.0, 1.0], 1.0, "Q must be positive semidefinite"),
        (np.triu(np.ones((4, 4))), 1.0, "Q must be symmetric"),
        ([10.0, 10.0, np.nan, 1.0], 1.0, "Q must be finite"),
        ([1.0, 1.0, 1.0], 1.0, "Q must be 4 diagonal values or a 4 x 4 matrix"),
        ("heavy", 1.0, "Q must be numbers"),
        (Q_DRAKE, 0.0, "R must be positive definite"),
        (Q_DRAKE, -1.0, "R must be positive definite"),
        (Q_DRAKE, [1.0, 1.0], "R must be 1 diagonal values"),
        (np.zeros(4), 1.0, r"\(Q, A\) is not detectable"),
    ],
)
def test_bad_weights_are_refused_with_the_reason(linear, Q, R, reason):
    with pytest.raises(LqrRefused, match=reason):
        lqr(linear.A, linear.B, Q, R)


def test_full_and_flat_weight_matrices_give_the_diagonal_ones_gains(linear):
    diagonal = lqr(linear.A, linear.B, Q_DRAKE, R_DRAKE)
    full = lqr(linear.A, linear.B, np.diag(Q_DRAKE), [[R_DRAKE]])
    flat = lqr(linear.A, linear.B, np.diag(Q_DRAKE).ravel().tolist(), [R_DRAKE])
    np.testing.assert_array_equal(full.K, diagonal.K)
    np.testing.assert_array_equal(flat.K, diagonal.K)


def test_an_unstabilizable_system_is_refused(linear):
    """Torque at the shoulder of an arm whose elbow is welded: modelled here as B = 0, nothing moves
    the unstable modes."""
    with pytest.raises(LqrRefused, match=r"\(A, B\) is not stabilizable"):
        lqr(linear.A, np.zeros_like(linear.B), Q_DRAKE, R_DRAKE)


@pytest.mark.parametrize(
    ("name", "offset"),
    [("acrobot_spong", (0.05, 0.05)), ("acrobot", (0.05, -0.05)), ("acrobot", (0.02, 0.02))],
)
def test_lqr_balances_the_nonlinear_acrobot_from_off_upright_within_5_s(name, offset):
    """Drake's weights; the sim integrates at dt = 1 ms (one sub-step) with tau held over it.
    (The notes' point-mass acrobot falls from (+0.05, +0.05): its linear closed loop already
    swings the elbow by 1.8 rad from there, far outside the linear range.)"""
    robot = RobotModel.shipped(name)
    dynamics = RigidBodyDynamics(robot, substeps=1)
    regulator = LqrRegulator(dynamics, UPRIGHT, Q_DRAKE, R_DRAKE)
    sim = SimulatedRobot(robot, 0.001, initial_positions=UPRIGHT + offset, dynamics=dynamics)
    run = run_effort_loop(regulator.torque, sim, 5000)
    distance = np.linalg.norm(np.hstack([run.positions - UPRIGHT, run.velocities]), axis=1)
    outside = np.flatnonzero(distance >= 1e-4)
    settled = run.time[outside[-1] + 1] if outside.size and outside[-1] < run.time.size - 1 else None
    # measured: 4.918 s (Spong, +-0.05), 4.554 s (acrobot, +0.05/-0.05), 4.768 s (acrobot, +0.02)
    assert settled is not None and settled <= 5.0, f"|x - x*| at 5 s = {distance[-1]:.3g}"
    assert np.all(run.torques[:, 0] == 0.0) and sim.passive_torque_commands == 0, "a torque at the shoulder"
    assert np.abs(run.torques[:, 1]).max() <= robot.effort_limit[1]
    print(
        f"{name} from {offset}: |x - x*| < 1e-4 from t = {settled:.3f} s, max |tau_2| = "
        f"{np.abs(run.torques[:, 1]).max():.2f} N m"
    )


def test_the_regulator_refuses_a_non_equilibrium_and_a_bad_torque_limit():
    dynamics = RigidBodyDynamics(RobotModel.shipped("acrobot"))
    with pytest.raises(ValueError, match="not an equilibrium"):
        LqrRegulator(dynamics, [np.pi / 4, np.pi / 2], Q_DRAKE, R_DRAKE)
    with pytest.raises(LqrRefused, match="torque_limit must be finite and > 0"):
        LqrRegulator(dynamics, UPRIGHT, Q_DRAKE, R_DRAKE, torque_limit=np.nan)


def test_angle_errors_wrap_so_a_full_turn_is_the_same_equilibrium():
    regulator = LqrRegulator(RigidBodyDynamics(RobotModel.shipped("acrobot_spong")), UPRIGHT, Q_DRAKE, R_DRAKE)
    q = UPRIGHT + [0.03, -0.02]
    qd = np.array([0.1, -0.2])
    np.testing.assert_allclose(
        regulator.torque(q + [2 * np.pi, -4 * np.pi], qd), regulator.torque(q, qd), rtol=0, atol=1e-9
    )
