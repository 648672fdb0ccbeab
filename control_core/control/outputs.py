"""What the controller sends to the robot, from the kinematic law's u = qdot_d.

- velocity: u itself;
- position: the notes' "important comment" (000): q_d(t) = q_0 + integral of u, so the same
  kinematic controller drives a robot that only has a position interface;
- effort: the kinematic law gives the reference q_ref (the same integral), qd_ref = u and
  qdd_ref (the difference of successive u over dt); computed torque tracks it:
  tau = H(q) (qdd_ref + Kd (qd_ref - qd) + Kp (q_ref - q)) + C(q, qd) qd + G(q).
Every output starts from the first measured state.

`stop(q, qd)` is the command that stops the robot for one cycle (the controller sends it
when a cycle fails on a bug): zero velocity; the measured q held on position; on effort the
torque that brakes and holds against gravity, tau = H(q) (-Kd qd) + C(q, qd) qd + G(q),
which a user of a torque-controlled arm expects (zero torque would let it fall). The
position and effort outputs then integrate on from the measured q, so nothing jumps.

`limit_velocity` scales the whole u down when a joint would exceed its limit, so the
direction of the task-space motion is kept.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from control_core.control.joint_control import ComputedTorqueControl
from control_core.metrics import largest_magnitude


def limit_velocity(u: np.ndarray, limits: np.ndarray) -> tuple[np.ndarray, float]:
    """(s u, s) with the largest s <= 1 that keeps every |s u_i| <= limit_i."""
    largest = largest_magnitude(u / limits)  # |u_i| / limit_i for limits > 0; a zero limit gives inf (nan at u_i = 0)
    if largest <= 1.0:
        return u, 1.0
    scale = 1.0 / largest
    return u * scale, scale


class Output(ABC):
    """Turns u at the measured state into the command of one robot interface."""

    interface: str

    def __init__(self, dt: float) -> None:
        if not np.isfinite(dt) or dt <= 0.0:
            raise ValueError(f"the command period must be finite and > 0, got {dt}")
        self.dt = float(dt)

    @abstractmethod
    def command(self, u: np.ndarray, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """The command for this cycle."""

    @abstractmethod
    def stop(self, q: np.ndarray, qd: np.ndarray | None) -> np.ndarray:
        """The command that stops the robot at the measured state (see the module's note)."""


class VelocityOutput(Output):
    interface = "velocity"

    def command(self, u: np.ndarray, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return u

    def stop(self, q: np.ndarray, qd: np.ndarray | None) -> np.ndarray:
        return np.zeros_like(q)


class PositionOutput(Output):
    """q_d <- q_d + u dt from q_d = q_0, the first measured q; publishes q_d(t + dt)."""

    interface = "position"

    def __init__(self, dt: float) -> None:
        super().__init__(dt)
        self.target: np.ndarray | None = None

    def command(self, u: np.ndarray, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        start = q if self.target is None else self.target
        self.target = start + u * self.dt
        return self.target

    def stop(self, q: np.ndarray, qd: np.ndarray | None) -> np.ndarray:
        self.target = np.array(q, dtype=float)
        return self.target


class EffortOutput(Output):
    """Computed torque along q_ref = q_0 + integral of u, qd_ref = u, qdd_ref = (u_k - u_{k-1}) / dt."""

    interface = "effort"

    def __init__(self, dt: float, control: ComputedTorqueControl) -> None:
        super().__init__(dt)
        self.control = control
        self.reference: np.ndarray | None = None
        self.previous_u: np.ndarray | None = None

    def command(self, u: np.ndarray, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        if self.reference is None:
            self.reference, self.previous_u = q.copy(), u
        acceleration = (u - self.previous_u) / self.dt
        tau = self.control.torque(q, qd, self.reference, u, acceleration)
        self.reference = self.reference + u * self.dt
        self.previous_u = u
        return tau

    def stop(self, q: np.ndarray, qd: np.ndarray | None) -> np.ndarray:
        rest = np.zeros_like(q)
        velocity = rest if qd is None else qd
        self.reference, self.previous_u = np.array(q, dtype=float), rest
        return self.control.torque(q, velocity, self.reference, rest, rest)

    def with_control(self, control: ComputedTorqueControl) -> EffortOutput:
        """A copy with other gains that goes on from this one's reference (nothing here changes)."""
        output = EffortOutput(self.dt, control)
        output.reference, output.previous_u = self.reference, self.previous_u
        return output
