"""Linearization of the robot's dynamics at an equilibrium (CMU notes 003, "Back to the Acrobot").

The state is x = (q, qd) (2n,) [rad, rad/s] and the input u (m,) [N m] the torques of the m
actuated joints, tau = S u with S (n, m) the actuation matrix (the columns of the identity at
the actuated joints; a passive joint, URDF effort limit 0, gets none). The equations of motion
H(q) qdd + C(q, qd) qd + G(q) = S u - D qd - F_c tanh(qd / v_eps) give

    xdot = f(x, u) = (qd, ABA(q, qd, S u - losses(qd)))

An equilibrium at rest x* = (q*, 0) needs u* with S u* = G(q*): every passive joint's gravity
torque must vanish there (the notes' [0; tau_2] = G(theta*)). Near it
xdot ~ A (x - x*) + B (u - u*), with

    A = df/dx = [[0, I], [dqdd/dq, dqdd/dqd - H^-1 dlosses/dqd]],   B = df/du = [[0], [H^-1 S]]

from pinocchio's analytical derivatives of the forward dynamics (computeABADerivatives).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:
    from control_core.model.dynamics import RigidBodyDynamics

#: |G_i(q*)| [N m] at a passive joint below which q* counts as an equilibrium (round-off of cos(pi/2)).
EQUILIBRIUM_TOLERANCE = 1e-9


class EquilibriumRefused(ValueError):
    """A configuration that cannot be held at rest with the actuated joints; the message says why."""


def actuation_matrix(actuated: np.ndarray) -> np.ndarray:
    """S (n, m): tau = S u, the identity's columns at the actuated joints (mask `actuated`, (n,) bool)."""
    return np.eye(actuated.size)[:, np.asarray(actuated, dtype=bool)]


def equilibrium_input(dynamics: RigidBodyDynamics, q_star: np.ndarray) -> np.ndarray:
    """u* (m,) [N m] holding the robot at rest at q*: the actuated joints' G(q*).

    Raises `EquilibriumRefused` when a passive joint feels a gravity torque at q* (no input can
    cancel it) or an actuated joint would need more than its effort limit.
    """
    robot = dynamics.robot
    q_star = np.asarray(q_star, dtype=float)
    if q_star.shape != (robot.nq,) or not np.all(np.isfinite(q_star)):
        raise EquilibriumRefused(f"the equilibrium must be {robot.nq} finite joint positions, got {q_star.tolist()}")
    gravity = dynamics.gravity(q_star)
    passive = ~robot.actuated
    for i in np.flatnonzero(passive & (np.abs(gravity) > EQUILIBRIUM_TOLERANCE)):
        raise EquilibriumRefused(
            f"q* = {q_star.tolist()} is not an equilibrium: the passive joint {robot.joint_names[i]} feels "
            f"G = {gravity[i]:.6g} N m there, which no actuated joint can cancel"
        )
    u_star = gravity[robot.actuated]
    limit = robot.effort_limit[robot.actuated]
    if np.any(np.abs(u_star) > limit):
        raise EquilibriumRefused(
            f"q* = {q_star.tolist()} needs the torques {u_star.tolist()} N m to be held, beyond the effort limits "
            f"{limit.tolist()} N m"
        )
    return u_star


@dataclass(frozen=True)
class Linearization:
    """xdot ~ A (x - x*) + B (u - u*) at the equilibrium (x*, u*).

    Attributes:
        x_star: (2n,) [rad, rad/s], (q*, 0). u_star: (m,) [N m]. A: (2n, 2n). B: (2n, m).
        actuation: S (n, m).
    """

    x_star: np.ndarray
    u_star: np.ndarray
    A: np.ndarray
    B: np.ndarray
    actuation: np.ndarray


def state_derivatives(
    dynamics: RigidBodyDynamics, q: np.ndarray, qd: np.ndarray, tau: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(df/dx (2n, 2n), df/dtau (2n, n)) of xdot = (qd, qdd(q, qd, tau)) with the joint losses, at any state.

    qdd = ABA(q, qd, tau - losses(qd)), so dqdd/dqd = dABA/dv - H^-1 (D + F_c / v_eps sech^2(qd / v_eps)).
    """
    n = dynamics.n
    losses = dynamics.losses(qd)
    ddq_dq, ddq_dv, ddq_dtau = pin.computeABADerivatives(dynamics.model, dynamics.data, q, qd, tau - losses)
    minv = np.triu(ddq_dtau) + np.triu(ddq_dtau, 1).T  # pinocchio fills Minv's upper triangle
    sech = 1.0 / np.cosh(np.minimum(np.abs(qd / dynamics.friction_velocity), 300.0))  # 0 beyond, no overflow
    dlosses = dynamics.damping + dynamics.friction / dynamics.friction_velocity * sech**2
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = ddq_dq
    A[n:, n:] = ddq_dv - minv * dlosses  # H^-1 diag(dlosses): columns scaled
    return A, np.vstack([np.zeros((n, n)), minv])


def linearize(dynamics: RigidBodyDynamics, q_star: np.ndarray) -> Linearization:
    """A, B at the equilibrium at rest q* (its u* from `equilibrium_input`, which may refuse it)."""
    u_star = equilibrium_input(dynamics, q_star)
    actuation = actuation_matrix(dynamics.robot.actuated)
    q_star = np.array(q_star, dtype=float)
    qd_star = np.zeros(dynamics.n)
    A, B_tau = state_derivatives(dynamics, q_star, qd_star, actuation @ u_star)
    return Linearization(np.concatenate([q_star, qd_star]), u_star, A, B_tau @ actuation, actuation)
