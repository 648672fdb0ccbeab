"""The world description: shipped files load, bad files are refused in one line, coal shapes
have the sizes and poses the file gives (checked by closed-form distances to a probe point)."""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin
import pytest
import yaml

from control_core.world.description import (
    DEFAULT_DAMPING,
    DEFAULT_FRICTION,
    DEFAULT_STIFFNESS,
    WorldError,
    load_world,
    parse_world,
    rotation_from_rpy,
    shipped_world,
    worlds_directory,
)
from control_core.world.geometry import coal_geometry, contains, placement

SHIPPED = ["two_link_notes", "two_link_notes_r04", "kr5_table", "kr5_hole", "wall"]


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_worlds_load(name):
    world = shipped_world(name)
    assert world.frame == "base_link" and world.objects


def test_the_notes_obstacle_is_a_cylinder_normal_to_the_two_link_plane():
    for name, radius in (("two_link_notes", 0.5), ("two_link_notes_r04", 0.4)):
        obstacle = shipped_world(name).object("notes_obstacle")
        assert obstacle.shape == "cylinder" and obstacle.dimensions["radius"] == radius
        # the notes' (-1, 1) is base_link's (x, z) = (-1, 1); the arm moves in y = 0, normal y
        assert obstacle.position == pytest.approx([-1.0, 0.0, 1.0])
        assert abs(obstacle.rotation[:, 2] @ [0.0, 1.0, 0.0]) == pytest.approx(1.0)


def test_defaults_are_the_stated_contact_values():
    item = parse_world({"objects": [{"name": "ball", "shape": "sphere", "radius": 0.1}]}).objects[0]
    assert (
        (item.contact.stiffness, item.contact.damping, item.contact.friction)
        == (
            DEFAULT_STIFFNESS,
            DEFAULT_DAMPING,
            DEFAULT_FRICTION,
        )
        == (1.0e4, 1.0e2, 0.5)
    )
    assert np.array_equal(item.rotation, np.eye(3)) and np.array_equal(item.position, np.zeros(3))


def test_rpy_is_urdf_fixed_axis_roll_pitch_yaw():
    roll, pitch, yaw = 0.3, -0.7, 1.9
    expected = pin.rpy.rpyToMatrix(roll, pitch, yaw)  # pinocchio's URDF convention
    assert np.allclose(rotation_from_rpy(roll, pitch, yaw), expected, atol=1e-14)


BAD = [
    ({"objects": [{"name": "a", "shape": "cone", "radius": 1.0}]}, "shape must be one of"),
    ({"objects": [{"name": "a", "shape": "box"}]}, "a box needs 'size'"),
    ({"objects": [{"name": "a", "shape": "cylinder", "radius": 0.1}]}, "needs 'length'"),
    ({"objects": [{"name": "a", "shape": "sphere", "radius": -0.1}]}, "radius must be > 0"),
    ({"objects": [{"name": "a", "shape": "sphere", "radius": 0.1, "stiffness": -5.0}]}, "stiffness [N/m] must be >= 0"),
    ({"objects": [{"name": "a", "shape": "sphere", "radius": 0.1, "colour": "red"}]}, "unknown key(s) colour"),
    ({"objects": [{"name": "a", "shape": "plane", "size": [1, 1, 1]}]}, "a plane takes no size"),
    ({"objects": [{"name": "a", "shape": "box", "size": [1, 1]}]}, "size must be a list of 3 numbers"),
    ({"objects": [{"name": "a", "shape": "sphere", "radius": float("nan")}]}, "must be a finite number"),
    ({"objects": [{"name": "a", "shape": "sphere", "radius": 0.1, "pose": {"xyz": [0, 0]}}]}, "pose xyz must be"),
    ({"objects": [{"name": "a", "shape": "plane"}, {"name": "a", "shape": "plane"}]}, "appear more than once"),
    ({"objects": [{"shape": "plane"}]}, "needs a non-empty string 'name'"),
    ({"obstacles": []}, "unknown key(s) obstacles"),
]


@pytest.mark.parametrize(("content", "reason"), BAD, ids=[reason for _, reason in BAD])
def test_bad_descriptions_are_refused_in_one_line(content, reason):
    with pytest.raises(WorldError) as raised:
        parse_world(content)
    message = str(raised.value)
    assert reason in message and "\n" not in message, message


def test_a_bad_file_is_refused_naming_the_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"objects": [{"name": "t", "shape": "box", "size": [1, 1, -1]}]}))
    with pytest.raises(WorldError, match=r"world file '.*bad.yaml': object 't' size must be > 0"):
        load_world(path)
    path.write_text("objects: [unclosed")
    with pytest.raises(WorldError, match="cannot read world file") as raised:
        load_world(path)
    assert "\n" not in str(raised.value)


def test_unknown_shipped_world_lists_the_shipped_ones():
    with pytest.raises(WorldError, match="kr5_table"):
        shipped_world("moon")
    assert {p.stem for p in worlds_directory().glob("*.yaml")} == set(SHIPPED)


def _distance_to(shape: coal.CollisionGeometry, pose: pin.SE3, point: np.ndarray) -> float:
    probe = coal.Sphere(1e-9)
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    coal.distance(
        shape,
        coal.Transform3s(pose.rotation, pose.translation),
        probe,
        coal.Transform3s(np.eye(3), point),
        request,
        result,
    )
    return result.min_distance


def test_coal_shapes_have_the_described_size_and_pose():
    world = parse_world(
        {
            "objects": [
                {
                    "name": "box",
                    "shape": "box",
                    "size": [0.4, 0.2, 0.1],
                    "pose": {"xyz": [1, 2, 3], "rpy": [0, 0, math.pi / 2]},
                },
                {"name": "ball", "shape": "sphere", "radius": 0.3, "pose": {"xyz": [0, 0, 1]}},
                {
                    "name": "rod",
                    "shape": "cylinder",
                    "radius": 0.1,
                    "length": 2.0,
                    "pose": {"rpy": [math.pi / 2, 0, 0]},
                },
                {"name": "floor", "shape": "plane", "pose": {"xyz": [0, 0, -0.5]}},
            ]
        }
    )
    box, ball, rod, floor = world.objects
    # box turned by 90 deg about z: its 0.4 m edge lies along y; a point 1 m beyond it along y
    assert _distance_to(coal_geometry(box), placement(box), np.array([1.0, 2.0 + 0.2 + 1.0, 3.0])) == pytest.approx(
        1.0, abs=1e-6
    )
    assert _distance_to(coal_geometry(ball), placement(ball), np.array([0.0, 2.0, 1.0])) == pytest.approx(1.7, abs=1e-6)
    # the rod's axis is along y after rpy (pi/2, 0, 0): 1.5 m from the axis at y = 0.5
    assert _distance_to(coal_geometry(rod), placement(rod), np.array([1.5, 0.5, 0.0])) == pytest.approx(1.4, abs=1e-6)
    assert _distance_to(coal_geometry(floor), placement(floor), np.array([3.0, -2.0, 0.25])) == pytest.approx(
        0.75, abs=1e-6
    )


def test_contains_agrees_with_coal_distances():
    world = shipped_world("kr5_table")
    rng = np.random.default_rng(5)
    points = rng.uniform([-0.7, 0.3, 0.2], [0.7, 1.1, 0.8], (400, 3))
    for item in world.objects:
        inside = contains(item, points)
        distances = np.array([_distance_to(coal_geometry(item), placement(item), p) for p in points])
        assert inside.any() and not inside.all()
        assert np.array_equal(inside, distances <= 1e-9), item.name
