"""A supervisor that stops the robot before a constraint the control law ignores is violated
(notes 000, "Analysis: Unconsidered Constraints").

The notes: the controller never considers that the robot must not collide with itself or
the environment, so "it is always important to have a supervisory algorithm that will, at
the very least, stop the robot before any important constraint (e.g., collision) is about
to be violated". `Supervisor.check(q, u)` predicts the next configuration q + u dt and the
monitored frames' positions there, and passes the command or replaces it with zero.

Constraints, each a clearance h(q) that must stay at or above a threshold:

    joint limits:  q_i - lower_i >= margin  and  upper_i - q_i >= margin;
    obstacles:     ||p_f(q) - c_o|| - rho_o - rho_f >= safety_distance

for every monitored frame f (origin p_f [m] in the world, radius rho_f [m] of a sphere
about it) and every obstacle sphere o (centre c_o [m], radius rho_o [m]).

The rule, per constraint, with q' = q + u dt:

    allowed  iff  h(q') >= threshold  or  h(q') >= h(q)

for all constraints; otherwise the command is zero. Outside the margins nothing changes;
a command that would cross into a margin is stopped while the robot is still outside it;
and a robot that is stopped at (or, after a disturbance, inside) a margin may take any
command that does not bring it closer to what it would violate, so it can always back
away, and moving along a boundary or with other joints is allowed. The rule is memoryless:
the verdict depends on (q, u) alone, so no latch needs clearing.

Limits of the check: one step is predicted, so dt must cover the robot's stopping time (the
control period for the ideal kinematic robot, qdot = u; more for a robot that brakes), and
it must see the command the robot will execute (after any velocity-limit scaling). Between
samples the frames move on short arcs: an obstacle thinner than a frame's step can be
crossed unseen. Self-collision and the links between monitored frames are not checked;
put frames (with radii) along the links to cover them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from control_core.model.robot_model import RobotModel


@dataclass(frozen=True)
class Sphere:
    """An obstacle: centre [m] in the world frame, radius [m] >= 0, and a name for the reasons."""

    center: tuple[float, float, float]
    radius: float
    name: str = ""

    def __post_init__(self) -> None:
        center = np.asarray(self.center, dtype=float)
        if center.shape != (3,) or not np.all(np.isfinite(center)):
            raise ValueError(f"an obstacle's center must be 3 finite numbers, got {self.center!r}")
        if not np.isfinite(self.radius) or self.radius < 0.0:
            raise ValueError(f"an obstacle's radius must be finite and >= 0, got {self.radius!r}")
        object.__setattr__(self, "center", tuple(float(c) for c in center))
        object.__setattr__(self, "radius", float(self.radius))


class Verdict(NamedTuple):
    """What the supervisor decided for one command.

    Attributes:
        allowed: the command passes unchanged.
        reason: '' when every constraint is clear; else one line per constraint involved,
            joined by '; ': 'stop: ...' for those that stopped the command, 'allowed: ...'
            for a command that backs away from (or keeps its distance to) a margin it is at.
        command: u when allowed, else zeros (n,).
    """

    allowed: bool
    reason: str
    command: np.ndarray


class Supervisor:
    """Stops the robot before a joint limit margin or an obstacle's safety distance is crossed.

    Args:
        robot: the model (joint names, limits, frames).
        limit_margin: [rad or m] >= 0, kept from each position limit.
        obstacles: spheres in the world frame.
        frames: the frames kept away from the obstacles, each a name or (name, radius [m]);
            default: the end effector with radius 0.
        safety_distance: [m] >= 0, the least clearance between a frame's sphere and an
            obstacle's.
        dt: the prediction horizon [s] > 0 of q' = q + u dt (see the module's note).

    Attributes:
        stop_count: commands replaced by zero.
    """

    def __init__(
        self,
        robot: RobotModel,
        limit_margin: float,
        obstacles: Sequence[Sphere] = (),
        frames: Sequence[str | tuple[str, float]] | None = None,
        safety_distance: float = 0.0,
        dt: float = 0.01,
    ) -> None:
        for name, value, least in (("limit_margin", limit_margin, 0.0), ("safety_distance", safety_distance, 0.0)):
            if not np.isfinite(value) or value < least:
                raise ValueError(f"{name} must be finite and >= {least}, got {value!r}")
        if not np.isfinite(dt) or dt <= 0.0:
            raise ValueError(f"dt must be finite and > 0, got {dt!r}")
        narrow = [robot.joint_names[i] for i in np.flatnonzero(robot.upper - robot.lower < 2.0 * limit_margin)]
        if narrow:
            raise ValueError(f"limit_margin {limit_margin} leaves no room between the limits of {narrow}")
        self.robot = robot
        self.limit_margin = float(limit_margin)
        self.safety_distance = float(safety_distance)
        self.dt = float(dt)
        self.obstacles = [o if isinstance(o, Sphere) else Sphere(*o) for o in obstacles]
        self._obstacle_names = [o.name or f"obstacle {i}" for i, o in enumerate(self.obstacles)]
        self._centers = np.array([o.center for o in self.obstacles]).reshape(-1, 3)
        self._radii = np.array([o.radius for o in self.obstacles])
        monitored = [robot.default_end_effector] if frames is None else list(frames)
        self.frames: list[tuple[str, float]] = []
        for entry in monitored:
            name, radius = (entry, 0.0) if isinstance(entry, str) else (entry[0], float(entry[1]))
            if not np.isfinite(radius) or radius < 0.0:
                raise ValueError(f"frame '{name}' radius must be finite and >= 0, got {radius!r}")
            self.frames.append((name, radius))
        self._frame_ids = [robot.frame_id(name) for name, _ in self.frames]
        self._frame_radii = np.array([radius for _, radius in self.frames])
        self._data = robot.model.createData()
        # Joint j + 1 of pinocchio's model moves q_j (one coordinate per joint: nq = nv).
        prismatic = [robot.model.joints[j + 1].shortname().startswith("JointModelP") for j in range(robot.nq)]
        self._units = ["m" if p else "rad" for p in prismatic]
        self.stop_count = 0

    # Clearances --------------------------------------------------------------------------
    def joint_clearances(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q - lower, upper - q) [rad or m], each (n,)."""
        return q - self.robot.lower, self.robot.upper - q

    def obstacle_clearances(self, q: np.ndarray) -> np.ndarray:
        """||p_f(q) - c_o|| - rho_o - rho_f [m], shape (frames, obstacles)."""
        if not self._frame_ids or not self.obstacles:
            return np.zeros((len(self._frame_ids), len(self.obstacles)))
        pin.framesForwardKinematics(self.robot.model, self._data, q)
        positions = np.array([self._data.oMf[i].translation for i in self._frame_ids])
        distances = np.linalg.norm(positions[:, None, :] - self._centers[None, :, :], axis=2)
        return distances - self._radii[None, :] - self._frame_radii[:, None]

    # The check ---------------------------------------------------------------------------
    def check(self, q: np.ndarray, u: np.ndarray) -> Verdict:
        """The verdict on the command u (n,) [rad/s or m/s] at the configuration q (n,)."""
        n = self.robot.nq
        q = np.asarray(q, dtype=float)
        u = np.asarray(u, dtype=float)
        if q.shape != (n,) or u.shape != (n,):
            raise ValueError(f"q and u must have shape ({n},), got {q.shape} and {u.shape}")
        if not np.all(np.isfinite(q)):
            raise ValueError(f"q must be finite, got {q.tolist()}")
        if not np.all(np.isfinite(u)):
            bad = [self.robot.joint_names[i] for i in np.flatnonzero(~np.isfinite(u))]
            return self._stop([f"stop: the command is not finite at {', '.join(bad)}"])
        q_next = q + u * self.dt
        stops: list[str] = []
        notes: list[str] = []

        # Joint limits: each side of each joint is its own constraint.
        margin = self.limit_margin
        lower_next, upper_next = self.joint_clearances(q_next)
        if np.any(lower_next < margin) or np.any(upper_next < margin):
            lower_now, upper_now = self.joint_clearances(q)
            for side, limits, clearance_next, clearance_now in (
                ("lower", self.robot.lower, lower_next, lower_now),
                ("upper", self.robot.upper, upper_next, upper_now),
            ):
                for i in np.flatnonzero(clearance_next < margin):
                    unit = self._units[i]
                    text = (
                        f"{self.robot.joint_names[i]} would be {clearance_next[i]:.4g} {unit} from its {side} limit "
                        f"{limits[i]:.4g} {unit} (margin {margin:g} {unit}; now {clearance_now[i]:.4g} {unit})"
                    )
                    _sort(text, clearance_next[i] >= clearance_now[i], stops, notes)

        # Obstacles.
        if self.obstacles and self._frame_ids:
            clearance_next = self.obstacle_clearances(q_next)
            close = np.argwhere(clearance_next < self.safety_distance)
            if close.size:
                clearance_now = self.obstacle_clearances(q)
                for f, o in close:
                    text = (
                        f"{self.frames[f][0]} would be {clearance_next[f, o]:.4g} m from {self._obstacle_names[o]} "
                        f"(safety distance {self.safety_distance:g} m; now {clearance_now[f, o]:.4g} m)"
                    )
                    _sort(text, clearance_next[f, o] >= clearance_now[f, o], stops, notes)

        if stops:
            return self._stop(stops + notes)
        return Verdict(True, "; ".join(notes), u.copy())

    def _stop(self, reasons: list[str]) -> Verdict:
        self.stop_count += 1
        return Verdict(False, "; ".join(reasons), np.zeros(self.robot.nq))

    def __repr__(self) -> str:
        return (
            f"Supervisor(robot={self.robot.name!r}, limit_margin={self.limit_margin}, "
            f"obstacles={self._obstacle_names}, frames={self.frames}, safety_distance={self.safety_distance}, "
            f"dt={self.dt})"
        )


def _sort(text: str, not_closer: bool, stops: list[str], notes: list[str]) -> None:
    """A constraint within its threshold at q': allowed if q' is not closer to it than q, else a stop."""
    if not_closer:
        notes.append("allowed: " + text)
    else:
        stops.append("stop: " + text)
