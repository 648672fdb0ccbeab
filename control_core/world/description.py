"""The world description: static objects in the robot's base frame, read from a YAML file.

One description serves the sim's contact, the controller's supervision, the planner's
collision checks and the views (DESIGN.md). A file holds

    frame: base_link            # optional; the frame every pose is in (the robot's root link)
    objects:
      - name: table             # unique
        shape: box              # plane, box, sphere or cylinder
        size: [1.2, 0.6, 0.05]  # box: edge lengths x, y, z [m]
        # sphere: radius [m]; cylinder: radius and length [m] (axis along the object's z,
        # centred on its origin); plane: no size, the solid half-space z <= 0 of its frame
        pose: {xyz: [0.0, 0.65, 0.365], rpy: [0.0, 0.0, 0.0]}   # [m], [rad]; default identity
        stiffness: 1.0e4        # contact normal stiffness k [N/m], default 1e4
        damping: 1.0e2          # contact normal damping d [N s/m], default 1e2
        friction: 0.5           # Coulomb friction coefficient mu [-], default 0.5

rpy is roll, pitch, yaw about the fixed x, y, z axes, R = Rz(yaw) Ry(pitch) Rx(roll), as in
URDF. Any problem (a bad shape, a missing or non-positive size, a negative stiffness, an
unknown key, a repeated name) raises `WorldError` with one line that names the object.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from control_core.model import robots

DEFAULT_FRAME = "base_link"
#: Contact defaults: normal stiffness k [N/m], normal damping d [N s/m], friction mu [-].
DEFAULT_STIFFNESS = 1.0e4
DEFAULT_DAMPING = 1.0e2
DEFAULT_FRICTION = 0.5

#: The size keys each shape needs, with their meaning.
SHAPE_SIZES: dict[str, dict[str, str]] = {
    "plane": {},
    "box": {"size": "edge lengths [x, y, z] in m"},
    "sphere": {"radius": "radius in m"},
    "cylinder": {"radius": "radius in m", "length": "length along its z in m"},
}
OBJECT_KEYS = {"name", "shape", "pose", "stiffness", "damping", "friction", "size", "radius", "length"}
WORLD_KEYS = {"frame", "objects"}


class WorldError(ValueError):
    """A world description that cannot be used, with a one-line reason."""


@dataclass(frozen=True)
class Contact:
    """Contact parameters of an object: stiffness k [N/m], damping d [N s/m], friction mu [-]."""

    stiffness: float = DEFAULT_STIFFNESS
    damping: float = DEFAULT_DAMPING
    friction: float = DEFAULT_FRICTION


@dataclass(frozen=True, eq=False)
class WorldObject:
    """One static object.

    Attributes:
        name: unique within its world.
        shape: 'plane', 'box', 'sphere' or 'cylinder'.
        dimensions: the shape's size keys and values [m] (box: size (3,); sphere: radius;
            cylinder: radius, length; plane: none).
        rotation: R (3, 3) of the object's frame in the world frame.
        position: origin (3,) of the object's frame in the world frame [m].
        contact: its contact parameters.
    """

    name: str
    shape: str
    dimensions: Mapping[str, float | tuple[float, ...]]
    rotation: np.ndarray
    position: np.ndarray
    contact: Contact = field(default_factory=Contact)

    def __repr__(self) -> str:
        sizes = ", ".join(f"{key}={value}" for key, value in self.dimensions.items())
        return f"WorldObject({self.name!r}, {self.shape}({sizes}), at {self.position.tolist()})"


@dataclass(frozen=True)
class World:
    """Static objects, every pose in `frame` (the robot's root link)."""

    objects: tuple[WorldObject, ...] = ()
    frame: str = DEFAULT_FRAME

    def object(self, name: str) -> WorldObject:
        """The object of that name; `WorldError` lists the names there are."""
        for candidate in self.objects:
            if candidate.name == name:
                return candidate
        raise WorldError(f"the world has no object '{name}'; it has {', '.join(o.name for o in self.objects)}")


def rotation_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), URDF's convention."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _number(value: object, what: str, *, positive: bool = False, non_negative: bool = False) -> float:
    if isinstance(value, str):  # YAML 1.1 reads 1.0e4 (no sign in the exponent) as a string
        with contextlib.suppress(ValueError):
            value = float(value)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise WorldError(f"{what} must be a finite number, got {value!r}")
    if positive and value <= 0.0:
        raise WorldError(f"{what} must be > 0, got {value}")
    if non_negative and value < 0.0:
        raise WorldError(f"{what} must be >= 0, got {value}")
    return float(value)


def _vector(value: object, what: str, *, positive: bool = False) -> tuple[float, ...]:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise WorldError(f"{what} must be a list of 3 numbers, got {value!r}")
    return tuple(_number(v, what, positive=positive) for v in value)


def _pose(value: object, what: str) -> tuple[np.ndarray, np.ndarray]:
    if value is None:
        return np.eye(3), np.zeros(3)
    if not isinstance(value, dict) or set(value) - {"xyz", "rpy"}:
        raise WorldError(f"{what} pose must be a mapping with keys xyz and rpy, got {value!r}")
    position = np.array(_vector(value.get("xyz", [0.0, 0.0, 0.0]), f"{what} pose xyz"))
    rotation = rotation_from_rpy(*_vector(value.get("rpy", [0.0, 0.0, 0.0]), f"{what} pose rpy"))
    return rotation, position


def parse_object(entry: object, index: int) -> WorldObject:
    """One entry of `objects`; `WorldError` names the object (or its index) and the problem."""
    if not isinstance(entry, dict):
        raise WorldError(f"object {index} must be a mapping, got {entry!r}")
    name = entry.get("name")
    if not isinstance(name, str) or not name:
        raise WorldError(f"object {index} needs a non-empty string 'name', got {name!r}")
    what = f"object '{name}'"
    unknown = sorted(set(entry) - OBJECT_KEYS)
    if unknown:
        raise WorldError(f"{what}: unknown key(s) {', '.join(unknown)}; the keys are {', '.join(sorted(OBJECT_KEYS))}")
    shape = entry.get("shape")
    if shape not in SHAPE_SIZES:
        raise WorldError(f"{what}: shape must be one of {', '.join(SHAPE_SIZES)}, got {shape!r}")
    needed = SHAPE_SIZES[shape]
    extra = sorted(key for key in ("size", "radius", "length") if key in entry and key not in needed)
    if extra:
        raise WorldError(f"{what}: a {shape} takes no {', '.join(extra)}")
    dimensions: dict[str, float | tuple[float, ...]] = {}
    for key, meaning in needed.items():
        if key not in entry:
            raise WorldError(f"{what}: a {shape} needs '{key}' ({meaning})")
        label = f"{what} {key}"
        dimensions[key] = (
            _vector(entry[key], label, positive=True) if key == "size" else _number(entry[key], label, positive=True)
        )
    rotation, position = _pose(entry.get("pose"), what)
    contact = Contact(
        stiffness=_number(entry.get("stiffness", DEFAULT_STIFFNESS), f"{what} stiffness [N/m]", non_negative=True),
        damping=_number(entry.get("damping", DEFAULT_DAMPING), f"{what} damping [N s/m]", non_negative=True),
        friction=_number(entry.get("friction", DEFAULT_FRICTION), f"{what} friction", non_negative=True),
    )
    return WorldObject(name, shape, dimensions, rotation, position, contact)


def parse_world(content: object) -> World:
    """A `World` from the YAML document's content (a mapping; None is the empty world)."""
    if content is None:
        return World()
    if not isinstance(content, dict):
        raise WorldError(
            f"a world description must be a mapping with keys frame, objects, got {type(content).__name__}"
        )
    unknown = sorted(set(content) - WORLD_KEYS)
    if unknown:
        raise WorldError(f"unknown key(s) {', '.join(unknown)} in the world description; the keys are frame, objects")
    frame = content.get("frame", DEFAULT_FRAME)
    if not isinstance(frame, str) or not frame:
        raise WorldError(f"frame must be a frame name, got {frame!r}")
    entries = content.get("objects") or []
    if not isinstance(entries, list):
        raise WorldError(f"objects must be a list, got {type(entries).__name__}")
    objects = tuple(parse_object(entry, index) for index, entry in enumerate(entries))
    names = [o.name for o in objects]
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise WorldError(f"object name(s) {', '.join(repeated)} appear more than once")
    return World(objects, frame)


def load_world(path: str | Path) -> World:
    """Read and check a world file; `WorldError` names the file and the problem in one line."""
    path = Path(path)
    try:
        content = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        reason = " ".join(str(error).split())
        raise WorldError(f"cannot read world file '{path}': {reason}") from error
    try:
        return parse_world(content)
    except WorldError as error:
        raise WorldError(f"world file '{path}': {error}") from error


def worlds_directory() -> Path:
    """config/worlds of this install."""
    return robots.share_directory() / "config" / "worlds"


def shipped_world(name: str) -> World:
    """A world of config/worlds by name (e.g. 'kr5_table'); `WorldError` lists the names there are."""
    path = worlds_directory() / f"{name}.yaml"
    if not path.is_file():
        available = ", ".join(sorted(p.stem for p in worlds_directory().glob("*.yaml")))
        raise WorldError(f"no shipped world '{name}'; the shipped worlds are {available}")
    return load_world(path)


def world_named(name_or_path: str) -> World:
    """A shipped world by name (e.g. 'kr5_table'), or a world file by path (a name ending in .yaml or
    .yml, or containing a '/'); '' is the empty world. `WorldError` in one line."""
    if not name_or_path:
        return World()
    if Path(name_or_path).suffix in (".yaml", ".yml") or "/" in name_or_path:
        return load_world(name_or_path)
    return shipped_world(name_or_path)
