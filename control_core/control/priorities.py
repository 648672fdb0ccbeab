r"""A secondary objective in the null space of the main task (redundancy resolution).

When the task has fewer rows than the robot has joints (g < n, e.g. the position task on
the six-joint KR5), J_r has a null space: joint velocities that leave r unchanged to first
order. The law adds a secondary velocity u_0(q) projected onto it:

    u = J_r^{+(eps)} ( F(r) - dr/dt )  +  N u_0(q),        N = I - J_r^+ J_r

the first term the notes' law (000), the second Liegeois' gradient projection (Siciliano
et al., "Robotics: Modelling, Planning and Control", section 3.5.1). u_0 is a gradient step
of a measure of q: towards the middle of the joint ranges, away from the limits, or up
Yoshikawa's manipulability.

Why N uses the undamped pseudoinverse J_r^+ and not the damped one: with the SVD
J_r = U S V^T, the damped projector is

    N_eps = I - J_r^{+(eps)} J_r = V diag( eps / (sigma_i^2 + eps) ) V^T,
    J_r N_eps = U diag( sigma_i eps / (sigma_i^2 + eps) ) V^T  !=  0,

so N_eps u_0 moves the task: each task direction gets sigma_i eps / (sigma_i^2 + eps) of
u_0, worst (sqrt(eps) / 2) at sigma_i = sqrt(eps), near a singularity. The exact projector
N = I - V_r V_r^T (V_r: right singular vectors of the singular values above the rank
tolerance) gives J_r N = U_r S_r V_r^T (I - V_r V_r^T) = 0 up to rounding, plus at most
tolerance * sigma_max from the singular values the tolerance drops. So J_r u equals
J_r J_r^{+(eps)} (F(r) - dr/dt) whatever u_0 is: at a given q the secondary objective does
not change the task's rate at all.

What it does change over a run: q itself, and with q both the damped term's task-space
gain J_r J_r^{+(eps)} = U diag(sigma_i^2 / (sigma_i^2 + eps)) U^T (which depends on q unless
eps = 0) and, in discrete time, the second-order term of r(q + dt u) - r(q) - dt J_r u,
O(dt^2 |N u_0|^2). The task's error history with and without the secondary objective
therefore differs by these two effects, not by the projected term's first order.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from control_core.control.control_functions import ControlFunction, positive
from control_core.control.control_law import (
    DEFAULT_DAMPING,
    ControlStep,
    KinematicControlLaw,
    SingularityDiagnostics,
)
from control_core.control.singularity import AdaptiveDamping, AdaptiveDampingLaw, damped_law
from control_core.model.manipulability import JACOBIAN_PARTS, yoshikawa
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.tasks import Task, TaskEvaluation


def row_space_basis(matrix: np.ndarray, rank_tolerance: float | None = None) -> np.ndarray:
    """V_r (n, r): an orthonormal basis of the row space of A, from its SVD.

    Args:
        matrix: A, shape (m, n).
        rank_tolerance: singular values at or below rank_tolerance * sigma_max count as zero;
            default max(m, n) * machine epsilon, numpy's matrix_rank rule.
    """
    _, singular_values, vt = np.linalg.svd(matrix, full_matrices=False)
    if rank_tolerance is None:
        rank_tolerance = max(matrix.shape) * np.finfo(float).eps
    if singular_values.size == 0 or singular_values[0] == 0.0:
        return np.zeros((matrix.shape[1], 0))
    rank = int(np.count_nonzero(singular_values > rank_tolerance * singular_values[0]))
    return vt[:rank].T


class SecondaryObjective(ABC):
    """A measure of the configuration and the gradient step u_0(q) that improves it.

    Subclasses give `measure` (the scalar, with the direction of improvement in their
    docstring), `gradient` (d measure / dq, shape (n,)) and `velocity` (u_0 [rad/s]).
    """

    gain: float

    @abstractmethod
    def measure(self, kinematics: Kinematics) -> float:
        """The scalar the objective improves, at the snapshot's q."""

    @abstractmethod
    def gradient(self, kinematics: Kinematics) -> np.ndarray:
        """d measure / dq at the snapshot's q, shape (n,)."""

    @abstractmethod
    def velocity(self, kinematics: Kinematics) -> np.ndarray:
        """u_0(q) [rad/s or m/s], shape (n,): gain times the gradient, signed to improve the measure."""


def _finite_ranges(robot: RobotModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lower, upper, mask) with mask True for joints whose range is finite and positive."""
    lower, upper = robot.lower, robot.upper
    mask = np.isfinite(lower) & np.isfinite(upper) & (upper > lower) & (upper - lower < 1e6)
    if not mask.any():
        raise ValueError(f"robot '{robot.name}' has no joint with finite position limits")
    return np.where(mask, lower, 0.0), np.where(mask, upper, 1.0), mask


class JointCentring(SecondaryObjective):
    r"""Towards the middle of the joint ranges (Liegeois' criterion, Siciliano 3.5.1):

        m(q) = 1/2 sum_i ( (q_i - c_i) / h_i )^2,     c_i = (q_max,i + q_min,i) / 2,
                                                      h_i = (q_max,i - q_min,i) / 2
        u_0 = -gain grad m = -gain (q_i - c_i) / h_i^2

    m is lowered (0 at the centre, 1/2 per joint at a limit). Joints without finite limits
    are left out (their terms are zero).

    Args:
        robot: the model, for the limits.
        gain: [rad^2/s], > 0.
    """

    def __init__(self, robot: RobotModel, gain: float) -> None:
        self.gain = positive("gain", gain)
        lower, upper, self._mask = _finite_ranges(robot)
        self.centre = 0.5 * (lower + upper)
        self._inverse_square_half_range = np.where(self._mask, 1.0 / (0.5 * (upper - lower)) ** 2, 0.0)

    def measure(self, kinematics: Kinematics) -> float:
        offset = kinematics.q - self.centre
        return float(0.5 * np.sum(self._inverse_square_half_range * offset**2))

    def gradient(self, kinematics: Kinematics) -> np.ndarray:
        return self._inverse_square_half_range * (kinematics.q - self.centre)

    def velocity(self, kinematics: Kinematics) -> np.ndarray:
        return -self.gain * self.gradient(kinematics)

    def __repr__(self) -> str:
        return f"JointCentring(gain={self.gain})"


class LimitDistance(SecondaryObjective):
    r"""Away from the joint limits, by the barrier of Zghal et al. (1990), also used by Chan and Dubey (1995):

        H(q) = sum_i (q_max,i - q_min,i)^2 / ( 4 (q_max,i - q_i)(q_i - q_min,i) )
        dH/dq_i = (q_max,i - q_min,i)^2 (2 q_i - q_max,i - q_min,i) / ( 4 (q_max,i - q_i)^2 (q_i - q_min,i)^2 )
        u_0 = -gain grad H

    H is lowered: 1 per joint at the middle of its range, growing without bound at a limit,
    so unlike `JointCentring` it is nearly flat mid-range and pushes hard near a limit.
    The distances to the limits are floored at 1e-6 of the range, so the gradient stays
    finite (and points inwards) at or past a limit. Joints without finite limits are left out.

    Args:
        robot: the model, for the limits.
        gain: [rad^2/s], > 0.
    """

    def __init__(self, robot: RobotModel, gain: float) -> None:
        self.gain = positive("gain", gain)
        self.lower, self.upper, self._mask = _finite_ranges(robot)
        self._range = self.upper - self.lower
        self._floor = 1e-6 * self._range

    def _distances(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.maximum(q - self.lower, self._floor), np.maximum(self.upper - q, self._floor)

    def measure(self, kinematics: Kinematics) -> float:
        to_lower, to_upper = self._distances(kinematics.q)
        return float(np.sum(np.where(self._mask, self._range**2 / (4.0 * to_lower * to_upper), 0.0)))

    def gradient(self, kinematics: Kinematics) -> np.ndarray:
        to_lower, to_upper = self._distances(kinematics.q)
        slope = self._range**2 * (to_lower - to_upper) / (4.0 * (to_lower * to_upper) ** 2)
        return np.where(self._mask, slope, 0.0)

    def velocity(self, kinematics: Kinematics) -> np.ndarray:
        return -self.gain * self.gradient(kinematics)

    def __repr__(self) -> str:
        return f"LimitDistance(gain={self.gain})"


class Manipulability(SecondaryObjective):
    r"""Up Yoshikawa's manipulability of a frame (notes 001, the velocity ellipsoid's volume):

        w(q) = sqrt( det( J J^T ) ) = prod_i sigma_i(J)

    with J the frame's J_v (3 x n) by default ('angular': J_omega, 'full': the 6 x n J).
    The gradient is analytic, from the SVD J = U S V^T and the derivative of each singular
    value, d sigma_i / dq_k = u_i^T (dJ/dq_k) v_i:

        dw/dq_k = sum_i ( prod_{j != i} sigma_j ) u_i^T (dJ/dq_k) v_i

    (equal to w tr(J^+ dJ/dq_k) where J has full rank, and still defined at a singularity,
    where it points out of it). dJ/dq_k is pinocchio's Jacobian time variation for the joint
    velocity e_k (computeJointJacobiansTimeVariation, getFrameJacobianTimeVariation in
    LOCAL_WORLD_ALIGNED): n passes per cycle, in scratch data of this objective's own.
    u_0 = +gain grad w: w is raised. Singular values are assumed distinct (where two are
    equal the sum is still the gradient of the product).

    Args:
        robot: the model (the frame's owner; gives the scratch data).
        frame: the frame's name.
        gain: [rad^2/s per unit of w], > 0.
        part: 'linear', 'angular' or 'full'.
    """

    def __init__(self, robot: RobotModel, frame: str, gain: float, part: str = "linear") -> None:
        if part not in JACOBIAN_PARTS:
            raise ValueError(f"part must be one of {', '.join(JACOBIAN_PARTS)}, got '{part}'")
        self.gain = positive("gain", gain)
        self.frame, self.frame_id, self.part = frame, robot.frame_id(frame), part
        self._rows = JACOBIAN_PARTS[part]
        rows = self._rows.stop - self._rows.start
        if rows > robot.nq:
            raise ValueError(
                f"the {part} Jacobian of '{frame}' has {rows} rows and {robot.name} {robot.nq} joints: "
                "det(J J^T) would be 0 everywhere"
            )
        self._others = ~np.eye(rows, dtype=bool)
        self._model = robot.model
        self._data = robot.model.createData()
        self._unit_velocities = np.eye(robot.nq)

    def measure(self, kinematics: Kinematics) -> float:
        return yoshikawa(kinematics.jacobian(self.frame_id)[self._rows])

    def jacobian_derivatives(self, q: np.ndarray) -> np.ndarray:
        """dJ/dq_k for k = 1..n, shape (n, rows, n), of the chosen part."""
        model, data = self._model, self._data
        derivatives = []
        for unit in self._unit_velocities:
            pin.computeJointJacobiansTimeVariation(model, data, q, unit)
            derivatives.append(
                pin.getFrameJacobianTimeVariation(model, data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)[self._rows]
            )
        return np.array(derivatives)

    def gradient(self, kinematics: Kinematics) -> np.ndarray:
        u, sigma, vt = np.linalg.svd(kinematics.jacobian(self.frame_id)[self._rows], full_matrices=False)
        # prod_{j != i} sigma_j without dividing by sigma_i (which may be 0): row i masks out sigma_i
        others = np.prod(np.where(self._others, sigma, 1.0), axis=1)
        derivatives = self.jacobian_derivatives(kinematics.q)  # (n, rows, n)
        # u_i^T (dJ/dq_k) v_i for all i, k
        sensitivities = np.einsum("ri,krc,ic->ki", u, derivatives, vt)
        return sensitivities @ others

    def velocity(self, kinematics: Kinematics) -> np.ndarray:
        return self.gain * self.gradient(kinematics)

    def __repr__(self) -> str:
        return f"Manipulability(frame={self.frame!r}, part={self.part!r}, gain={self.gain})"


class PriorityTerms(NamedTuple):
    """The parts of one prioritized command, for diagnostics.

    Attributes:
        main: J_r^{+(eps)} (F(r) - dr/dt), shape (n,).
        secondary: u_0(q), the objectives' summed velocity, shape (n,).
        projected: N u_0, shape (n,); the command is main + projected.
        null_space_dimension: n - rank(J_r).
    """

    main: np.ndarray
    secondary: np.ndarray
    projected: np.ndarray
    null_space_dimension: int


class PrioritizedControlLaw(KinematicControlLaw):
    """u = J_r^{+(eps)} (F(r) - dr/dt) + N u_0(q), N = I - J_r^+ J_r exact (see the module docstring).

    The same `compute(kinematics, reference) -> ControlStep` as `KinematicControlLaw`; the main
    term is computed exactly as there (same damped solve, same eps), so at the same q the
    two laws' commands differ only by N u_0, which J_r maps to zero. `last` holds the
    latest `PriorityTerms`.

    The null space is J_r's, so it includes directions where the task function is flat, not
    only the robot's redundancy: the notes' axis rows 1 - a_d^T a_e have the Jacobian
    (a_d x a_e)^T J_w, zero where the axis is aligned, so at the goal of a pose task J_r
    loses those rows and u_0 may turn the tool about them (the axis term sees it at second
    order, r = 1 - cos theta; its feedback then turns it back). The position task has no
    such rows; with axis rows (pose, position_and_axis), expect u_0 to use them near their goal.

    Args:
        task, control_function: as `KinematicControlLaw`.
        objectives: one `SecondaryObjective` or several; their velocities add up to u_0.
        damping: the main term's eps (> 0, as `KinematicControlLaw`), or an `AdaptiveDamping`
            rule (as `AdaptiveDampingLaw`; with eps_0 = 0 the main term is J_r^+ away from
            singularities, so J_r u = F(r) - dr/dt exactly, whatever u_0).
        rank_tolerance: relative singular-value cut-off of the projector (see
            `row_space_basis`).
    """

    def __init__(
        self,
        task: Task,
        control_function: ControlFunction,
        objectives: SecondaryObjective | Sequence[SecondaryObjective],
        damping: float | AdaptiveDamping = DEFAULT_DAMPING,
        rank_tolerance: float | None = None,
    ) -> None:
        self.main = damped_law(task, control_function, damping)
        self.task, self.control_function, self.damping = task, control_function, self.main.damping
        self.objectives = (objectives,) if isinstance(objectives, SecondaryObjective) else tuple(objectives)
        if not self.objectives:
            raise ValueError("a prioritized law needs at least one secondary objective")
        for objective in self.objectives:
            if not isinstance(objective, SecondaryObjective):
                raise TypeError(f"{objective!r} is a {type(objective).__name__}, not a SecondaryObjective")
        if rank_tolerance is not None and (not np.isfinite(rank_tolerance) or rank_tolerance < 0.0):
            raise ValueError(f"rank_tolerance must be finite and >= 0, got {rank_tolerance}")
        self.rank_tolerance = rank_tolerance
        self.last: PriorityTerms | None = None

    def compute(self, kinematics: Kinematics, reference: PoseReference) -> ControlStep:
        evaluation = self.task.evaluate(kinematics, reference)
        main = self.task_command(evaluation)
        secondary = self.objectives[0].velocity(kinematics)
        for objective in self.objectives[1:]:
            secondary = secondary + objective.velocity(kinematics)
        basis = row_space_basis(evaluation.jacobian, self.rank_tolerance)
        projected = secondary - basis @ (basis.T @ secondary)
        self.last = PriorityTerms(main, secondary, projected, basis.shape[0] - basis.shape[1])
        return ControlStep(main + projected, evaluation.value)

    def task_command(self, evaluation: TaskEvaluation) -> np.ndarray:
        """The main term alone, J_r^{+(eps)} (F(r) - dr/dt), as the single-task law computes it."""
        return self.main.task_command(evaluation)

    @property
    def singularity(self) -> SingularityDiagnostics | None:
        return self.main.singularity

    def _damping_repr(self) -> str:
        return repr(self.main.adaptive_damping) if isinstance(self.main, AdaptiveDampingLaw) else repr(self.damping)

    def __repr__(self) -> str:
        return (
            f"PrioritizedControlLaw({self.task!r}, {self.control_function!r}, "
            f"objectives={list(self.objectives)}, damping={self._damping_repr()})"
        )
