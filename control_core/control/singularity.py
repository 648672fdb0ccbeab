r"""Damping that grows near kinematic singularities (notes 001: rank-deficient J, where small
task velocities need large joint velocities).

The notes' law (000) damps its pseudoinverse with a constant eps. With the SVD
J_r = U S V^T the damped solution is

    J_r^{+(eps)} b = sum_i  sigma_i / (sigma_i^2 + eps)  v_i u_i^T b,

so a constant eps trades, once for all configurations, the accuracy far from singularities
(eps / sigma_i^2 of each component is lost) against the joint speed near one (at most
|b| / (2 sqrt(eps)), at sigma_i = sqrt(eps)). The adaptive rule of Nakamura and Hanafusa
(1986), in the form of Chiaverini (1997), damps only where the smallest singular value
sigma_min falls below a threshold:

    eps(sigma_min) = eps_0                                          sigma_min >= threshold
    eps(sigma_min) = eps_0 + eps_max ( 1 - (sigma_min / threshold)^2 )   sigma_min < threshold

Here eps is the term added to J J^T, the square of those papers' damping factor lambda
(lambda^2 = lambda_max^2 (1 - (sigma_min / threshold)^2)). eps is continuous in sigma_min
and equals eps_0 (the constant law's eps) everywhere away from singularities, so there the
two laws give the same command. eps_0 = 0 is those papers' own form: no damping and the
exact pseudoinverse J_r^+ wherever sigma_min >= threshold (then J_r J_r^+ = I: the task
falls exactly as F asks), damping only near a singularity.

sigma_min is measured on the task's motion Jacobian J_m (`TaskEvaluation.singularity_jacobian`):
J_r itself for the position, relative-position, midpoint and joint tasks, and for a pose task
with axis rows the frame's [J_v rows; J_w]. Those axis rows (a_d x a_e)^T J_w vanish at their
goal, so sigma_min(J_r) falls to 0 at every pose task's goal, and damping raised there would
slow the last millimetres of every such task, though the robot is nowhere near a singularity.

What damping cannot do: along a singular direction the task falls at K sigma^2 / (sigma^2 + eps),
so more damping never makes it fall faster; it bounds the joint speed there (at most
|b| / (2 sqrt(eps)), against |b| / sigma undamped). Where the error lies wholly in the lost
directions (J_r^T b = 0), every damped law commands u = 0: that stall is for the failure
detection's remedy (failure_detection.py) to break.
"""

from __future__ import annotations

import numpy as np

from control_core.control.control_functions import ControlFunction
from control_core.control.control_law import KinematicControlLaw, SingularityDiagnostics
from control_core.tasks import Task, TaskEvaluation


def smallest_singular_value(matrix: np.ndarray) -> float:
    """sigma_min of A (m, n): the smallest of its min(m, n) singular values (0 when rank-deficient)."""
    if matrix.size == 0:
        return 0.0
    return float(np.linalg.svd(matrix, compute_uv=False)[-1])


class AdaptiveDamping:
    """eps(sigma_min) = eps_0 + eps_max (1 - (sigma_min / threshold)^2) below the threshold, else eps_0.

    Args:
        eps_0: the damping away from singularities, >= 0 (the notes' 1e-3; 0 is Chiaverini's
            form, the exact pseudoinverse wherever sigma_min >= threshold).
        sigma_threshold: where the extra damping starts [J_r's unit, m/rad for a position task], > 0.
        eps_max: the extra damping at sigma_min = 0, >= 0; eps_0 + eps_max > 0, so that
            J_r J_r^T + eps I stays positive definite at sigma_min = 0.
    """

    def __init__(self, eps_0: float, sigma_threshold: float, eps_max: float) -> None:
        for name, value, low in (("eps_0", eps_0, 0.0), ("eps_max", eps_max, 0.0)):
            if not np.isfinite(value) or value < low:
                raise ValueError(f"{name} must be finite and >= 0, got {value}")
        if not np.isfinite(sigma_threshold) or sigma_threshold <= 0.0:
            raise ValueError(f"sigma_threshold must be finite and > 0, got {sigma_threshold}")
        if eps_0 + eps_max <= 0.0:
            raise ValueError("eps_0 and eps_max are both 0: the solve would fail at a singularity; make one > 0")
        self.eps_0, self.sigma_threshold, self.eps_max = float(eps_0), float(sigma_threshold), float(eps_max)

    def __call__(self, sigma_min: float) -> float:
        """eps for a smallest singular value sigma_min >= 0."""
        if sigma_min >= self.sigma_threshold:
            return self.eps_0
        ratio = sigma_min / self.sigma_threshold
        return self.eps_0 + self.eps_max * (1.0 - ratio * ratio)

    def for_jacobian(self, jacobian: np.ndarray) -> SingularityDiagnostics:
        """sigma_min of a Jacobian (J_m or J_r) and eps(sigma_min)."""
        sigma_min = smallest_singular_value(jacobian)
        return SingularityDiagnostics(sigma_min, self(sigma_min))

    def __repr__(self) -> str:
        return f"AdaptiveDamping(eps_0={self.eps_0}, sigma_threshold={self.sigma_threshold}, eps_max={self.eps_max})"


class AdaptiveDampingLaw(KinematicControlLaw):
    """u = J_r^{+(eps(sigma_min))} (F(r) - dr/dt): the notes' law with `AdaptiveDamping`'s eps.

    `KinematicControlLaw` with its eps chosen per evaluation (`damping_for`): the same damped
    solve (`damped_pinv_solve`), so with
    sigma_min >= threshold the command is the constant-eps law's with eps = eps_0, bit for
    bit. `singularity` holds the latest `SingularityDiagnostics` (sigma_min and eps used);
    `damping` is eps_0.

    Args:
        task, control_function: as `KinematicControlLaw`.
        damping: the `AdaptiveDamping` rule.
    """

    def __init__(self, task: Task, control_function: ControlFunction, damping: AdaptiveDamping) -> None:
        if not isinstance(damping, AdaptiveDamping):
            raise TypeError(f"damping must be an AdaptiveDamping, got {type(damping).__name__}")
        # not KinematicControlLaw.__init__: eps_0 may be 0 here, which the constant law refuses
        self.task, self.control_function, self.damping = task, control_function, damping.eps_0
        self.adaptive_damping = damping
        self.last: SingularityDiagnostics | None = None

    def damping_for(self, evaluation: TaskEvaluation) -> float:
        self.last = self.adaptive_damping.for_jacobian(evaluation.singularity_jacobian)
        return self.last.damping

    @property
    def singularity(self) -> SingularityDiagnostics | None:
        return self.last

    def __repr__(self) -> str:
        return f"AdaptiveDampingLaw({self.task!r}, {self.control_function!r}, {self.adaptive_damping!r})"


def damped_law(task: Task, control_function: ControlFunction, damping: float | AdaptiveDamping) -> KinematicControlLaw:
    """The single-task law: constant eps (`KinematicControlLaw`) or an `AdaptiveDamping` rule."""
    if isinstance(damping, AdaptiveDamping):
        return AdaptiveDampingLaw(task, control_function, damping)
    return KinematicControlLaw(task, control_function, damping)
