"""A sample of a desired joint configuration and its time derivatives.

The joint-space reference streams (control_core.references.trajectories.JointTrajectory) produce
these and the joint task (control_core.tasks.JointTask) reads them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class JointReference:
    """q_d(t) with its first two time derivatives at one time, in the robot's joint order.

    Attributes:
        positions: q_d [rad or m], shape (n,).
        velocities: dq_d/dt [rad/s or m/s], shape (n,).
        accelerations: d2q_d/dt2 [rad/s^2 or m/s^2], shape (n,).
    """

    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray

    def __post_init__(self) -> None:
        shapes = {name: np.shape(getattr(self, name)) for name in ("positions", "velocities", "accelerations")}
        if len(set(shapes.values())) != 1 or len(shapes["positions"]) != 1:
            raise ValueError(f"positions, velocities and accelerations must be vectors of one length, got {shapes}")
