"""Inverse kinematics as optimization (notes 003, "Inverse kinematics as optimization"):

    minimize_q  f(q) = ||p(q) - x*||^2        subject to  lower <= q <= upper

with p(q) [m] the position of a frame in the world and x* the target position [m]: a
nonlinear least-squares problem in the residual r(q) = p(q) - x*, whose Jacobian is the
frame's linear Jacobian J_v(q) (pinocchio). scipy's bounded least squares (`least_squares`,
method 'dogbox': about 9 evaluations for a KR5 target) solves it from a start q0 and, when the
residual stays above the tolerance (a local minimum: the problem is non-convex), from random
restarts within the limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize

from control_core.model.robot_model import Kinematics, RobotModel

#: The position error ||p(q) - x*|| [m] a solution must reach.
TOLERANCE = 1e-6


@dataclass(frozen=True)
class PositionIkResult:
    """q [rad or m] found, its error ||p(q) - x*|| [m], whether it is below the tolerance, restarts used."""

    q: np.ndarray
    error: float
    success: bool
    restarts: int


class PositionIk:
    """The frame `frame` of `robot` to a target position, by optimization."""

    def __init__(self, robot: RobotModel, frame: str, restarts: int = 10, seed: int = 0) -> None:
        self.robot, self.frame_id, self.restarts = robot, robot.frame_id(frame), restarts
        self._kinematics = Kinematics(robot)
        self._rng = np.random.default_rng(seed)
        self._bounds = (robot.lower, robot.upper)

    def _residual(self, q: np.ndarray, target: np.ndarray) -> np.ndarray:
        self._kinematics.update(q)
        return self._kinematics.placement(self.frame_id).translation - target

    def _jacobian(self, q: np.ndarray, target: np.ndarray) -> np.ndarray:
        self._kinematics.update(q)
        return self._kinematics.jacobian(self.frame_id)[:3]

    def solve(self, target: np.ndarray, q0: np.ndarray | None = None) -> PositionIkResult:
        """The best q found from q0 (default: the robot's start) and up to `restarts` random starts."""
        target = np.asarray(target, float)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise ValueError(f"the target must be 3 finite coordinates [m], got {target.tolist()}")
        start = self.robot.initial_positions if q0 is None else np.asarray(q0, float)
        best = None
        for attempt in range(self.restarts + 1):
            solution = optimize.least_squares(
                self._residual,
                np.clip(start, self.robot.lower, self.robot.upper),
                jac=self._jacobian,
                bounds=self._bounds,
                method="dogbox",
                args=(target,),
                xtol=1e-12,
                ftol=1e-15,
                gtol=1e-15,
                max_nfev=200,
            )
            error = float(np.linalg.norm(self._residual(solution.x, target)))
            if best is None or error < best.error:
                best = PositionIkResult(np.array(solution.x), error, error <= TOLERANCE, attempt)
            if best.success:
                break
            start = self._rng.uniform(self.robot.lower, self.robot.upper)
        return best
