"""Time-optimal parametrization of a joint path under velocity, acceleration and torque limits
(notes 001, "Robot dynamics and path parametrization", "Time-optimal path tracking"), with
toppra (Pham & Pham 2018, reachability analysis).

The path is q = f(s), s in [0, 1], a cubic spline through the waypoints at s proportional to
the distance along them (the sum of the joints' |dq|). Along it, with s' = ds/dt, s'' = d2s/dt2,

    qd  = f'(s) s'        qdd = f'(s) s'' + f''(s) s'^2
    tau = Gamma_1(s) s'' + Gamma_2(s, s'),   Gamma_1 = H f',   Gamma_2 = (H f'' + C(f, f') f') s'^2 + G

(tau from pinocchio's RNEA of the robot, rotor inertia included; the joints' damping and
friction are left out, as the convex formulation of Verscheure et al. 2009 requires). In
b = s'^2 and a = s'' every limit is linear, |f'_i| sqrt(b) <= qd_max,i,
|f'_i a + f''_i b| <= qdd_max,i and |Gamma_1 a + Gamma_2| <= tau_max, on a grid of s with
b_(k+1) = b_k + 2 a_k (s_(k+1) - s_k), and the duration is

    T = sum_k 2 (s_(k+1) - s_k) / (sqrt(b_k) + sqrt(b_(k+1))),

which toppra minimizes (s' = 0 at both ends). The time law is s'' = a_k constant on each grid
interval (toppra's ParametrizeConstAccel), so q(t) = f(s(t)) is exact between grid points.
The acceleration and torque limits hold at both ends of every interval, (s_k, a_k, b_k) and
(s_(k+1), a_k, b_(k+1)) (toppra's Interpolation scheme); inside an interval they can be
exceeded by O(ds^2), so every limit is applied shrunk by DISCRETIZATION_MARGIN (0.1 %): the
continuous trajectory then stays within the true limits (checked by RNEA at 1 ms steps).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import toppra
import toppra.algorithm
import toppra.constraint

from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel

#: Grid intervals on s in [0, 1].
DEFAULT_GRID_INTERVALS = 200
#: The fraction by which the limits are shrunk for the grid (see the module's docstring).
DISCRETIZATION_MARGIN = 1e-3


class ParametrizationError(ValueError):
    """A path or limits that cannot be parametrized, with the reason."""


@dataclass(frozen=True, eq=False)
class TimeOptimalTrajectory:
    """q(t) along the path, fastest within the limits.

    Attributes:
        duration: T [s].
        path: the geometric path f(s) (toppra's spline: eval, evald, evaldd of s).
        grid: s_k (N + 1,). squared_speed: b_k = s'^2 at s_k [1/s^2].
        path_acceleration: a_k = s'' on [s_k, s_(k+1)] (N,) [1/s^2].
        times: t_k [s] at which s = s_k.
    """

    duration: float
    path: toppra.SplineInterpolator
    grid: np.ndarray
    squared_speed: np.ndarray
    path_acceleration: np.ndarray
    times: np.ndarray
    _trajectory: toppra.interpolator.AbstractGeometricPath
    _instance: toppra.algorithm.TOPPRA

    def limit_curve(self) -> np.ndarray:
        """The largest s' [1/s] each s_k allows on its own, sqrt(b_max,k): the maximum velocity
        curve of the phase plane (one small LP per grid point)."""
        return np.sqrt(np.maximum(self._instance.compute_feasible_sets()[:, 1], 0.0))

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, qd, qdd (len(t), n) at times t [s] in [0, duration]."""
        t = np.clip(np.asarray(t, float), 0.0, self.duration)
        return self._trajectory(t), self._trajectory(t, 1), self._trajectory(t, 2)


class TimeOptimalParametrization:
    """Fastest timing of joint paths of one robot under its limits.

    Args:
        robot: the model (its RNEA for the torques).
        velocity_limit: qd_max (n,) [rad/s]; default the URDF's.
        acceleration_limit: qdd_max (n,) [rad/s^2]; default none (the URDF has no such limit).
        torque_limit: tau_max (n,) [N m]; default the URDF's effort limits.
        with_torque: whether the torque limits apply at all.
        grid_intervals: N, the number of intervals of the grid on s.
    """

    def __init__(
        self,
        robot: RobotModel,
        velocity_limit: np.ndarray | None = None,
        acceleration_limit: np.ndarray | None = None,
        torque_limit: np.ndarray | None = None,
        with_torque: bool = True,
        grid_intervals: int = DEFAULT_GRID_INTERVALS,
    ) -> None:
        self.robot, self.grid_intervals = robot, int(grid_intervals)
        self.velocity_limit = _limit(
            robot.velocity_limit if velocity_limit is None else velocity_limit, robot, "velocity"
        )
        self.acceleration_limit = (
            None if acceleration_limit is None else _limit(acceleration_limit, robot, "acceleration")
        )
        self.torque_limit = (
            None
            if not with_torque
            else _limit(robot.effort_limit if torque_limit is None else torque_limit, robot, "torque")
        )
        if self.grid_intervals < 2:
            raise ParametrizationError(f"the grid needs at least 2 intervals, got {grid_intervals}")
        self.dynamics = RigidBodyDynamics(robot)

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """tau = H(q) qdd + C(q, qd) qd + G(q) [N m] (RNEA), without the joints' losses."""
        return pin.rnea(self.dynamics.model, self.dynamics.data, q, qd, qdd)

    def constraints(self) -> list[toppra.constraint.Constraint]:
        """The toppra constraints of the limits, shrunk by DISCRETIZATION_MARGIN (interpolation scheme)."""
        interpolation = toppra.constraint.DiscretizationType.Interpolation
        shrink = 1.0 - DISCRETIZATION_MARGIN
        velocity = shrink * self.velocity_limit
        limits = [toppra.constraint.JointVelocityConstraint(np.column_stack([-velocity, velocity]))]
        if self.acceleration_limit is not None:
            acceleration = shrink * self.acceleration_limit
            limits.append(
                toppra.constraint.JointAccelerationConstraint(
                    np.column_stack([-acceleration, acceleration]), discretization_scheme=interpolation
                )
            )
        if self.torque_limit is not None:
            torque = shrink * self.torque_limit
            limits.append(
                toppra.constraint.JointTorqueConstraint(
                    self.inverse_dynamics,
                    np.column_stack([-torque, torque]),
                    np.zeros(self.robot.nq),
                    discretization_scheme=interpolation,
                )
            )
        return limits

    def path_through(self, waypoints: np.ndarray) -> toppra.SplineInterpolator:
        """f(s): a cubic spline through the waypoints (k, n), s in [0, 1] proportional to the distance."""
        waypoints = np.asarray(waypoints, float)
        if waypoints.ndim != 2 or waypoints.shape[1] != self.robot.nq or waypoints.shape[0] < 2:
            raise ParametrizationError(
                f"waypoints must be (k >= 2, {self.robot.nq}) joint positions, got shape {waypoints.shape}"
            )
        if not np.all(np.isfinite(waypoints)):
            raise ParametrizationError("waypoints must be finite")
        steps = np.abs(np.diff(waypoints, axis=0)).sum(axis=1)
        if np.any(steps == 0.0):
            raise ParametrizationError("consecutive waypoints must differ")
        distance = np.concatenate([[0.0], np.cumsum(steps)])
        return toppra.SplineInterpolator(distance / distance[-1], waypoints)

    def parametrize(self, waypoints: np.ndarray) -> TimeOptimalTrajectory:
        """The time-optimal trajectory along the spline through the waypoints, at rest at both ends."""
        path = self.path_through(waypoints)
        grid = np.linspace(0.0, 1.0, self.grid_intervals + 1)
        instance = toppra.algorithm.TOPPRA(
            self.constraints(), path, gridpoints=grid, parametrizer="ParametrizeConstAccel"
        )
        accelerations, speeds, _ = instance.compute_parameterization(0.0, 0.0)
        if speeds is None or np.any(np.isnan(speeds)):
            raise ParametrizationError("no parametrization satisfies the limits from rest to rest along this path")
        trajectory = instance.compute_trajectory(0.0, 0.0)
        squared_speed = np.maximum(np.asarray(speeds, float), 0.0) ** 2
        root = np.sqrt(squared_speed)
        times = np.concatenate([[0.0], np.cumsum(2.0 * np.diff(grid) / (root[:-1] + root[1:]))])
        return TimeOptimalTrajectory(
            float(trajectory.duration),
            path,
            grid,
            squared_speed,
            np.asarray(accelerations, float)[: self.grid_intervals],
            times,
            trajectory,
            instance,
        )


def _limit(values: np.ndarray, robot: RobotModel, what: str) -> np.ndarray:
    values = np.broadcast_to(np.asarray(values, float), (robot.nq,)).copy()
    if not np.all(np.isfinite(values)) or np.any(values <= 0.0):
        raise ParametrizationError(f"{what} limits must be finite and > 0 per joint, got {values.tolist()}")
    return values
