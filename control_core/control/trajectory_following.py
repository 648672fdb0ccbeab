"""The command that follows a joint reference (q_d, dq_d/dt, d2q_d/dt2) on each command interface,
as joint_trajectory_controller computes it, for every robot joint at once:

- position: u = q_d (the interface tracks it);
- velocity: u = dq_d/dt + K_p (q_d - q), feedforward velocity plus P on the position error
  (JTC's `gains.<joint>.p`, here [1/s]);
- effort: computed torque tau = H(q) (d2q_d/dt2 + K_d (dq_d/dt - dq/dt) + K_p (q_d - q)) + C qd + G
  (`joint_control.ComputedTorqueControl`; K_p [1/s^2], K_d [1/s]).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from control_core.control.joint_control import ComputedTorqueControl
from control_core.references.joint_reference import JointReference

if TYPE_CHECKING:
    from control_core.model.dynamics import RigidBodyDynamics

INTERFACES = ("position", "velocity", "effort")


class TrajectoryFollowing:
    """u(reference, q, dq/dt) on one interface.

    Args:
        interface: one of INTERFACES.
        kp, kd: per-joint gains (n,); kd is used by the effort interface only.
        dynamics: the model's dynamics, for the effort interface.
    """

    def __init__(
        self, interface: str, kp: np.ndarray, kd: np.ndarray, dynamics: RigidBodyDynamics | None = None
    ) -> None:
        if interface not in INTERFACES:
            raise ValueError(f"the command interface must be one of {', '.join(INTERFACES)}, got '{interface}'")
        if interface == "effort" and dynamics is None:
            raise ValueError("the effort interface needs the robot's dynamics")
        kp, kd = np.asarray(kp, dtype=float), np.asarray(kd, dtype=float)
        if not (np.all(np.isfinite(kp)) and np.all(kp >= 0.0) and np.all(np.isfinite(kd)) and np.all(kd >= 0.0)):
            raise ValueError(f"the gains must be finite and >= 0, got p = {kp.tolist()}, d = {kd.tolist()}")
        self.interface = interface
        self.kp = kp
        self.computed_torque = ComputedTorqueControl(dynamics, kp, kd) if interface == "effort" else None

    def command(self, reference: JointReference, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """u (n,): positions [rad], velocities [rad/s] or torques [N m]."""
        if self.interface == "position":
            return reference.positions
        if self.interface == "velocity":
            return reference.velocities + self.kp * (reference.positions - q)
        return self.computed_torque.torque(q, qd, reference.positions, reference.velocities, reference.accelerations)

    def __repr__(self) -> str:
        return f"TrajectoryFollowing({self.interface!r}, kp={self.kp.tolist()})"
