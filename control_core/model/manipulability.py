r"""Manipulability for monitoring: Yoshikawa's measure and the velocity ellipsoid (notes 001).

The notes' velocity manipulability ellipsoid is the image of the unit ball of joint speeds,
qdot^T qdot = 1, under v = J qdot:

    v^T ( J J^T )^{-1} v = 1.

With the SVD J = U S V^T (singular values sigma_1 >= ... >= sigma_m >= 0, m <= n) its
semi-axes are sigma_i along the columns u_i of U, and its volume is proportional to
Yoshikawa's measure (1985)

    w = sqrt( det( J J^T ) ) = sigma_1 sigma_2 ... sigma_m,

zero exactly at a kinematic singularity (rank J < m). The force manipulability ellipsoid,
the wrenches gamma that unit joint torques tau^T tau = 1 balance (tau = J^T gamma), is

    gamma^T ( J J^T ) gamma = 1,

with the same principal axes u_i and the inverse semi-axes 1 / sigma_i (infinite where
sigma_i = 0: along a singular direction the structure holds any force with no torque).

By default the frame helpers use the linear part J_v (3 x n) of the geometric Jacobian,
whose ellipsoid is in [m/s per rad/s]; the angular part's is in [rad/s per rad/s], and
the two do not mix in one measure without a length scale.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from control_core.model.robot_model import Kinematics

#: Rows of the 6 x n geometric Jacobian [J_v; J_omega] each part selects.
JACOBIAN_PARTS = {"linear": slice(0, 3), "angular": slice(3, 6), "full": slice(0, 6)}


class JacobianShapeError(ValueError):
    """A Jacobian the measure is not defined for (not 2-D, or more rows than columns)."""


def _checked(jacobian: np.ndarray) -> np.ndarray:
    matrix = np.asarray(jacobian, dtype=float)
    if matrix.ndim != 2:
        raise JacobianShapeError(f"a Jacobian is a 2-D (m x n) matrix, got shape {matrix.shape}")
    rows, columns = matrix.shape
    if rows == 0 or rows > columns:
        raise JacobianShapeError(
            f"the measure needs an m x n Jacobian with 1 <= m <= n, got {rows} x {columns}: with more task rows "
            "than joints det(J J^T) is 0 everywhere; pick the rows that matter (e.g. the plane's two for a planar arm)"
        )
    if not np.all(np.isfinite(matrix)):
        raise JacobianShapeError("the Jacobian has non-finite entries")
    return matrix


def yoshikawa(jacobian: np.ndarray) -> float:
    """w = sqrt(det(J J^T)) for an m x n Jacobian with m <= n, as the product of J's singular values
    (which stays >= 0 where det(J J^T) rounds to a tiny negative number near a singularity)."""
    return float(np.prod(np.linalg.svd(_checked(jacobian), compute_uv=False)))


class VelocityEllipsoid(NamedTuple):
    """The velocity manipulability ellipsoid v^T (J J^T)^{-1} v = 1 of an m x n Jacobian.

    Attributes:
        semi_axes: sigma_1 >= ... >= sigma_m >= 0, shape (m,) [task velocity per joint velocity].
        directions: u_1 ... u_m as the columns of an orthonormal (m, m) matrix; each column's
            sign is chosen so that its entry of largest magnitude is positive (the SVD leaves
            it free), so the same J always gives the same directions.
    """

    semi_axes: np.ndarray
    directions: np.ndarray

    @property
    def volume_measure(self) -> float:
        """prod sigma_i, Yoshikawa's w (the ellipsoid's volume over the unit ball's)."""
        return float(np.prod(self.semi_axes))

    @property
    def force_semi_axes(self) -> np.ndarray:
        """The force ellipsoid's gamma^T (J J^T) gamma = 1: 1 / sigma_i along the same u_i
        [wrench per joint torque, N per N m for J_v], ascending; inf where sigma_i = 0."""
        with np.errstate(divide="ignore"):
            return 1.0 / self.semi_axes

    @property
    def condition_number(self) -> float:
        """sigma_1 / sigma_m (inf at a singularity): how far the ellipsoid is from a sphere."""
        return float(self.semi_axes[0] / self.semi_axes[-1]) if self.semi_axes[-1] > 0.0 else float("inf")


def velocity_ellipsoid(jacobian: np.ndarray) -> VelocityEllipsoid:
    """The semi-axes sigma_i and directions u_i of J's velocity ellipsoid, from the SVD J = U S V^T."""
    u, sigma, _ = np.linalg.svd(_checked(jacobian), full_matrices=False)
    largest = np.argmax(np.abs(u), axis=0)
    signs = np.where(u[largest, np.arange(u.shape[1])] < 0.0, -1.0, 1.0)
    return VelocityEllipsoid(sigma, u * signs)


class FrameManipulability(NamedTuple):
    """A frame's manipulability at one configuration: Yoshikawa's w and the velocity ellipsoid."""

    measure: float
    ellipsoid: VelocityEllipsoid


def frame_manipulability(kinematics: Kinematics, frame_id: int, part: str = "linear") -> FrameManipulability:
    """w and the ellipsoid of a frame's J_v (part 'linear', the default), J_omega ('angular') or the
    full 6 x n J ('full'), read from the kinematics snapshot."""
    if part not in JACOBIAN_PARTS:
        raise ValueError(f"part must be one of {', '.join(JACOBIAN_PARTS)}, got '{part}'")
    ellipsoid = velocity_ellipsoid(kinematics.jacobian(frame_id)[JACOBIAN_PARTS[part]])
    return FrameManipulability(ellipsoid.volume_measure, ellipsoid)
