"""The linear quadratic regulator at an equilibrium (CMU notes 003, "Linear quadratic regulator").

For xdot = A x + B u and the cost J = integral of x^T Q x + u^T R u dt (Q symmetric positive
semidefinite, R symmetric positive definite), the optimal feedback is u = -K x with

    K = R^-1 B^T S,   A^T S + S A - S B R^-1 B^T S + Q = 0

(the continuous algebraic Riccati equation; x^T S x is the optimal cost to go). The notes write
u = K x with K = -R^-1 B^T P: the same law, the sign moved. The solver is python-control's
`lqr` (scipy's Schur-method Riccati solver underneath). A stabilizing S exists when (A, B) is
stabilizable and (Q^1/2, A) detectable; both are checked, and a refusal says which fails.

`LqrRegulator` runs it on the nonlinear robot: u = u* - K (x - x*) about the equilibrium
x* = (q*, 0) of `linearize`, with the revolute joints' errors wrapped into [-pi, pi).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import control
import numpy as np

from control_core.control.linearization import Linearization, linearize

if TYPE_CHECKING:
    from control_core.model.dynamics import RigidBodyDynamics

#: Relative tolerance of the symmetry and semidefiniteness checks (round-off of a user's matrix).
MATRIX_TOLERANCE = 1e-12


class LqrRefused(ValueError):
    """Weights or a system the regulator cannot be built from; the message says why."""


def weight_matrix(name: str, value: object, size: int, definite: bool) -> np.ndarray:
    """Q or R as a (size, size) matrix: from a scalar (times I), `size` diagonal values, a full matrix, or its
    size * size entries row by row (a ROS parameter list). Symmetric, and positive definite
    (`definite`) or semidefinite; else `LqrRefused` naming the fault."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise LqrRefused(f"{name} must be numbers, got {value!r}") from error
    if array.ndim == 0 or array.shape == (size,):  # a scalar: that times the identity
        array = np.diag(np.broadcast_to(array, (size,)))
    elif array.shape == (size * size,):
        array = array.reshape(size, size)
    if array.shape != (size, size):
        raise LqrRefused(
            f"{name} must be {size} diagonal values or a {size} x {size} matrix ({size * size} values), "
            f"got shape {array.shape}"
        )
    if not np.all(np.isfinite(array)):
        raise LqrRefused(f"{name} must be finite, got {array.tolist()}")
    scale = max(1.0, np.abs(array).max())
    if np.abs(array - array.T).max() > MATRIX_TOLERANCE * scale:
        raise LqrRefused(f"{name} must be symmetric, got {array.tolist()}")
    smallest = np.linalg.eigvalsh(array).min()
    if definite and smallest <= 0.0:
        raise LqrRefused(f"{name} must be positive definite; its smallest eigenvalue is {smallest:.6g}")
    if smallest < -MATRIX_TOLERANCE * scale:
        raise LqrRefused(f"{name} must be positive semidefinite; its smallest eigenvalue is {smallest:.6g}")
    return array


def uncontrollable_modes(A: np.ndarray, B: np.ndarray) -> list[complex]:
    """The eigenvalues lambda of A with Re lambda >= 0 that B cannot move (PBH test:
    rank [A - lambda I, B] < n). Empty when (A, B) is stabilizable."""
    n = A.shape[0]
    modes = []
    for eigenvalue in np.linalg.eigvals(A):
        if eigenvalue.real >= 0.0:
            pencil = np.hstack([A - eigenvalue * np.eye(n), B])
            if np.linalg.matrix_rank(pencil, tol=1e-9 * max(1.0, np.abs(pencil).max())) < n:
                modes.append(complex(eigenvalue))
    return modes


@dataclass(frozen=True)
class LqrGains:
    """u = -K x: K (m, 2n); S (2n, 2n) the Riccati solution (x^T S x the cost to go);
    poles: the eigenvalues of A - B K."""

    K: np.ndarray
    S: np.ndarray
    poles: np.ndarray


def lqr(A: np.ndarray, B: np.ndarray, Q: object, R: object) -> LqrGains:
    """The infinite-horizon LQR of (A, B) for the weights Q (semidefinite) and R (definite).

    Raises `LqrRefused` for bad weights, an unstabilizable (A, B) or an undetectable (Q, A).
    """
    n, m = B.shape
    Q = weight_matrix("Q", Q, n, definite=False)
    R = weight_matrix("R", R, m, definite=True)
    stuck = uncontrollable_modes(A, B)
    if stuck:
        raise LqrRefused(f"(A, B) is not stabilizable: B cannot move the modes {stuck} (Re >= 0)")
    # Detectability of (Q^1/2, A) is stabilizability of (A^T, Q^1/2): the same test on the dual.
    unseen = uncontrollable_modes(A.T, _psd_root(Q))
    if unseen:
        raise LqrRefused(f"Q does not see the modes {unseen} (Re >= 0) of A: (Q, A) is not detectable")
    try:
        K, S, poles = control.lqr(A, B, Q, R)
    except Exception as error:  # python-control raises its own and numpy's errors for a failed solve
        raise LqrRefused(f"the Riccati equation has no stabilizing solution: {error}") from error
    return LqrGains(np.asarray(K, dtype=float), np.asarray(S, dtype=float), np.asarray(poles))


def _psd_root(Q: np.ndarray) -> np.ndarray:
    """A matrix C with C C^T = Q for a semidefinite Q (from its eigendecomposition)."""
    values, vectors = np.linalg.eigh(Q)
    return vectors * np.sqrt(np.clip(values, 0.0, None))


class LqrRegulator:
    """Joint torques that hold the robot at an equilibrium: tau = S_a (u* - K (x - x*)), |u| clipped.

    Args:
        dynamics: the model; linearized once at q* (see `linearize`, which may refuse q*).
        equilibrium: q* (n,) [rad or m], at rest.
        Q: state weight, (2n,) diagonal or (2n, 2n). R: input weight, (m,) or (m, m), m actuated joints.
        torque_limit: |u_i| <= limit [N m] per actuated joint, scalar or (m,); default the
            effort limits.

    Attributes:
        linearization, gains (K, S, poles), torque_limit (m,).
    """

    def __init__(
        self,
        dynamics: RigidBodyDynamics,
        equilibrium: np.ndarray,
        Q: object,
        R: object,
        torque_limit: float | np.ndarray | None = None,
    ) -> None:
        robot = dynamics.robot
        self.robot = robot
        self.linearization: Linearization = linearize(dynamics, equilibrium)
        self.gains = lqr(self.linearization.A, self.linearization.B, Q, R)
        actuated_limits = robot.effort_limit[robot.actuated]
        limit = (
            actuated_limits
            if torque_limit is None
            else np.broadcast_to(np.asarray(torque_limit, float), (robot.actuated.sum(),))
        )
        if not np.all(np.isfinite(limit)) or np.any(limit <= 0.0):
            raise LqrRefused(f"torque_limit must be finite and > 0, got {np.asarray(limit).tolist()}")
        self.torque_limit = np.array(limit)
        self._revolute = np.array([joint.shortname().startswith("JointModelR") for joint in robot.model.joints[1:]])

    def state_error(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """x - x* (2n,), the revolute joints' angle errors wrapped into [-pi, pi) [rad]."""
        n = self.robot.nq
        position_error = np.asarray(q, dtype=float) - self.linearization.x_star[:n]
        position_error = np.where(self._revolute, (position_error + np.pi) % (2.0 * np.pi) - np.pi, position_error)
        return np.concatenate([position_error, qd])

    def cost_to_go(self, q: np.ndarray, qd: np.ndarray) -> float:
        """(x - x*)^T S (x - x*), the linear model's optimal cost from here."""
        error = self.state_error(q, qd)
        return float(error @ self.gains.S @ error)

    def input(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """u = u* - K (x - x*) (m,) [N m], each within +-torque_limit."""
        u = self.linearization.u_star - self.gains.K @ self.state_error(q, qd)
        return np.minimum(np.maximum(u, -self.torque_limit), self.torque_limit)

    def torque(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """tau = S_a u (n,) [N m]: zero at the passive joints."""
        return self.linearization.actuation @ self.input(q, qd)

    def __repr__(self) -> str:
        return (
            f"LqrRegulator(robot={self.robot.name!r}, "
            f"equilibrium={self.linearization.x_star[: self.robot.nq].tolist()}, K={self.gains.K.round(4).tolist()})"
        )
