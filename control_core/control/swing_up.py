"""Swing-up of an underactuated arm with one motor (the acrobot), then LQR balance.

Spong, "The swing up control problem for the acrobot" (IEEE Control Systems 1995; ICRA 1994),
as in Drake's `AcrobotSpongController`: the actuated joint a is made to follow
qdd_a = y by collocated partial feedback linearization, and the energy is pumped towards that
of the upright equilibrium:

    y   = -k_p e_a - k_d qd_a                       (e_a = q_a - q*_a, wrapped into [-pi, pi))
    u_p = (y + (H^-1)_a. b) / (H^-1)_aa,   b = C(q, qd) qd + G(q) + D qd + friction (the bias)
    u_e = -k_e (E - E*) qd_a,              E = qd^T H qd / 2 + U(q),  E* = U(q*)
    u   = u_p + u_e, within +-torque_limit

From H qdd + b = S u, the actuated row of qdd = H^-1 (S u - b) is (H^-1)_aa u - (H^-1)_a. b, so
u_p gives qdd_a = y exactly. When the LQR's cost to go (x - x*)^T S (x - x*) falls below
`threshold` the balance law takes over (and gives back above it: the switch keeps no state).
At rest hanging straight down every term is zero (qd = 0, G = 0): that is a fixed point of the
law too, so a swing-up starts from a small perturbation, as Drake's example does.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from control_core.control.lqr import LqrRegulator

if TYPE_CHECKING:
    from control_core.model.dynamics import RigidBodyDynamics

BALANCE, SWING_UP = "balance", "swing-up"


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value) or value < 0.0:
        raise ValueError(f"{name} must be finite and >= 0, got {value}")
    return value


class SpongSwingUp:
    """Energy-pumping swing-up switching to `balance` near its equilibrium.

    Args:
        dynamics: the model (one actuated joint).
        balance: the LQR at the upright equilibrium; its S and torque limit are used.
        k_e: energy gain [1/(J rad/s) N m, Drake: 5]. k_p: [1/s^2, 50]. k_d: [1/s, 5].
        threshold: cost to go below which `balance` acts [1, Drake: 1e3].

    Attributes:
        mode: BALANCE or SWING_UP, the law of the last `torque` call.
        target_energy: E* [J].
    """

    def __init__(
        self,
        dynamics: RigidBodyDynamics,
        balance: LqrRegulator,
        k_e: float = 5.0,
        k_p: float = 50.0,
        k_d: float = 5.0,
        threshold: float = 1e3,
    ) -> None:
        actuated = np.flatnonzero(dynamics.robot.actuated)
        if actuated.size != 1:
            raise ValueError(
                f"the swing-up drives one actuated joint, robot '{dynamics.robot.name}' has {actuated.size}"
            )
        self.dynamics = dynamics
        self.balance = balance
        self.actuated = int(actuated[0])
        self.k_e, self.k_p, self.k_d = _positive("k_e", k_e), _positive("k_p", k_p), _positive("k_d", k_d)
        self.threshold = _positive("threshold", threshold)
        q_star = balance.linearization.x_star[: dynamics.n]
        self.target_energy = float(pin.computePotentialEnergy(dynamics.model, dynamics.data, q_star))
        self.mode = SWING_UP

    def swing_up_input(self, q: np.ndarray, qd: np.ndarray) -> float:
        """u = u_p + u_e [N m] (before the limit)."""
        a, dynamics = self.actuated, self.dynamics
        H = dynamics.mass_matrix(q)
        bias = dynamics.nonlinear_effects(q, qd) + dynamics.losses(qd)
        row = np.linalg.solve(H, np.eye(dynamics.n)[a])  # (H^-1)_a. (H is symmetric)
        error = self.balance.state_error(q, qd)[a]
        y = -self.k_p * error - self.k_d * qd[a]
        energy = 0.5 * float(qd @ H @ qd) + float(pin.computePotentialEnergy(dynamics.model, dynamics.data, q))
        return (y + row @ bias) / row[a] - self.k_e * (energy - self.target_energy) * qd[a]

    def torque(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """tau (n,) [N m]: the LQR's below the threshold, the swing-up's above; zero at passive joints."""
        if self.balance.cost_to_go(q, qd) < self.threshold:
            self.mode = BALANCE
            return self.balance.torque(q, qd)
        self.mode = SWING_UP
        limit = self.balance.torque_limit[0]
        tau = np.zeros(self.dynamics.n)
        tau[self.actuated] = min(max(self.swing_up_input(q, qd), -limit), limit)
        return tau

    def __repr__(self) -> str:
        return (
            f"SpongSwingUp(k_e={self.k_e}, k_p={self.k_p}, k_d={self.k_d}, threshold={self.threshold}, "
            f"target_energy={self.target_energy:.6g} J, {self.balance!r})"
        )
