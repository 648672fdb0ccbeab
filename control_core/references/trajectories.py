"""Reference trajectories t -> PoseReference (and t -> JointReference), with no ROS (notes 000, Examples 1 and 2)."""

from __future__ import annotations

import bisect
import itertools
from abc import ABC, abstractmethod

import numpy as np
import pinocchio as pin

from control_core.model.robot_model import FramePose
from control_core.references.joint_reference import JointReference
from control_core.references.pose_reference import PoseReference

PLANES = ("xy", "yz", "zx", "xz", "yx", "zy")
#: The zero twist of the planar curves' constant orientation, shared by every sample (read-only).
_ZERO = np.zeros(3)
_ZERO.setflags(write=False)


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
        self._e1, self._e2 = _plane_axes(plane)
        if not np.isfinite(radius) or radius <= 0.0:
            raise ValueError(f"radius must be finite and > 0, got {radius}")
        if not np.isfinite(angular_speed) or not np.isfinite(phase):
            raise ValueError("angular_speed and phase must be finite")
        self.radius = float(radius)
        self.center = _read_only(np.array(center, dtype=float))
        self._center, self._axes = _components(self.center, self._e1, self._e2)
        self.angular_speed = float(angular_speed)
        self.phase = float(phase)
        self.plane = plane
        self.rotation = rotation_with_z_along([0.0, 1.0, 0.0]) if rotation is None else np.array(rotation)

    def sample(self, t: float) -> PoseReference:
        # Per component in Python floats: the same operations in the same order as the vector
        # formula (so the same bits, signed zeros included) at a fraction of numpy's per-call cost.
        angle = self.angular_speed * t + self.phase
        cos, sin = float(np.cos(angle)), float(np.sin(angle))
        radius, speed = self.radius, self.radius * self.angular_speed
        acceleration = -speed * self.angular_speed
        radial = [cos * a + sin * b for a, b in self._axes]  # cos e_1 + sin e_2
        return PoseReference(
            position=np.array([c + radius * u for c, u in zip(self._center, radial, strict=True)]),
            rotation=self.rotation,
            linear_velocity=np.array([speed * (-sin * a + cos * b) for a, b in self._axes]),
            linear_acceleration=np.array([acceleration * u for u in radial]),
            angular_velocity=_ZERO,
            angular_acceleration=_ZERO,
        )

    def __repr__(self) -> str:
        return (
            f"Circle(radius={self.radius}, center={self.center.tolist()}, "
            f"angular_speed={self.angular_speed}, plane={self.plane!r})"
        )


class Lemniscate(Trajectory):
    """A lemniscate of Gerono (a figure eight) with constant orientation:

        s_d(t) = c + a sin(theta) e_1 + (a / 2) sin(2 theta) e_2,   theta = w t + phi,

    with e_1, e_2 the world axes named by `plane`. In the plane's coordinates (x, y) about c
    it is the quartic x^4 = a^2 (x^2 - y^2): two lobes of width a either side of c, height a/2,
    crossing at c (where it starts for phi = 0), one full figure every 2 pi / w seconds.
    The derivatives are exact:

        ds_d/dt = a w (cos(theta) e_1 + cos(2 theta) e_2)
        d2s_d/dt2 = -a w^2 (sin(theta) e_1 + 2 sin(2 theta) e_2)

    Args:
        center: c [m], the crossing point.
        size: a [m], > 0, the half-width.
        angular_speed: w [rad/s].
        plane: two distinct letters among x, y, z (default "xz", Example 2's plane).
        rotation: the constant R_d (default: z axis along world y, as Circle).
        phase: phi [rad].
    """

    def __init__(
        self,
        center: np.ndarray,
        size: float,
        angular_speed: float,
        plane: str = "xz",
        rotation: np.ndarray | None = None,
        phase: float = 0.0,
    ) -> None:
        self._e1, self._e2 = _plane_axes(plane)
        if not np.isfinite(size) or size <= 0.0:
            raise ValueError(f"size must be finite and > 0, got {size}")
        if not np.isfinite(angular_speed) or not np.isfinite(phase):
            raise ValueError("angular_speed and phase must be finite")
        self.center = _vector("center", center, 3)
        self._center, self._axes = _components(self.center, self._e1, self._e2)
        self.size = float(size)
        self.angular_speed = float(angular_speed)
        self.phase = float(phase)
        self.plane = plane
        self.rotation = rotation_with_z_along([0.0, 1.0, 0.0]) if rotation is None else _rotation("rotation", rotation)

    def sample(self, t: float) -> PoseReference:
        # Per component in Python floats, the vector formula's operations in its order (as Circle).
        angle = self.angular_speed * t + self.phase
        sin, cos = float(np.sin(angle)), float(np.cos(angle))
        sin2, cos2 = float(np.sin(2.0 * angle)), float(np.cos(2.0 * angle))
        a, w = self.size, self.angular_speed
        along_1, along_2 = a * sin, 0.5 * a * sin2
        speed, acceleration = a * w, -a * w * w
        return PoseReference(
            position=np.array(
                [c + along_1 * e1 + along_2 * e2 for c, (e1, e2) in zip(self._center, self._axes, strict=True)]
            ),
            rotation=self.rotation,
            linear_velocity=np.array([speed * (cos * e1 + cos2 * e2) for e1, e2 in self._axes]),
            linear_acceleration=np.array([acceleration * (sin * e1 + 2.0 * sin2 * e2) for e1, e2 in self._axes]),
            angular_velocity=_ZERO,
            angular_acceleration=_ZERO,
        )

    def __repr__(self) -> str:
        return (
            f"Lemniscate(center={self.center.tolist()}, size={self.size}, "
            f"angular_speed={self.angular_speed}, plane={self.plane!r})"
        )


def minimum_jerk(tau: float) -> tuple[float, float, float]:
    """The quintic time scaling s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, 1] with ds/dtau, d2s/dtau2.

    s goes from 0 to 1 with zero first and second derivatives at both ends; it minimizes the
    integral of the squared jerk (Flash and Hogan 1985). Over a segment of duration T, with
    tau = (t - t_0) / T: s'(t) = ds/dtau / T, s''(t) = d2s/dtau2 / T^2.
    """
    tau2 = tau * tau
    return (
        tau2 * tau * (10.0 - 15.0 * tau + 6.0 * tau2),
        30.0 * tau2 * (1.0 - 2.0 * tau + tau2),
        60.0 * tau * (1.0 - 3.0 * tau + 2.0 * tau2),
    )


class _Timing:
    """Strictly increasing waypoint times and the segment and quintic scaling at a time t."""

    def __init__(self, times: list[float]) -> None:
        if not times:
            raise ValueError("at least one waypoint is needed")
        for k, time in enumerate(times):
            if not np.isfinite(time):
                raise ValueError(f"waypoint {k}: the time must be finite, got {time}")
            if k and time <= times[k - 1]:
                raise ValueError(
                    f"waypoint times must be strictly increasing, got {time} at waypoint {k} after {times[k - 1]}"
                )
        self.times = times

    def locate(self, t: float) -> tuple[int, float, float, float] | int:
        """(k, s, s', s'') inside segment k = [t_k, t_{k+1}), or the index of the waypoint held
        (0 before the first time, the last one from the last time on)."""
        if not np.isfinite(t):
            raise ValueError(f"the sample time must be finite, got {t}")
        times = self.times
        k = bisect.bisect_right(times, t) - 1  # t = t_k starts segment k: tau = 0 hits waypoint k exactly
        if k < 0:
            return 0
        if k >= len(times) - 1:
            return len(times) - 1
        duration = times[k + 1] - times[k]
        s, ds, dds = minimum_jerk((t - times[k]) / duration)
        return k, s, ds / duration, dds / (duration * duration)


class Waypoints(Trajectory):
    """Poses at given times joined by minimum-jerk (quintic) segments, the last pose held after the end.

    Between waypoints (t_k, s_k, R_k) and (t_{k+1}, s_{k+1}, R_{k+1}), with s(t) the quintic
    time scaling of `minimum_jerk` over [t_k, t_{k+1}]:

        s_d(t) = (1 - s) s_k + s s_{k+1},              ds_d/dt = s' (s_{k+1} - s_k)
        R_d(t) = exp(s [phi_k]x) R_k,  phi_k = log(R_{k+1} R_k^T)   (slerp, world coordinates)
        omega_d(t) = s' phi_k,                         domega_d/dt = s'' phi_k

    so velocity, acceleration, twist and angular acceleration are zero at every waypoint and
    continuous everywhere. phi_k is the rotation of least angle (|phi_k| <= pi; at exactly pi
    either direction may be taken). Before the first time the first pose is held.

    Args:
        poses: (time [s], position [m] (3,), rotation (3, 3)) per waypoint, times strictly increasing.
    """

    def __init__(self, poses: list[tuple[float, np.ndarray, np.ndarray]]) -> None:
        parsed = []
        for k, waypoint in enumerate(poses):
            if len(waypoint) != 3:
                raise ValueError(f"waypoint {k} must be (time, position, rotation), got {len(waypoint)} items")
            time, position, rotation = waypoint
            parsed.append(
                (
                    float(time),
                    _vector(f"waypoint {k}: position", position, 3),
                    _rotation(f"waypoint {k}: rotation", rotation),
                )
            )
        self._timing = _Timing([time for time, _, _ in parsed])
        self._positions = [position for _, position, _ in parsed]
        self._rotations = [rotation for _, _, rotation in parsed]
        self._phis = [pin.log3(r1 @ r0.T) for r0, r1 in itertools.pairwise(self._rotations)]
        zero = _read_only(np.zeros(3))
        self._holds = [PoseReference(position, rotation, zero, zero, zero, zero) for _, position, rotation in parsed]

    @property
    def times(self) -> list[float]:
        return list(self._timing.times)

    def sample(self, t: float) -> PoseReference:
        located = self._timing.locate(t)
        if isinstance(located, int):
            return self._holds[located]
        k, s, ds, dds = located
        p0, p1, phi = self._positions[k], self._positions[k + 1], self._phis[k]
        delta = p1 - p0
        return PoseReference(
            position=(1.0 - s) * p0 + s * p1,
            rotation=pin.exp3(s * phi) @ self._rotations[k],
            linear_velocity=ds * delta,
            angular_velocity=ds * phi,
            linear_acceleration=dds * delta,
            angular_acceleration=dds * phi,
        )

    def __repr__(self) -> str:
        times = self._timing.times
        return f"Waypoints({len(times)} poses from t = {times[0]} s to {times[-1]} s)"


class JointTrajectory:
    """Joint configurations at given times joined by minimum-jerk (quintic) segments, the last one held:

        q_d(t) = (1 - s) q_k + s q_{k+1},  dq_d/dt = s' (q_{k+1} - q_k),  d2q_d/dt2 = s'' (q_{k+1} - q_k)

    on [t_k, t_{k+1}] with s(t) the quintic of `minimum_jerk`: zero velocity and acceleration
    at every waypoint. Before the first time the first configuration is held.

    Args:
        waypoints: (time [s], q (n,) [rad or m]) per waypoint, times strictly increasing, one n for all.
    """

    def __init__(self, waypoints: list[tuple[float, np.ndarray]]) -> None:
        parsed = []
        for k, waypoint in enumerate(waypoints):
            if len(waypoint) != 2:
                raise ValueError(f"waypoint {k} must be (time, q), got {len(waypoint)} items")
            time, q = waypoint
            size = len(parsed[0][1]) if parsed else None
            parsed.append((float(time), _vector(f"waypoint {k}: q", q, size)))
        self._timing = _Timing([time for time, _ in parsed])
        self._positions = [q for _, q in parsed]
        zero = _read_only(np.zeros(len(self._positions[0])))
        self._holds = [JointReference(q, zero, zero) for q in self._positions]

    @property
    def times(self) -> list[float]:
        return list(self._timing.times)

    @property
    def dimension(self) -> int:
        """n, the number of joints."""
        return len(self._positions[0])

    def sample(self, t: float) -> JointReference:
        """The joint reference at time t [s]."""
        located = self._timing.locate(t)
        if isinstance(located, int):
            return self._holds[located]
        k, s, ds, dds = located
        q0, q1 = self._positions[k], self._positions[k + 1]
        delta = q1 - q0
        return JointReference((1.0 - s) * q0 + s * q1, ds * delta, dds * delta)

    def __repr__(self) -> str:
        times = self._timing.times
        return f"JointTrajectory({len(times)} configurations of {self.dimension} joints, t = {times[0]}..{times[-1]} s)"


def _plane_axes(plane: str) -> tuple[np.ndarray, np.ndarray]:
    if plane not in PLANES:
        raise ValueError(f"plane must be one of {', '.join(PLANES)}, got '{plane}'")
    identity = np.eye(3)
    return identity["xyz".index(plane[0])], identity["xyz".index(plane[1])]


def _components(
    center: np.ndarray, e1: np.ndarray, e2: np.ndarray
) -> tuple[tuple[float, ...], tuple[tuple[float, float], ...]]:
    """c and the plane's axes as Python floats per world component: (c_i), ((e1_i, e2_i))."""
    return tuple(center.tolist()), tuple(zip(e1.tolist(), e2.tolist(), strict=True))


def _read_only(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)  # held samples are shared between calls
    return array


def _vector(name: str, value: np.ndarray, size: int | None) -> np.ndarray:
    array = np.array(value, dtype=float)
    if array.ndim != 1 or (size is not None and array.shape != (size,)):
        expected = "a vector" if size is None else f"shape ({size},)"
        raise ValueError(f"{name} must have {expected}, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array.tolist()}")
    return _read_only(array)


def _rotation(name: str, value: np.ndarray) -> np.ndarray:
    matrix = np.array(value, dtype=float)
    if matrix.shape != (3, 3):
        raise ValueError(f"{name} must be a 3 x 3 rotation matrix, got shape {matrix.shape}")
    if not np.all(np.isfinite(matrix)):
        raise ValueError(f"{name} must be finite")
    if np.max(np.abs(matrix.T @ matrix - np.eye(3))) > 1e-6 or np.linalg.det(matrix) < 0.0:
        raise ValueError(f"{name} must be a rotation (R^T R = I within 1e-6, det R = +1), got {matrix.tolist()}")
    return _read_only(matrix)
