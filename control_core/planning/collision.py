"""Collision checking of a robot against the world: pinocchio's geometry model with coal.

The robot's geometry is its URDF's <collision> elements (`pin.buildGeomFromUrdfString`,
COLLISION); the world's objects are added on the universe joint (control_core.world), and
every pair (robot body on a moving joint, world object) is a collision pair. Self-collision
is not checked.

The clearance of a configuration q [rad or m] is the smallest distance [m] over the pairs,

    c(q) = min_(a, o) dist(A_a(q), O_o)        (negative when they penetrate, coal's signed distance)

and q is free when c(q) >= margin. A straight motion keeps the margin along its whole length when
checked as `motion_is_free` does: a joint step dq moves every point of the robot by at most
sum_i R_i |dq_i| [m], R_i the sweep radius of joint i (the farthest any collision geometry
after joint i reaches from its origin; 1 for a prismatic joint), so a point whose clearance
exceeds the margin covers a stretch of the motion around it. The edge resolution h [rad or m]
says how close to the margin a checked point may come: it needs clearance >= margin +
edge_padding(h), edge_padding(h) = (h / 2) sum_i R_i, what the robot moves in a joint step of
h / 2; so no two checked points are more than h apart in any joint.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from control_core.model.robot_model import RobotModel
from control_core.world.description import World
from control_core.world.geometry import WORLD_PREFIX, add_world


class CollisionModelError(ValueError):
    """A robot or world that cannot be checked for collisions, with the reason."""


class CollisionChecker:
    """Clearance of one robot's collision geometry from one world's objects.

    Attributes:
        robot: the robot model; world: the objects.
        margin: the clearance [m] a configuration needs to be free (>= 0).
        geometry_model: the robot's collision geometry and the world's objects (pinocchio).
        sweep_radii: R_i (n,) [m per rad, or 1 for prismatic] of `edge_padding`.
    """

    def __init__(self, robot: RobotModel, world: World, margin: float = 0.0) -> None:
        if not (math.isfinite(margin) and margin >= 0.0):
            raise CollisionModelError(f"margin must be a finite distance >= 0 m, got {margin}")
        self.robot, self.world, self.margin = robot, world, float(margin)
        geometry_model = pin.buildGeomFromUrdfString(robot.model, robot.urdf, pin.GeometryType.COLLISION)
        robot_ids = [i for i, g in enumerate(geometry_model.geometryObjects) if g.parentJoint > 0]
        if not robot_ids:
            raise CollisionModelError(f"robot '{robot.name}' has no <collision> element on a moving link")
        self.sweep_radii = _sweep_radii(robot.model, geometry_model, robot_ids)
        world_ids = add_world(world, geometry_model)
        for robot_id in robot_ids:
            for world_id in world_ids:
                geometry_model.addCollisionPair(pin.CollisionPair(robot_id, world_id))
        self.geometry_model = geometry_model
        self._data = robot.model.createData()
        self._geometry_data = pin.GeometryData(geometry_model)
        self._security_margin = math.nan
        self.checks = 0  #: configurations checked so far (for benchmarks)

    def clearance(self, q: np.ndarray) -> float:
        """c(q) [m], the smallest robot-world distance at q (inf in an empty world)."""
        self.checks += 1
        if not self.geometry_model.collisionPairs:
            return math.inf
        pin.computeDistances(
            self.robot.model, self._data, self.geometry_model, self._geometry_data, np.asarray(q, float)
        )
        return min(result.min_distance for result in self._geometry_data.distanceResults)

    def closest_pair(self, q: np.ndarray) -> tuple[str, str, float]:
        """The robot geometry and world object nearest each other at q, and their distance [m]."""
        distance = self.clearance(q)
        if not math.isfinite(distance):
            return "", "", distance
        index = min(
            range(len(self._geometry_data.distanceResults)),
            key=lambda k: self._geometry_data.distanceResults[k].min_distance,
        )
        pair = self.geometry_model.collisionPairs[index]
        names = [self.geometry_model.geometryObjects[i].name for i in (pair.first, pair.second)]
        return names[0], names[1].removeprefix(WORLD_PREFIX), distance

    def is_free(self, q: np.ndarray, extra_clearance: float = 0.0) -> bool:
        """c(q) >= margin + extra_clearance: coal's collision test with that security margin
        (a pair closer than it collides), about 5 times faster than the distances."""
        self.checks += 1
        if not self.geometry_model.collisionPairs:
            return True
        required = self.margin + extra_clearance
        if required != self._security_margin:
            for request in self._geometry_data.collisionRequests:
                request.security_margin = required
            self._security_margin = required
        q = np.asarray(q, float)
        return not pin.computeCollisions(
            self.robot.model, self._data, self.geometry_model, self._geometry_data, q, True
        )

    def edge_padding(self, resolution: float) -> float:
        """(h / 2) sum_i R_i [m]: how far the robot moves between points checked h apart."""
        return 0.5 * resolution * float(self.sweep_radii.sum())

    def motion_is_free(self, q_a: np.ndarray, q_b: np.ndarray, resolution: float) -> bool:
        """The straight motion q(t) = q_a + t (q_b - q_a), t in [0, 1], keeps clearance >= margin:
        `first_collision_along` with K = sum_i R_i |q_b,i - q_a,i|."""
        q_a, delta = np.asarray(q_a, float), np.asarray(q_b, float) - np.asarray(q_a, float)
        speed = float(self.sweep_radii @ np.abs(delta))
        return self.first_collision_along(lambda t: q_a + t * delta, speed, resolution) is None

    def first_collision_along(
        self, motion: Callable[[float], np.ndarray], speed: float, resolution: float
    ) -> float | None:
        """The first t in [0, 1] at which the motion q(t) = motion(t) is refused, or None when it
        keeps clearance >= margin over the whole of [0, 1].

        `speed` is K >= sup_t sum_i R_i |dq_i/dt| [m per unit t]: no robot point moves faster, so
        a point with clearance c >= margin + edge_padding(h) keeps the margin for the next
        (c - margin) / K of t: the walk checks there next (adaptive steps, long far from the
        world, short near it, never shorter than h / 2 in any joint), and refuses the motion at
        the first point closer than margin + edge_padding(h); q(1) is checked last.
        """
        required = self.margin + self.edge_padding(resolution)
        t = 0.0
        while True:
            clearance = self.clearance(motion(t))
            if clearance < required:
                return t
            if t >= 1.0 or speed == 0.0:
                return None
            t = min(1.0, t + (clearance - self.margin) / speed)


def _sweep_radii(model: pin.Model, geometry_model: pin.GeometryModel, robot_ids: list[int]) -> np.ndarray:
    """R_i per joint: a bound on the distance from joint i's origin of every collision geometry
    it moves: the joint offsets down the chain, the geometry's placement and its AABB radius
    (prismatic joints in the chain add their largest |q|; a prismatic joint i itself has R_i = 1)."""
    radii = np.zeros(model.nq)
    for geometry_id in robot_ids:
        geometry = geometry_model.geometryObjects[geometry_id]
        shape = geometry.geometry
        shape.computeLocalAABB()
        centre = geometry.placement.act(np.asarray(shape.aabb_center, float))
        reach = float(np.linalg.norm(centre)) + float(shape.aabb_radius)
        joint = geometry.parentJoint
        while joint > 0:
            index = model.joints[joint].idx_q
            if model.joints[joint].shortname().startswith("JointModelP"):  # PX, PY, PZ, PrismaticUnaligned
                radii[index] = 1.0
                reach += max(abs(model.lowerPositionLimit[index]), abs(model.upperPositionLimit[index]))
            else:
                radii[index] = max(radii[index], reach)
            reach += float(np.linalg.norm(model.jointPlacements[joint].translation))
            joint = model.parents[joint]
    return radii
