"""Path velocity control (notes 001, "Online path tracking": Dahl 1992): follow the path
q = f(s) despite torque limits that the nominal timing can no longer meet, by slowing the
path parameter instead of leaving the path.

The tracking controller is computed torque along the path, parametrized by the path traverse
sigma (the notes' sigma, standing for s) and its derivatives:

    q_r = f(sigma),  qd_r = f'(sigma) sigma',  qdd_r = f'(sigma) sigma'' + f''(sigma) sigma'^2
    tau = H(q) (qdd_r + K_d (qd_r - qd) + K_p (q_r - q)) + C(q, qd) qd + G(q)
        = beta_1 sigma'' + beta_2,     beta_1 = H(q) f'(sigma),
                                       beta_2 = RNEA(q, qd, f'' sigma'^2 + K_d (qd_r - qd) + K_p (q_r - q))

(affine in sigma'': RNEA is affine in the acceleration). The time-optimal result gives the
nominal phase-plane profile s'_n(s) = sqrt(b(s)) and s''_n(s). Following it alone fails: with
less torque than it was computed for, the robot can still speed up along it but not brake
where it brakes, and leaves the path at the end. So, as in Dahl and Nielsen's on-line time
scaling of the nominal trajectory, the target is the scaled profile lambda s'_n(s), which a
robot traverses with s'' = lambda^2 s''_n (a time scaling by 1 / lambda: every torque's
velocity and acceleration part scales by lambda^2, gravity stays), and

    sigma''_d = lambda^2 s''_n(sigma) + k_v (lambda s'_n(sigma) - sigma')

(where the profile brakes and sigma' is below it, the first term is scaled by
sigma' / (lambda s'_n): the braking the profile asks at the speed the robot has; at rest
short of the end it asks none, and the second term moves it on)

is limited online to what the torque limits allow now: every joint's
tau_min,i <= beta_1,i sigma'' + beta_2,i <= tau_max,i is an interval of sigma'', and sigma''
is sigma''_d clipped to their intersection (when it is empty, the sigma'' that violates the
limits least, relative to each limit; the drives then saturate). Each cycle the limits cut
sigma''_d, lambda falls to sigma' / s'_n(sigma) if that is lower (it never rises again): the
profile the robot can follow now, whose braking is lambda^2 of the nominal one. sigma' is kept
>= 0 (the robot never runs back along the path) and sigma stops at 1 with sigma' = 0. The
timing stretches where the limits bind; the reference stays on the path, so the error the
feedback sees stays small and the robot stays near f.

The nominal profile need not be time-optimal: `SplineTiming` makes one of any joint trajectory
q_d(t) (joint_trajectory_controller's splines) with f(s) = q_d(t_0 + s T), s'_n = 1 / T and
s''_n = 0, so that sigma T is the trajectory's scaled time and sigma' T its rate (1: on time),
the speed scaling of ros2_controllers' scaled joint trajectory controller, chosen here by the
torque limits.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from scipy.spatial import cKDTree

from control_core.model.dynamics import RigidBodyDynamics
from control_core.references.joint_reference import JointReference
from control_core.references.joint_splines import JointSpline
from control_core.time import seconds

#: k_v [1/s] of the pull onto the nominal profile.
DEFAULT_PROFILE_GAIN = 20.0


class NominalTiming(Protocol):
    """A path f(s), s in [0, 1] (`path(s, order)`: f, f' or f'' at s), and its nominal profile:
    b_k = s'_n^2 at the grid points s_k, s''_n = a_k on [s_k, s_(k+1)] (TimeOptimalTrajectory's fields)."""

    grid: np.ndarray
    squared_speed: np.ndarray
    path_acceleration: np.ndarray

    def path(self, s: float | np.ndarray, order: int = 0) -> np.ndarray: ...


class SplineTiming:
    """A joint trajectory q_d(t), t in [t_0, t_0 + T], as a path with its own timing as the profile:

        f(s) = q_d(t_0 + s T),   f'(s) = T dq_d/dt,   f''(s) = T^2 d2q_d/dt2,   s'_n = 1 / T,   s''_n = 0

    (so q_r = f(sigma) and qd_r = f' sigma' are q_d and its velocity at the scaled time t_0 + sigma T).

    Args:
        spline: the trajectory; start_ns: t_0 [ns] (default its first knot), before its last knot.
    """

    def __init__(self, spline: JointSpline, start_ns: int | None = None) -> None:
        self.spline = spline
        self.start_ns = spline.start_ns if start_ns is None else int(start_ns)
        if spline.end_ns <= self.start_ns:
            raise ValueError(f"the trajectory ends at {spline.end_ns} ns, not after its start {self.start_ns} ns")
        self.duration = seconds(spline.end_ns - self.start_ns)
        self.grid = np.array([0.0, 1.0])
        self.squared_speed = np.full(2, 1.0 / self.duration**2)
        self.path_acceleration = np.zeros(1)

    def time_ns(self, sigma: float) -> int:
        """t_0 + sigma T [ns], the trajectory's time at sigma."""
        return self.start_ns + round(sigma * self.duration * 1e9)

    def path(self, s: float | np.ndarray, order: int = 0) -> np.ndarray:
        """f (order 0), f' (1) or f'' (2) at s: (n,) for a scalar s, (len(s), n) for an array."""
        scale = self.duration**order

        def at(sigma: float) -> np.ndarray:
            sample = self.spline.sample(self.time_ns(sigma))
            return (sample.positions, sample.velocities, sample.accelerations)[order] * scale

        values = np.asarray(s, float)
        return at(float(values)) if values.ndim == 0 else np.array([at(float(v)) for v in values])


class PathVelocityControl:
    """One path, one robot: tau(q, qd) each cycle of dt, advancing sigma.

    Args:
        dynamics: H, C, G of the robot (the losses are compensated as well, as the plant has them).
        trajectory: the path f and its nominal profile: a time-optimal trajectory, or `SplineTiming`.
        kp: K_p [1/s^2]; kd: K_d [1/s]; scalars or (n,).
        torque_limit: tau_max (n,) [N m] the drives can give now (tau_min = -tau_max).
        dt: the control period [s].
        profile_gain: k_v [1/s].

    Attributes:
        sigma, sigma_rate: sigma and sigma' [1/s] after the last cycle.
        profile_scale: lambda, the fraction of the nominal profile followed now.
        limited_cycles: cycles in which the torque limits cut sigma''_d.
    """

    def __init__(
        self,
        dynamics: RigidBodyDynamics,
        trajectory: NominalTiming,
        kp: float | np.ndarray,
        kd: float | np.ndarray,
        torque_limit: np.ndarray,
        dt: float,
        profile_gain: float = DEFAULT_PROFILE_GAIN,
    ) -> None:
        limit = np.broadcast_to(np.asarray(torque_limit, float), (dynamics.n,))
        if not (np.all(np.isfinite(limit)) and np.all(limit > 0.0)):
            raise ValueError(f"torque limits must be finite and > 0, got {limit.tolist()}")
        if not (np.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be finite and > 0, got {dt}")
        self.dynamics, self.trajectory = dynamics, trajectory
        self.kp = np.broadcast_to(np.asarray(kp, float), (dynamics.n,))
        self.kd = np.broadcast_to(np.asarray(kd, float), (dynamics.n,))
        self.torque_limit, self.dt, self.profile_gain = limit.copy(), float(dt), float(profile_gain)
        self._fastest = float(np.sqrt(trajectory.squared_speed).max())
        # sigma' starts on the profile: 0 for a time-optimal one (b_0 = 0), 1 / T for SplineTiming.
        self.sigma, self.profile_scale, self.limited_cycles = 0.0, 1.0, 0
        self.sigma_rate = self.nominal(0.0)[0]

    def nominal(self, sigma: float) -> tuple[float, float]:
        """s'_n and s''_n at s = sigma: sqrt(b) linear in s between grid points, a_k on the interval."""
        grid = self.trajectory.grid
        speed = float(np.interp(sigma, grid, np.sqrt(self.trajectory.squared_speed)))
        k = min(int(np.searchsorted(grid, sigma, side="right")) - 1, len(grid) - 2)
        return speed, float(self.trajectory.path_acceleration[max(k, 0)])

    def reference(self) -> JointReference:
        """(q_r, qd_r, qdd_r) at the current sigma, sigma' (qdd_r without the sigma'' term)."""
        path, sigma, rate = self.trajectory.path, self.sigma, self.sigma_rate
        tangent = path(sigma, 1)
        return JointReference(path(sigma), tangent * rate, path(sigma, 2) * rate * rate)

    def torque(self, q: np.ndarray, qd: np.ndarray, dt: float | None = None) -> np.ndarray:
        """tau for this cycle; sigma and sigma' then advance by dt (semi-implicit Euler; default
        the period given at construction) [s]."""
        if dt is not None:
            if not (np.isfinite(dt) and dt > 0.0):
                raise ValueError(f"dt must be finite and > 0, got {dt}")
            self.dt = float(dt)
        dynamics = self.dynamics
        reference = self.reference()
        tangent = self.trajectory.path(self.sigma, 1)
        feedback = reference.accelerations + self.kd * (reference.velocities - qd) + self.kp * (reference.positions - q)
        beta_2 = dynamics.inverse_dynamics(q, qd, feedback) + dynamics.losses(qd)
        beta_1 = dynamics.mass_matrix(q) @ tangent
        acceleration = self._limited(self._desired_acceleration(), beta_1, beta_2)
        if self.sigma >= 1.0:
            acceleration = 0.0
        tau = beta_1 * acceleration + beta_2
        self.sigma_rate = max(0.0, self.sigma_rate + acceleration * self.dt)
        self.sigma += self.sigma_rate * self.dt
        if self.sigma >= 1.0:
            self.sigma, self.sigma_rate = 1.0, 0.0
        return tau

    def _desired_acceleration(self) -> float:
        speed, acceleration = self.nominal(self.sigma)
        scale = self.profile_scale
        feedforward = scale * scale * acceleration
        if acceleration < 0.0 and self.sigma_rate < scale * speed:
            # Below the profile, brake only as much as the profile does at this speed: along
            # v(s) = lambda s'_n(s), s'' = v'(s) sigma' = lambda^2 s''_n sigma' / (lambda s'_n).
            feedforward *= self.sigma_rate / (scale * speed)
        return feedforward + self.profile_gain * (scale * speed - self.sigma_rate)

    def _limited(self, desired: float, beta_1: np.ndarray, beta_2: np.ndarray) -> float:
        """desired clipped to {a: -tau_max <= beta_1 a + beta_2 <= tau_max} and a >= -sigma'/dt;
        lambda lowered when the clip binds."""
        low, high = -self.sigma_rate / self.dt, np.inf
        moving = np.abs(beta_1) > 1e-12  # the joints whose torque sigma'' changes here
        if moving.any():
            ends = np.sort(
                np.column_stack([-self.torque_limit - beta_2, self.torque_limit - beta_2])[moving]
                / beta_1[moving, None],
                axis=1,
            )
            low, high = max(low, float(ends[:, 0].max())), min(high, float(ends[:, 1].min()))
        if low > high:
            chosen = self._least_violation(beta_1, beta_2, low_rate=-self.sigma_rate / self.dt)
        else:
            chosen = min(max(desired, low), high)
        if chosen < desired:  # the limits slow the robot down: follow the profile it can follow
            self.limited_cycles += 1
            speed, _ = self.nominal(self.sigma)
            if speed > 1e-3 * self._fastest:
                self.profile_scale = min(self.profile_scale, self.sigma_rate / speed)
        return chosen

    def _least_violation(self, beta_1: np.ndarray, beta_2: np.ndarray, low_rate: float) -> float:
        """argmin over a >= low_rate of max_i (|beta_1,i a + beta_2,i| - tau_max,i) / tau_max,i: a
        convex piecewise-linear function of a, so its minimum is where two of its lines cross."""
        slopes = np.concatenate([beta_1, -beta_1]) / np.tile(self.torque_limit, 2)
        offsets = np.concatenate([beta_2, -beta_2]) / np.tile(self.torque_limit, 2) - 1.0
        crossing = np.subtract.outer(slopes, slopes)
        with np.errstate(divide="ignore", invalid="ignore"):
            candidates = np.subtract.outer(offsets, offsets).T / crossing
        candidates = np.append(candidates[np.isfinite(candidates)], low_rate)
        candidates = candidates[candidates >= low_rate]
        violation = (np.outer(candidates, slopes) + offsets).max(axis=1)
        return float(candidates[np.argmin(violation)])


def path_error(trajectory: NominalTiming, positions: np.ndarray, samples: int = 20001) -> np.ndarray:
    """min_s |q_k - f(s)| [rad] for each row q_k of positions: the distance from the geometric
    path (f sampled at `samples` values of s; a k-d tree finds the nearest)."""
    curve = trajectory.path(np.linspace(0.0, 1.0, samples))
    return cKDTree(curve).query(np.asarray(positions, float))[0]
