"""Joint-space torque control laws of the CMU notes (003, "PD Control", "Trajectory following").

theta is the joint position q [rad], theta* the target, tau the joint torques [N m]. The notes
write tau = k_P (theta - theta*) + k_D (thetadot - thetadot*) with negative gains (k_P = -50,
k_D = -20); here the gains are positive, Kp = -k_P [N m/rad] and Kd = -k_D [N m s/rad], and the
errors are target minus measured. A gain is a scalar or one value per joint (a diagonal gain).

- `PControl`: tau = Kp (theta* - theta). Overshoots and oscillates: nothing removes energy.
- `PDControl`: tau = Kp (theta* - theta) - Kd thetadot (+ G(theta*)). Without the gravity
  feedforward it settles where Kp (theta* - theta) = G(theta), short of the target; with it
  (the notes' "feedforward PD control", tau* = G(theta*) for a target at rest) it reaches theta*.
- `PIDControl`: tau = Kp (theta* - theta) + Ki integral of (theta* - theta) dt - Kd thetadot, the
  notes' PID: the integrator takes the place of G(theta*) and removes PD's steady-state error
  with no gravity model. Anti-windup by clamping (conditional integration): while a joint's
  torque is saturated and its error would drive it further into saturation, its integral holds.
- `ComputedTorqueControl`: tau = H(q) (qdd_ref + Kd (qd_ref - qd) + Kp (q_ref - q)) + C qd + G,
  the notes' feedforward tau*(t) with the feedback passed through H: the exact linearization,
  after which every joint's error e = q_ref - q obeys e'' + Kd e' + Kp e = 0.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # any object with n, inverse_dynamics and losses will do
    from control_core.model.dynamics import RigidBodyDynamics


def _gain(name: str, value: float | np.ndarray, size: int, allow_zero: bool) -> float | np.ndarray:
    """A scalar or (size,) gain, finite and > 0 (>= 0 with allow_zero), else ValueError naming it."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be a number or one number per joint, got {value!r}") from error
    if array.ndim > 1 or (array.ndim == 1 and array.size != size):
        raise ValueError(f"{name} must be a scalar or {size} values (one per joint), got shape {array.shape}")
    bound_ok = array >= 0.0 if allow_zero else array > 0.0
    if not np.all(np.isfinite(array)) or not np.all(bound_ok):
        relation = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be finite and {relation}, got {array.tolist()}")
    return float(array) if array.ndim == 0 else array.copy()


def _joint_vector(name: str, value: np.ndarray, size: int | None = None) -> np.ndarray:
    """A finite (n,) float vector, else ValueError naming it."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be a list of numbers, got {value!r}") from error
    if array.ndim != 1 or array.size == 0 or (size is not None and array.size != size):
        expected = "a non-empty vector" if size is None else f"{size} values"
        raise ValueError(f"{name} must be {expected}, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array.tolist()}")
    return array


class PControl:
    """Proportional control to a fixed target: tau = Kp (theta* - theta).

    Args:
        kp: Kp [N m/rad], > 0; scalar or (n,).
        target: theta* (n,) [rad].
    """

    def __init__(self, kp: float | np.ndarray, target: np.ndarray) -> None:
        self.target = _joint_vector("target", target)
        self.kp = _gain("kp", kp, self.target.size, allow_zero=False)

    def torque(self, q: np.ndarray, qd: np.ndarray | None = None, t: float = 0.0) -> np.ndarray:
        """tau (n,) [N m] at theta = q; qd and t are not used (the law has no D term, the target is fixed)."""
        return self.kp * (self.target - q)

    def __repr__(self) -> str:
        return f"PControl(kp={self.kp}, target={self.target.tolist()})"


class PDControl:
    """PD control to a target at rest, optionally with the gravity feedforward:

        tau = Kp (theta* - theta) - Kd thetadot [+ G(theta*)]

    Without G(theta*) the arm stops at the equilibrium Kp (theta* - theta) = G(theta); with it
    (the notes' "PD + gravity feedforward") theta* itself is the equilibrium.

    Args:
        kp: Kp [N m/rad], > 0. kd: Kd [N m s/rad], >= 0. Scalars or (n,).
        target: theta* (n,) [rad].
        gravity_feedforward: tau* = G(theta*) (n,) [N m], e.g. `RigidBodyDynamics.gravity(target)`;
            None for plain PD.
    """

    def __init__(
        self,
        kp: float | np.ndarray,
        kd: float | np.ndarray,
        target: np.ndarray,
        gravity_feedforward: np.ndarray | None = None,
    ) -> None:
        self.target = _joint_vector("target", target)
        n = self.target.size
        self.kp = _gain("kp", kp, n, allow_zero=False)
        self.kd = _gain("kd", kd, n, allow_zero=True)
        self.feedforward = (
            np.zeros(n) if gravity_feedforward is None else _joint_vector("gravity_feedforward", gravity_feedforward, n)
        )
        self.has_feedforward = gravity_feedforward is not None

    def torque(self, q: np.ndarray, qd: np.ndarray, t: float = 0.0) -> np.ndarray:
        """tau (n,) [N m] at theta = q, thetadot = qd; t is not used (the target is fixed)."""
        return self.feedforward + self.kp * (self.target - q) - self.kd * qd

    def __repr__(self) -> str:
        feedforward = f", gravity_feedforward={self.feedforward.tolist()}" if self.has_feedforward else ""
        return f"PDControl(kp={self.kp}, kd={self.kd}, target={self.target.tolist()}{feedforward})"


class PIDControl:
    """PID control to a target at rest, sampled every dt, with anti-windup by clamping:

        I_k = I_{k-1} + e_k dt,   e_k = theta* - theta_k
        tau_k = sat(Kp e_k + Ki I_k - Kd thetadot_k),   sat(v) = min(max(v, -tau_max), tau_max)

    When tau_k saturates at a joint and e_k has the sign of the saturated torque (integrating
    would push it further out), that joint's I_k stays at I_{k-1}: the integral never winds up
    beyond what the torque can use, and the joint leaves saturation as soon as its error turns.
    At rest at theta* the integral term is the holding torque, Ki I = G(theta*).

    Args:
        kp: Kp [N m/rad], > 0. ki: Ki [N m/(rad s)], >= 0. kd: Kd [N m s/rad], >= 0. Scalars or (n,).
        target: theta* (n,) [rad].
        dt: the control period [s] (one `torque` call per period), > 0.
        torque_limit: tau_max [N m], > 0, scalar or (n,); None: no saturation (the sim's effort
            limits then clamp, unseen by the integrator).

    Attributes:
        integral: I (n,) [rad s].
    """

    def __init__(
        self,
        kp: float | np.ndarray,
        ki: float | np.ndarray,
        kd: float | np.ndarray,
        target: np.ndarray,
        dt: float,
        torque_limit: float | np.ndarray | None = None,
    ) -> None:
        self.target = _joint_vector("target", target)
        n = self.target.size
        self.kp = _gain("kp", kp, n, allow_zero=False)
        self.ki = _gain("ki", ki, n, allow_zero=True)
        self.kd = _gain("kd", kd, n, allow_zero=True)
        if not np.isfinite(dt) or dt <= 0.0:
            raise ValueError(f"dt must be finite and > 0, got {dt}")
        self.dt = float(dt)
        self.torque_limit = None if torque_limit is None else _gain("torque_limit", torque_limit, n, allow_zero=False)
        self.integral = np.zeros(n)

    def reset(self) -> None:
        """Forget the integral (a new run)."""
        self.integral = np.zeros(self.target.size)

    def torque(self, q: np.ndarray, qd: np.ndarray, t: float = 0.0) -> np.ndarray:
        """tau_k (n,) [N m] at theta = q, thetadot = qd; advances the integral by one dt. t is not used."""
        error = self.target - q
        integral = self.integral + error * self.dt
        tau = self.kp * error + self.ki * integral - self.kd * qd
        if self.torque_limit is not None:
            saturated = np.minimum(np.maximum(tau, -self.torque_limit), self.torque_limit)
            winding = (saturated != tau) & (np.sign(error) == np.sign(tau))
            if winding.any():
                integral = np.where(winding, self.integral, integral)
                tau = np.minimum(
                    np.maximum(self.kp * error + self.ki * integral - self.kd * qd, -self.torque_limit),
                    self.torque_limit,
                )
            else:
                tau = saturated
        self.integral = integral
        return tau

    def __repr__(self) -> str:
        return (
            f"PIDControl(kp={self.kp}, ki={self.ki}, kd={self.kd}, target={self.target.tolist()}, dt={self.dt}, "
            f"torque_limit={self.torque_limit})"
        )


class ComputedTorqueControl:
    """Computed torque (inverse dynamics) control along a reference q_ref(t):

        tau = H(q) (qdd_ref + Kd (qd_ref - qd) + Kp (q_ref - q)) + C(q, qd) qd + G(q)

    With the model exact, H qdd + C qd + G = tau gives e'' + Kd e' + Kp e = 0 for e = q_ref - q,
    a linear, decoupled error per joint: natural frequency sqrt(Kp) [rad/s], damping ratio
    Kd / (2 sqrt(Kp)). Evaluated as one recursive Newton-Euler pass (`inverse_dynamics` of the
    commanded acceleration), which equals the formula without forming H.

    Args:
        dynamics: the model H, C, G of the robot controlled.
        kp: Kp [1/s^2], > 0. kd: Kd [1/s], >= 0. Scalars or (n,). (They multiply errors before
            H, so they are accelerations per error, not torques.)
        compensate_losses: also add the model's joint losses D qd + F_c tanh(qd / v_eps), which
            the notes' H, C, G leave out; False keeps the notes' law.
    """

    def __init__(
        self,
        dynamics: RigidBodyDynamics,
        kp: float | np.ndarray,
        kd: float | np.ndarray,
        compensate_losses: bool = False,
    ) -> None:
        self.dynamics = dynamics
        self.kp = _gain("kp", kp, dynamics.n, allow_zero=False)
        self.kd = _gain("kd", kd, dynamics.n, allow_zero=True)
        self.compensate_losses = compensate_losses

    def torque(
        self, q: np.ndarray, qd: np.ndarray, q_ref: np.ndarray, qd_ref: np.ndarray, qdd_ref: np.ndarray
    ) -> np.ndarray:
        """tau (n,) [N m] at the state (q, qd) for the reference (q_ref, qd_ref, qdd_ref) at the same time."""
        commanded = qdd_ref + self.kd * (qd_ref - qd) + self.kp * (q_ref - q)
        tau = self.dynamics.inverse_dynamics(q, qd, commanded)
        if self.compensate_losses:
            tau = tau + self.dynamics.losses(qd)
        return tau

    def __repr__(self) -> str:
        return (
            f"ComputedTorqueControl(robot={self.dynamics.robot.name!r}, kp={self.kp}, kd={self.kd}, "
            f"compensate_losses={self.compensate_losses})"
        )
