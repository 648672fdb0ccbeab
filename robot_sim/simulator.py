"""The simulated robot's core: state, command checks and integration, with no ROS.

The velocity interface is the notes' ideal lower-level controller (000): between two
cycles the joint velocity equals the last command, so q(t + dt) = q(t) + u dt.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinematic_control.robot_model import RobotModel
from kinematic_control.time import seconds


class CommandRejected(ValueError):
    """A command the robot refuses; the message is the one-line reason."""


@dataclass
class CommandCounters:
    """How many commands were taken, refused and clamped to the limits."""

    accepted: int = 0
    rejected: int = 0
    clamped: int = 0


def checked_vector(values: object, size: int, what: str) -> np.ndarray:
    """values as a float array of `size` finite numbers, or `CommandRejected` with the reason."""
    try:
        vector = np.asarray(values, dtype=float)
    except (TypeError, ValueError, OverflowError) as error:
        raise CommandRejected(f"{what} is not a list of numbers: {error}") from error
    if vector.ndim != 1 or vector.size != size:
        raise CommandRejected(f"{what} has {vector.size} values, the robot has {size} joints")
    if not np.all(np.isfinite(vector)):
        bad = [i for i, value in enumerate(vector) if not np.isfinite(value)]
        raise CommandRejected(f"{what} has non-finite values at joints {bad}")
    return vector


class SimulatedRobot:
    """A robot whose joint velocity follows the command exactly, integrated with step dt.

    Args:
        robot: the model (joint order and limits).
        dt: integration step [s], > 0.
        initial_positions: q(0); default the robot's own.
        enforce_limits: clamp commanded velocities to the velocity limits and positions to
            the position limits (a real robot's drives do); False gives the notes' ideal
            integrator, which UAIBot's examples assume.
    """

    def __init__(
        self,
        robot: RobotModel,
        dt: float,
        initial_positions: np.ndarray | None = None,
        enforce_limits: bool = True,
    ) -> None:
        if not np.isfinite(dt) or dt <= 0.0:
            raise ValueError(f"dt must be finite and > 0, got {dt}")
        self.robot = robot
        self.dt = float(dt)
        self.dt_ns = round(self.dt * 1e9)
        if self.dt_ns < 1:
            raise ValueError(f"dt must be at least 1 ns, got {dt}")
        self.enforce_limits = enforce_limits
        start = robot.initial_positions if initial_positions is None else initial_positions
        self.q = checked_vector(start, robot.nq, "initial_positions").copy()
        if enforce_limits and np.any((self.q < robot.lower) | (self.q > robot.upper)):
            raise ValueError(
                f"initial_positions {self.q.tolist()} are outside the joint limits "
                f"[{robot.lower.tolist()}, {robot.upper.tolist()}]"
            )
        self.velocity = np.zeros(robot.nq)
        self.steps = 0
        self.counters = CommandCounters()

    @property
    def time_ns(self) -> int:
        """Simulated time [ns] = steps dt, exact (what the stamps carry)."""
        return self.steps * self.dt_ns

    @property
    def time(self) -> float:
        """Simulated time [s], converted from `time_ns` as every stamp is."""
        return seconds(self.time_ns)

    def set_velocity_command(self, values: object) -> None:
        """Hold u = values from now on; a bad command raises `CommandRejected` and changes nothing."""
        try:
            command = checked_vector(values, self.robot.nq, "velocity command")
        except CommandRejected:
            self.counters.rejected += 1
            raise
        self.counters.accepted += 1
        if self.enforce_limits:
            limit = self.robot.velocity_limit
            if np.any(np.abs(command) > limit):
                self.counters.clamped += 1
                command = np.clip(command, -limit, limit)
        self.velocity = command

    def stop(self) -> None:
        """Zero velocity (the watchdog's action on the velocity interface)."""
        self.velocity = np.zeros(self.robot.nq)

    def step(self) -> None:
        """q <- q + u dt, then t <- t + dt."""
        q_next = self.q + self.velocity * self.dt
        if self.enforce_limits:
            q_next = np.clip(q_next, self.robot.lower, self.robot.upper)
        self.q = q_next
        self.steps += 1
