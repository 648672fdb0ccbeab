"""Reference trajectories t -> PoseReference, with no ROS (notes 000, Examples 1 and 2)."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
import pinocchio as pin

from kinematic_control.pose_reference import PoseReference
from kinematic_control.robot_model import FramePose

PLANES = ("xy", "yz", "zx", "xz", "yx", "zy")


class Trajectory(ABC):
    """A desired end-effector motion H_d(t) with its twist and acceleration."""

    @abstractmethod
    def sample(self, t: float) -> PoseReference:
        """The reference at time t [s]."""


class ConstantPose(Trajectory):
    """H_d(t) = H_d, zero twist."""

    def __init__(self, position: np.ndarray, rotation: np.ndarray) -> None:
        self._reference = PoseReference(np.array(position, dtype=float), np.array(rotation, dtype=float))

    def sample(self, t: float) -> PoseReference:
        return self._reference

    def __repr__(self) -> str:
        return f"ConstantPose(position={self._reference.position.tolist()})"


def offset_pose(start: FramePose, translation: np.ndarray, rpy: np.ndarray) -> ConstantPose:
    """H_d = Trans(translation) H_start Rot(rpy): the translation in world axes, the rotation
    (roll-pitch-yaw, about the frame's own axes) at the frame's origin.

    Example 1 of the notes is offset_pose(H_e(q0), [-0.3, 0.2, -0.3], 0).
    """
    rotation = start.rotation @ pin.rpy.rpyToMatrix(np.asarray(rpy, dtype=float))
    return ConstantPose(start.position + np.asarray(translation, dtype=float), rotation)


def rotation_with_z_along(axis: np.ndarray) -> np.ndarray:
    """The rotation of least angle that takes the world z axis onto `axis` (normalized)."""
    axis = np.asarray(axis, dtype=float)
    norm = np.linalg.norm(axis)
    if not np.isfinite(norm) or norm < 1e-9:
        raise ValueError(f"the axis must be a non-zero finite vector, got {axis.tolist()}")
    return pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis / norm).toRotationMatrix()


class Circle(Trajectory):
    """A circle at constant speed with constant orientation (Example 2 of the notes):

        s_d(t) = c + R (cos(w t + phi) e_1 + sin(w t + phi) e_2)

    with e_1, e_2 the world axes named by `plane` ("xz": e_1 = x, e_2 = z, as in Example 2,
    where c = [0, 0.6, 0.6] m, R = 0.2 m, w = pi/2 rad/s).

    Args:
        radius: R [m], > 0.
        center: c [m].
        angular_speed: w [rad/s].
        plane: two distinct letters among x, y, z.
        rotation: the constant R_d (default: z axis along world y, as Example 2 asks).
        phase: phi [rad].
    """

    def __init__(
        self,
        radius: float,
        center: np.ndarray,
        angular_speed: float,
        plane: str = "xz",
        rotation: np.ndarray | None = None,
        phase: float = 0.0,
    ) -> None:
        if plane not in PLANES:
            raise ValueError(f"plane must be one of {', '.join(PLANES)}, got '{plane}'")
        if not np.isfinite(radius) or radius <= 0.0:
            raise ValueError(f"radius must be finite and > 0, got {radius}")
        if not np.isfinite(angular_speed) or not np.isfinite(phase):
            raise ValueError("angular_speed and phase must be finite")
        self.radius = float(radius)
        self.center = np.array(center, dtype=float)
        self.angular_speed = float(angular_speed)
        self.phase = float(phase)
        self.plane = plane
        identity = np.eye(3)
        self._e1 = identity["xyz".index(plane[0])]
        self._e2 = identity["xyz".index(plane[1])]
        self.rotation = rotation_with_z_along([0.0, 1.0, 0.0]) if rotation is None else np.array(rotation)

    def sample(self, t: float) -> PoseReference:
        angle = self.angular_speed * t + self.phase
        cos, sin = np.cos(angle), np.sin(angle)
        radius, speed = self.radius, self.radius * self.angular_speed
        return PoseReference(
            position=self.center + radius * (cos * self._e1 + sin * self._e2),
            rotation=self.rotation,
            linear_velocity=speed * (-sin * self._e1 + cos * self._e2),
            linear_acceleration=-speed * self.angular_speed * (cos * self._e1 + sin * self._e2),
        )

    def __repr__(self) -> str:
        return (
            f"Circle(radius={self.radius}, center={self.center.tolist()}, "
            f"angular_speed={self.angular_speed}, plane={self.plane!r})"
        )
