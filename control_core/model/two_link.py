"""The two-link planar arm of notes 003 in closed form: kinematics, inverse kinematics and the
clearance of its links from a circular obstacle, vectorized over configurations.

Notes 003 ("Forward kinematics of two-link robot"), in the arm's plane (x, y):

    elbow    (x_0, y_0) = (l_1 c_1, l_1 s_1)
    tip      (x, y)     = (l_1 c_1 + l_2 c_12, l_1 s_1 + l_2 s_12)

and ("Inverse kinematics of two-link robot"), from the cosine rule,

    theta_2 = +- acos((x^2 + y^2 - l_1^2 - l_2^2) / (2 l_1 l_2))
    theta_1 = atan2(y, x) - atan2(l_2 s_2, l_1 + l_2 c_2)

(the notes write the second term as asin(l_2 s_2 / r); atan2 is the same angle on the whole
workspace). config/robots/two_link_planar.urdf puts this plane upright: the notes' x is
base_link's x, their y is base_link's z.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


class Unreachable(ValueError):
    """A target the arm cannot reach, with the reason."""


@dataclass(frozen=True)
class TwoLinkArm:
    """Link lengths l_1, l_2 [m] (the notes' l_1 = l_2 = 1)."""

    l1: float = 1.0
    l2: float = 1.0

    def elbow(self, q: np.ndarray) -> np.ndarray:
        """(x_0, y_0) [m] of q (..., 2) [rad], shape (..., 2)."""
        q = np.asarray(q, float)
        return self.l1 * np.stack([np.cos(q[..., 0]), np.sin(q[..., 0])], axis=-1)

    def forward(self, q: np.ndarray) -> np.ndarray:
        """The tip (x, y) [m] of q (..., 2) [rad], shape (..., 2)."""
        q = np.asarray(q, float)
        angle = q[..., 0] + q[..., 1]
        return self.elbow(q) + self.l2 * np.stack([np.cos(angle), np.sin(angle)], axis=-1)

    def inverse(self, target: np.ndarray) -> list[np.ndarray]:
        """Both elbow solutions [theta_1, theta_2] (elbow-down theta_2 >= 0 first) of a tip
        target (x, y) [m]; one when the arm is stretched or folded; `Unreachable` says why
        when there is none (or infinitely many, at the base with l_1 = l_2)."""
        x, y = (float(v) for v in np.asarray(target, float).reshape(2))
        if not (math.isfinite(x) and math.isfinite(y)):
            raise Unreachable(f"target ({x}, {y}) is not finite")
        reach_squared = x * x + y * y
        distance = math.sqrt(reach_squared)
        outer, inner = self.l1 + self.l2, abs(self.l1 - self.l2)
        if distance > outer:
            raise Unreachable(f"target at {distance:.6g} m from the base is beyond the reach l1 + l2 = {outer:g} m")
        if distance < inner:
            raise Unreachable(
                f"target at {distance:.6g} m from the base is inside the inner reach |l1 - l2| = {inner:g} m"
            )
        if distance == 0.0:
            raise Unreachable("target at the base: every theta_1 reaches it (infinitely many solutions)")
        cosine = (reach_squared - self.l1**2 - self.l2**2) / (2.0 * self.l1 * self.l2)
        elbow_angle = math.acos(min(1.0, max(-1.0, cosine)))
        solutions = []
        for theta_2 in (elbow_angle, -elbow_angle) if 0.0 < elbow_angle < math.pi else (elbow_angle,):
            theta_1 = math.atan2(y, x) - math.atan2(self.l2 * math.sin(theta_2), self.l1 + self.l2 * math.cos(theta_2))
            solutions.append(np.array([wrap_angle(theta_1), theta_2]))
        return solutions

    def circle_clearance(
        self, q: np.ndarray, centre: np.ndarray, radius: float, link_radius: float, joint_radius: float
    ) -> np.ndarray:
        """Clearance [m] of the arm from a disc (centre (2,), radius) at q (..., 2): each link a
        segment thickened by link_radius, a ball of joint_radius at the elbow and at the tip,

            c(q) = min(d(o, [0, e]) - rho_l, d(o, [e, t]) - rho_l, |o - e| - rho_j, |o - t| - rho_j) - r

        with d(o, [a, b]) the distance from the centre o to the segment from a to b."""
        centre = np.asarray(centre, float)
        elbow, tip = self.elbow(q), self.forward(q)
        base = np.zeros_like(elbow)
        distances = np.stack(
            [
                _point_segment_distance(centre, base, elbow) - link_radius,
                _point_segment_distance(centre, elbow, tip) - link_radius,
                np.linalg.norm(elbow - centre, axis=-1) - joint_radius,
                np.linalg.norm(tip - centre, axis=-1) - joint_radius,
            ]
        )
        return distances.min(axis=0) - radius


def wrap_angle(angle: float | np.ndarray) -> float | np.ndarray:
    """The angle in [-pi, pi)."""
    return (
        (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi
        if isinstance(angle, np.ndarray)
        else (angle + math.pi) % (2.0 * math.pi) - math.pi
    )


def _point_segment_distance(point: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """|p - (a + u (b - a))| with u = clip(((p - a) . (b - a)) / |b - a|^2, 0, 1), over (..., 2)."""
    along = end - start
    fraction = np.clip(np.sum((point - start) * along, axis=-1) / np.sum(along * along, axis=-1), 0.0, 1.0)
    return np.linalg.norm(start + fraction[..., None] * along - point, axis=-1)
