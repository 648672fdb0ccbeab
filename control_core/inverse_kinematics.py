"""Inverse kinematics by running the kinematic controller on the model (notes 000, "Analysis:
Inverse Kinematics"; UAIBot's `ikm`).

The notes: run the control law u = J_r^{+(eps)} F(r) of a constant pose on the model
qdot = u instead of the robot; if r -> 0 the final configuration q_ik solves the inverse
kinematics. Here the model is integrated as q <- clamp(q + u h) with h the step, from the
caller's seed first (the robot's current q, so the nearest solution wins) and then from
random configurations uniform within the joint limits until both tolerances are met.

F is the notes' saturated-linear control function, per component of r: far from the pose
it falls at the constant rate A, so an iteration moves the arm a bounded amount; within
w_tol it is linear with gain K = A / w_tol, and K h = 1 would be a Gauss-Newton step (h = 1/(2K)
is half of one, which runs into the joint limits and local minima less often). The axis
terms 1 - a_d^T a_e are quadratic in the angle error theta, so their rate is doubled (theta
then falls as fast as the position error), and the damping eps is small: their rows of J_r
vanish at the solution like theta, and with the controller's eps = 1e-3 theta creeps at a few
1e-3 rad, above the orientation tolerance. benchmarks/inverse_kinematics.py compares these
choices on the same poses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from control_core.control.control_functions import SaturatedLinearControl
from control_core.control.control_law import KinematicControlLaw
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.tasks import PoseTask

#: w_tol of F: 0.3 m for the position rows, 0.3 for the axis terms (an angle near 0.8 rad).
LINEAR_ZONE = 0.3
#: K = A / w_tol [1/s] of F's linear zone (K h = 0.5 at the default step h = 0.05 s).
GAIN = 10.0
#: Rate factor of the axis terms: they are quadratic in theta, so at twice the rate theta falls
#: as fast as the position error (by K h per iteration) instead of half as fast.
AXIS_RATE = 2.0
#: eps of the damped pseudoinverse: well below (J_w theta)^2 at the orientation tolerance.
DAMPING = 1e-10
#: An attempt has stalled when its error has not halved in this many iterations (a converging
#: one takes 17 in the median, its error halving every few).
STALL_WINDOW = 15
STALL_RATIO = 0.5


@dataclass(frozen=True)
class IKResult:
    """What `InverseKinematics.solve` found.

    Attributes:
        success: both tolerances met.
        positions: q_ik (n,) within the joint limits, or the best q found.
        iterations: controller iterations over all attempts.
        restarts: attempts after the first, from random configurations.
        position_error: ||s_e - s_d|| [m] at `positions`.
        orientation_error: the angle [rad] of R_d^T R_e at `positions`.
        reason: '' on success, else why the pose is refused, in one line.
    """

    success: bool
    positions: np.ndarray
    iterations: int
    restarts: int
    position_error: float
    orientation_error: float
    reason: str


class InverseKinematics:
    """Solves q_ik with s_e(q_ik) = s_d and R_e(q_ik) = R_d, within tolerances and the limits.

    Args:
        robot: the model.
        frame: the frame whose pose is asked for (e.g. 'tool0').
        position_tolerance: on ||s_e - s_d|| [m], > 0.
        orientation_tolerance: on the angle between R_e and R_d [rad], > 0.
        max_iterations: per attempt, >= 1.
        restarts: attempts from random configurations after the seed's, >= 0.
        step: h [s] of q <- q + u h, in (0, 2 / K] = (0, 0.2] (beyond, F's linear zone diverges).
            The defaults: a converging attempt takes about 17 iterations (max_iterations = 100
            leaves room for slow ones), and restarts = 50 leaves about 0.1 % of random KR5
            poses unsolved (a pose refused after all of them costs some 30 ms).
        seed: of the generator of the random configurations (None: from the OS).
        position_only: solve s_e = s_d alone (the task rows s_e - s_d), for arms that cannot
            attain an arbitrary orientation, e.g. planar ones; the orientation is then
            reported but not asked for.
    """

    def __init__(
        self,
        robot: RobotModel,
        frame: str,
        position_tolerance: float = 1e-4,
        orientation_tolerance: float = 1e-3,
        max_iterations: int = 100,
        restarts: int = 50,
        step: float = 0.05,
        seed: int | None = None,
        position_only: bool = False,
    ) -> None:
        for name, value in (
            ("position_tolerance", position_tolerance),
            ("orientation_tolerance", orientation_tolerance),
        ):
            if not np.isfinite(value) or value <= 0.0:
                raise ValueError(f"{name} must be finite and > 0, got {value}")
        for name, value, least in (("max_iterations", max_iterations, 1), ("restarts", restarts, 0)):
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < least:
                raise ValueError(f"{name} must be an integer >= {least}, got {value!r}")
        if not np.isfinite(step) or not 0.0 < step <= 2.0 / GAIN:
            raise ValueError(f"step must be in (0, {2.0 / GAIN}] s, got {step}")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)):
            raise ValueError(f"seed must be an integer or None, got {seed!r}")
        self.robot = robot
        self.frame = frame
        self.frame_id = robot.frame_id(frame)
        self.position_tolerance = float(position_tolerance)
        self.orientation_tolerance = float(orientation_tolerance)
        self.max_iterations = int(max_iterations)
        self.restarts = int(restarts)
        self.step = float(step)
        self.position_only = bool(position_only)
        task = PoseTask(robot, frame, "xyz", "" if position_only else "xyz")
        rate = np.array([1.0] * 3 + [AXIS_RATE] * (task.dimension - 3))
        self.law = KinematicControlLaw(task, SaturatedLinearControl(GAIN * LINEAR_ZONE * rate, LINEAR_ZONE), DAMPING)
        self._kinematics = Kinematics(robot)
        self._random = np.random.default_rng(seed)
        self._reach_origin, self._reach = _reach(robot, self.frame_id)

    def solve(self, target: PoseReference, seed_positions: np.ndarray) -> IKResult:
        """q_ik for the pose (s_d, R_d) of `target` (its velocities are ignored), first from
        `seed_positions` (clamped into the limits), then from random configurations."""
        seed = np.asarray(seed_positions, dtype=float)
        if seed.shape != (self.robot.nq,) or not np.all(np.isfinite(seed)):
            raise ValueError(f"seed_positions must be {self.robot.nq} finite numbers, got {seed_positions!r}")
        start = np.clip(seed, self.robot.lower, self.robot.upper)
        goal = PoseReference(np.asarray(target.position, dtype=float), np.asarray(target.rotation, dtype=float))
        malformed = _malformed(goal, check_rotation=not self.position_only)
        if malformed:
            return IKResult(False, start, 0, 0, math.nan, math.nan, malformed)
        distance = float(np.linalg.norm(goal.position - self._reach_origin))
        if distance > self._reach + self.position_tolerance:
            reason = (
                f"target is {distance:.3f} m from the first joint, beyond the arm's reach of {self._reach:.3f} m: "
                f"position error at least {distance - self._reach:.3f} m"
            )
            return IKResult(False, start, 0, 0, *self._errors(goal, start), reason)
        iterations, best = 0, (np.inf, start)
        for attempt in range(self.restarts + 1):
            if attempt:
                start = self._random.uniform(self.robot.lower, self.robot.upper)
            q, count, measure = self._attempt(goal, start)
            iterations += count
            if measure <= 1.0:
                return IKResult(True, q, iterations, attempt, *self._errors(goal, q), "")
            if measure < best[0]:
                best = measure, q
        q = best[1]
        position_error, orientation_error = self._errors(goal, q)
        orientation = "" if self.position_only else f" / {self.orientation_tolerance:g} rad"
        reason = (
            f"not reached within {self.position_tolerance:g} m{orientation} after {self.restarts} restarts: "
            f"best {position_error:.3g} m, {orientation_error:.3g} rad"
        )
        return IKResult(False, q, iterations, self.restarts, position_error, orientation_error, reason)

    def _attempt(self, goal: PoseReference, q: np.ndarray) -> tuple[np.ndarray, int, float]:
        """Integrate q <- clamp(q + u h) from q until the tolerances are met, the error has not
        halved in STALL_WINDOW iterations, or max_iterations. Returns the last q, the
        iterations and the error measure at q."""
        kinematics, law, lower, upper = self._kinematics, self.law, self.robot.lower, self.robot.upper
        checkpoint = np.inf
        for iteration in range(self.max_iterations + 1):
            kinematics.update(q)
            step = law.compute(kinematics, goal)
            measure = self._measure(step.task_value)
            if measure <= 1.0 or iteration == self.max_iterations:
                break
            if iteration % STALL_WINDOW == 0:
                if measure > STALL_RATIO * checkpoint:
                    break
                checkpoint = measure
            q = np.minimum(np.maximum(q + step.command * self.step, lower), upper)
        return q, iteration, measure

    def _measure(self, r: np.ndarray) -> float:
        """The errors in tolerances, read from the task value r (<= 1 when the pose is reached):
        ||s_e - s_d|| = ||r_{1..3}|| and, as the axis terms sum to 2 - 2 cos(theta) = 4 sin^2(theta/2),
        the angle theta = 2 asin(sqrt(r_4 + r_5 + r_6) / 2)."""
        r = r.tolist()  # plain floats: numpy's per-call cost dwarfs the arithmetic
        measure = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) / self.position_tolerance
        if self.position_only:
            return measure
        angle = 2.0 * math.asin(min(1.0, math.sqrt(max(0.0, r[3] + r[4] + r[5])) / 2.0))
        return max(measure, angle / self.orientation_tolerance)

    def _errors(self, goal: PoseReference, q: np.ndarray) -> tuple[float, float]:
        """||s_e - s_d|| [m] and the angle of R_d^T R_e [rad] at q, from forward kinematics."""
        self._kinematics.update(q)
        placement = self._kinematics.placement(self.frame_id)
        position_error = float(np.linalg.norm(placement.translation - goal.position))
        return position_error, float(np.linalg.norm(pin.log3(goal.rotation.T @ placement.rotation)))


def _malformed(goal: PoseReference, check_rotation: bool) -> str:
    """Why the target is not a pose ('' if it is one)."""
    if goal.position.shape != (3,) or goal.rotation.shape != (3, 3):
        shapes = f"{goal.position.shape} and {goal.rotation.shape}"
        return f"target position must have shape (3,) and rotation (3, 3), got {shapes}"
    if not (np.all(np.isfinite(goal.position)) and np.all(np.isfinite(goal.rotation))):
        return "target has non-finite values"
    if check_rotation:
        deviation = float(np.abs(goal.rotation.T @ goal.rotation - np.eye(3)).max())
        if deviation > 1e-6 or np.linalg.det(goal.rotation) < 0.0:
            return f"target rotation is not a rotation matrix (max |R^T R - I| = {deviation:.2g})"
    return ""


def _reach(robot: RobotModel, frame_id: int) -> tuple[np.ndarray, float]:
    """The first moving joint's origin (fixed in the world) and a bound on the distance from it
    to the frame: the sum of the link offsets after it, plus the stroke of prismatic joints."""
    model = robot.model
    frame = model.frames[frame_id]
    chain = list(model.supports[frame.parentJoint])[1:]  # joint ids from the base, universe excluded
    if not chain:  # a frame on the base: it never moves
        return robot.model.frames[frame_id].placement.translation.copy(), 0.0
    reach = float(np.linalg.norm(frame.placement.translation))
    reach += sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in chain[1:])
    for j in chain:
        if model.joints[j].shortname().startswith("JointModelP"):  # PX, PY, PZ, PrismaticUnaligned
            index = model.joints[j].idx_q
            reach += max(abs(robot.lower[index]), abs(robot.upper[index]))
    return model.jointPlacements[chain[0]].translation.copy(), reach
