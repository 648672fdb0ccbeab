"""Time-varying LQR around a trajectory (CMU notes 003, "LQR around trajectories").

Along a nominal x0(t), u0(t) the deviations dx = x - x0, du = u - u0 obey, to first order,
dxdot = A(t) dx + B(t) du with A(t), B(t) the linearization at (x0(t), u0(t)). Minimizing
integral of dx^T Q dx + du^T R du over [0, T] plus dx(T)^T S_f dx(T) gives du = -K(t) dx with
K(t) = R^-1 B(t)^T S(t) and the Riccati differential equation, backward from S(T) = S_f:

    -Sdot = A^T S + S A - S B R^-1 B^T S + Q

It is integrated here on the control grid t_k = k dt (the nominal's own, u0 held over each
step as the sim holds a command), by the Riccati recursion of the Euler-discretized
deviations dx_{k+1} = (I + A_k dt) dx_k + B_k dt du_k with the stage cost (Q dx.dx + R du.du) dt:

    S_k = Q dt + F^T S_{k+1} F - F^T S_{k+1} G (R dt + G^T S_{k+1} G)^-1 G^T S_{k+1} F,   F = I + A_k dt, G = B_k dt

which is the differential equation's first-order step and stays symmetric positive definite.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from control_core.control.linearization import actuation_matrix, state_derivatives
from control_core.control.lqr import weight_matrix

if TYPE_CHECKING:
    from control_core.control.lqr import LqrRegulator
    from control_core.model.dynamics import RigidBodyDynamics


@dataclass(frozen=True)
class NominalTrajectory:
    """x0_k (N + 1, 2n) [rad, rad/s] and u0_k (N, m) [N m], u0_k held over [k dt, (k + 1) dt)."""

    dt: float
    states: np.ndarray
    inputs: np.ndarray

    @property
    def steps(self) -> int:
        return self.inputs.shape[0]


class TimeVaryingLqr:
    """du_k = -K_k dx_k along `nominal`, ending in the time-invariant LQR `final` (its S is S_f).

    Args:
        dynamics: the model linearized along the nominal.
        nominal: the trajectory tracked.
        Q, R: the weights (as `lqr` takes them).
        final: the regulator at the end point: its S closes the horizon, and after the last
            step `torque` hands over to it.

    Attributes:
        gains: K_k (N, m, 2n). cost_to_go: S_k (N + 1, 2n, 2n).
    """

    def __init__(
        self, dynamics: RigidBodyDynamics, nominal: NominalTrajectory, Q: object, R: object, final: LqrRegulator
    ) -> None:
        n2, m = nominal.states.shape[1], nominal.inputs.shape[1]
        Q, R = weight_matrix("Q", Q, n2, definite=False), weight_matrix("R", R, m, definite=True)
        self.dynamics, self.nominal, self.final = dynamics, nominal, final
        actuation = actuation_matrix(dynamics.robot.actuated)
        n, dt = dynamics.n, nominal.dt
        S = final.gains.S.copy()
        self.cost_to_go = np.empty((nominal.steps + 1, n2, n2))
        self.gains = np.empty((nominal.steps, m, n2))
        self.cost_to_go[-1] = S
        for k in range(nominal.steps - 1, -1, -1):
            x, u = nominal.states[k], nominal.inputs[k]
            A, B_tau = state_derivatives(dynamics, x[:n], x[n:], actuation @ u)
            F, G = np.eye(n2) + A * dt, B_tau @ actuation * dt
            SF, SG = S @ F, S @ G
            gain = np.linalg.solve(R * dt + G.T @ SG, SG.T @ F)  # (R dt + G^T S G)^-1 G^T S F
            S = Q * dt + F.T @ SF - SF.T @ G @ gain
            S = 0.5 * (S + S.T)
            self.gains[k], self.cost_to_go[k] = gain, S
        self._actuation = actuation

    def torque(self, k: int, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """tau (n,) [N m] at step k: S_a (u0_k - K_k (x - x0_k)), |u| within the final regulator's
        torque limit; the final regulator's from k = N on."""
        if k >= self.nominal.steps:
            return self.final.torque(q, qd)
        n = self.dynamics.n
        x0 = self.nominal.states[k]
        deviation = np.concatenate([q - x0[:n], qd - x0[n:]])
        deviation[:n] = (deviation[:n] + np.pi) % (2.0 * np.pi) - np.pi
        u = self.nominal.inputs[k] - self.gains[k] @ deviation
        limit = self.final.torque_limit
        return self._actuation @ np.minimum(np.maximum(u, -limit), limit)
