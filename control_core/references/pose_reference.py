"""A sample of a desired end-effector pose and its time derivatives.

The reference streams (task_publishers) produce these, the `reference` topic carries them
and the tasks (kinematic_controller) read them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

_ZERO3 = np.zeros(3)


@dataclass(frozen=True)
class PoseReference:
    """The desired pose H_d(t) = [R_d s_d; 0 1] with its twist and acceleration at one time.

    Attributes:
        position: s_d [m], world coordinates.
        rotation: R_d = [x_d y_d z_d], the desired axes as columns.
        linear_velocity: ds_d/dt [m/s].
        angular_velocity: omega_d [rad/s], world coordinates, so that dx_d/dt = omega_d x x_d.
        linear_acceleration, angular_acceleration: d2s_d/dt2 [m/s^2], domega_d/dt [rad/s^2].
    """

    position: np.ndarray
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    linear_velocity: np.ndarray = field(default_factory=lambda: _ZERO3.copy())
    angular_velocity: np.ndarray = field(default_factory=lambda: _ZERO3.copy())
    linear_acceleration: np.ndarray = field(default_factory=lambda: _ZERO3.copy())
    angular_acceleration: np.ndarray = field(default_factory=lambda: _ZERO3.copy())

    def homogeneous(self) -> np.ndarray:
        """H_d as a 4 x 4 matrix."""
        matrix = np.eye(4)
        matrix[:3, :3] = self.rotation
        matrix[:3, 3] = self.position
        return matrix
