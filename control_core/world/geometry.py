"""The world's objects as coal collision geometry, in a pinocchio geometry model.

Each object becomes a `pin.GeometryObject` fixed to the universe (joint 0) at its pose:
box -> coal.Box(x, y, z), sphere -> coal.Sphere(r), cylinder -> coal.Cylinder(r, length)
(axis along its z, centred), plane -> coal.Halfspace(n = z, d = 0): the solid side z <= 0
of the object's frame, so a floor or a table top is a plane whose z points up.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin

from control_core.world.description import World, WorldObject

#: Prefix of the world's geometry objects in a geometry model, so they are told from the robot's.
WORLD_PREFIX = "world/"


def coal_geometry(item: WorldObject) -> coal.CollisionGeometry:
    """The coal shape of one object, in its own frame."""
    size = item.dimensions
    if item.shape == "box":
        return coal.Box(*size["size"])
    if item.shape == "sphere":
        return coal.Sphere(size["radius"])
    if item.shape == "cylinder":
        return coal.Cylinder(size["radius"], size["length"])
    if item.shape == "plane":
        return coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)
    raise ValueError(f"object '{item.name}': no coal shape for '{item.shape}'")


def placement(item: WorldObject) -> pin.SE3:
    """The object's pose in the world frame."""
    return pin.SE3(np.array(item.rotation), np.array(item.position))


def add_world(world: World, geometry_model: pin.GeometryModel) -> list[int]:
    """Add every object of `world` to `geometry_model` on the universe; their geometry ids."""
    ids = []
    for item in world.objects:
        geometry = pin.GeometryObject(WORLD_PREFIX + item.name, 0, placement(item), coal_geometry(item))
        geometry.parentFrame = 0
        ids.append(geometry_model.addGeometryObject(geometry))
    return ids


def contains(item: WorldObject, points: np.ndarray) -> np.ndarray:
    """Whether each point (..., 3) [m, world frame] lies inside the object (its boundary included)."""
    local = (np.asarray(points, float) - item.position) @ item.rotation  # R^T (p - c), row-wise
    size = item.dimensions
    if item.shape == "box":
        return np.all(np.abs(local) <= 0.5 * np.asarray(size["size"]), axis=-1)
    if item.shape == "sphere":
        return np.linalg.norm(local, axis=-1) <= size["radius"]
    if item.shape == "cylinder":
        radial = np.linalg.norm(local[..., :2], axis=-1)
        return (radial <= size["radius"]) & (np.abs(local[..., 2]) <= 0.5 * size["length"])
    if item.shape == "plane":
        return local[..., 2] <= 0.0
    raise ValueError(f"object '{item.name}': no inside test for '{item.shape}'")
