"""Linearization at an equilibrium: pinocchio's analytical ABA derivatives against central finite
differences of the forward dynamics, and equilibria that are not ones refused."""

from __future__ import annotations

import numpy as np
import pytest

from control_core.control.linearization import EquilibriumRefused, linearize, state_derivatives
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel

UPRIGHT = np.array([np.pi / 2, 0.0])
STEP = 1e-6


def numeric_derivatives(dynamics: RigidBodyDynamics, x: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """df/dx and df/dtau of xdot = (qd, qdd) by central differences of ABA with the joint losses."""
    n = dynamics.n

    def f(x: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return np.concatenate([x[n:], dynamics.acceleration(x[:n], x[n:], tau)])

    A = np.column_stack([(f(x + STEP * e, tau) - f(x - STEP * e, tau)) / (2 * STEP) for e in np.eye(2 * n)])
    B = np.column_stack([(f(x, tau + STEP * e) - f(x, tau - STEP * e)) / (2 * STEP) for e in np.eye(n)])
    return A, B


@pytest.mark.parametrize("name", ["acrobot", "acrobot_spong"])
def test_A_and_B_at_upright_equal_finite_differences_of_aba(name):
    dynamics = RigidBodyDynamics(RobotModel.shipped(name))
    linear = linearize(dynamics, UPRIGHT)
    np.testing.assert_array_equal(linear.x_star, [np.pi / 2, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(linear.u_star, [0.0], atol=1e-12)
    A, B_tau = numeric_derivatives(dynamics, linear.x_star, np.zeros(2))
    np.testing.assert_allclose(linear.A, A, rtol=0, atol=1e-6)
    np.testing.assert_allclose(linear.B, B_tau[:, [1]], rtol=0, atol=1e-6)  # u = tau_2 alone
    # Upright is unstable: the linearization has an eigenvalue in the right half-plane.
    assert np.linalg.eigvals(linear.A).real.max() > 1.0


@pytest.mark.parametrize("name", ["acrobot_spong", "kuka_kr5"])
def test_state_derivatives_equal_finite_differences_at_random_moving_states(name):
    """Off equilibrium, moving, with torques: damping and the KR5's smoothed Coulomb friction included."""
    dynamics = RigidBodyDynamics(RobotModel.shipped(name))
    robot = dynamics.robot
    rng = np.random.default_rng(2)
    for _ in range(10):
        q = rng.uniform(np.maximum(robot.lower, -3.0), np.minimum(robot.upper, 3.0))
        qd = rng.uniform(-2.0, 2.0, robot.nq)
        tau = rng.uniform(-0.3, 0.3, robot.nq) * np.maximum(robot.effort_limit, 1.0)
        A, B = state_derivatives(dynamics, q, qd, tau)
        A_numeric, B_numeric = numeric_derivatives(dynamics, np.concatenate([q, qd]), tau)
        scale = max(1.0, np.abs(A_numeric).max())
        np.testing.assert_allclose(A / scale, A_numeric / scale, rtol=0, atol=1e-6)
        np.testing.assert_allclose(B, B_numeric, rtol=0, atol=1e-6)


def test_a_configuration_the_passive_shoulder_cannot_hold_is_refused():
    """The notes' question: could the acrobot hold theta = (pi/4, pi/2)? G_1 != 0 there: no."""
    dynamics = RigidBodyDynamics(RobotModel.shipped("acrobot"))
    with pytest.raises(EquilibriumRefused, match=r"passive joint joint_1 feels G = 6\.93"):
        linearize(dynamics, np.array([np.pi / 4, np.pi / 2]))
    # hanging straight down is an equilibrium too (u* = 0)
    np.testing.assert_allclose(linearize(dynamics, np.array([-np.pi / 2, 0.0])).u_star, [0.0], atol=1e-12)


def test_an_equilibrium_beyond_the_effort_limit_and_a_malformed_one_are_refused():
    """The two-link arm held level needs G_1 = 3 g = 29.4 N m; with 10 N m motors it cannot."""
    urdf = RobotModel.shipped("two_link_planar").urdf.replace('effort="100.0"', 'effort="10.0"')
    weak = RigidBodyDynamics(RobotModel(urdf))
    with pytest.raises(EquilibriumRefused, match=r"needs the torques \[29\.43.*beyond the effort limits"):
        linearize(weak, np.zeros(2))
    with pytest.raises(EquilibriumRefused, match="2 finite joint positions"):
        linearize(weak, np.array([np.nan, 0.0]))
    with pytest.raises(EquilibriumRefused, match="2 finite joint positions"):
        linearize(weak, np.zeros(3))
