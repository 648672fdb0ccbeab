"""The 3D scene (graph_tools.views.scene) and bag_view: robot visuals at FK, target, paths, HTML."""

from __future__ import annotations

import base64
import re
import time

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from browser import orange_pixels, screenshot
from test_bag_and_plot import recorded_run  # noqa: F401 (the module fixture)
from test_plot_run import write_joint_states

from control_core.model import robots
from control_core.model.robot_model import RobotModel
from graph_tools.views import bag_view as bag_view_module
from graph_tools.views.bag_view import BagViewError, bag_view
from graph_tools.views.scene import (
    END_EFFECTOR_PATH,
    PATH_RESOLUTION,
    REFERENCE_PATH,
    TARGET,
    PathTrace,
    RecordedRun,
    RobotScene,
    export_run,
)

ROBOTS = robots.available()


def geometry_placements(robot: RobotModel, scene: RobotScene, q: np.ndarray) -> list[np.ndarray]:
    """oMg of every visual at q, by pinocchio directly."""
    data, geometry_data = robot.model.createData(), pin.GeometryData(scene.visual_model)
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, scene.visual_model, geometry_data)
    return [placement.homogeneous for placement in geometry_data.oMg]


def commands_of(html: str) -> list[dict]:
    """The meshcat commands an exported page runs, decoded."""
    blobs = re.findall(r'^"([A-Za-z0-9+/=]+)",?$', html, flags=re.MULTILINE)
    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in blobs]


def kr5_run(seconds: float = 2.0) -> tuple[RobotModel, RecordedRun]:
    robot = RobotModel.shipped("kuka_kr5")
    times = np.arange(0.0, seconds + 1e-9, 0.01)
    q = robot.initial_positions + np.outer(np.sin(np.pi * times / seconds), [0.8, -0.4, 0.3, 0.5, 0.6, 0.2])
    target_times = np.array([0.0, 1.0])
    rotations = np.array([np.eye(3), pin.utils.rotate("z", 0.5)])
    positions = np.array([[0.5, 0.1, 0.6], [0.5, 0.2, 0.6]])
    return robot, RecordedRun(times, q, target_times, rotations, positions)


@pytest.mark.parametrize("name", ROBOTS)
def test_every_moving_link_is_drawn_at_its_forward_kinematics(name):
    robot = RobotModel.shipped(name)
    scene = RobotScene(robot)
    assert len(scene.visual_paths) == scene.visual_model.ngeoms > 0
    undrawn = set(range(1, robot.model.njoints)) - {g.parentJoint for g in scene.visual_model.geometryObjects}
    assert not undrawn, f"{name}: links of joints {[robot.model.names[j] for j in undrawn]} have no visual"
    q = np.random.default_rng(1).uniform(robot.lower, robot.upper)
    scene.show(q)
    for path, expected in zip(scene.visual_paths, geometry_placements(robot, scene, q), strict=True):
        assert np.allclose(scene.recorder.transform(path), expected, atol=1e-12), path


def test_the_target_frame_and_the_paths():
    robot = RobotModel.shipped("kuka_kr5")
    scene = RobotScene(robot, path_capacity=3)
    target = f"meshcat/{TARGET}"
    assert not scene.recorder.has_object(f"{target}/x"), "no target before a reference"
    rotation = pin.utils.rotate("x", 0.3)
    scene.show_target(rotation, np.array([0.4, 0.0, 0.5]), trace=True)
    assert all(scene.recorder.has_object(f"{target}/{axis}") for axis in "xyz")
    assert np.allclose(scene.recorder.transform(target)[:3, :3], rotation)
    assert np.allclose(scene.recorder.transform(target)[:3, 3], [0.4, 0.0, 0.5])
    for k in range(5):
        q = robot.initial_positions + 0.1 * k
        position = scene.show(q, trace=True)
        scene.show(q, trace=True)  # the same point again: not added
    scene.draw_paths()
    assert scene.recorder.has_object(f"meshcat/{END_EFFECTOR_PATH}")
    assert not scene.recorder.has_object(f"meshcat/{REFERENCE_PATH}"), "one reference point is no line"
    assert len(scene.end_effector_path.points) == 3 and np.allclose(scene.end_effector_path.points[-1], position)


def test_a_path_trace_skips_points_closer_than_its_resolution():
    trace = PathTrace(capacity=10)
    assert trace.add(np.zeros(3)) and not trace.add(np.full(3, PATH_RESOLUTION / 10))
    assert trace.add(np.array([2 * PATH_RESOLUTION, 0, 0])) and trace.array().shape == (2, 3)


@pytest.mark.serial  # the export is judged in wall time (under 2 s)
def test_the_exported_html_is_self_contained_and_animates_the_run(tmp_path):
    robot, run = kr5_run()
    start = time.monotonic()
    output, frames = export_run(robot, run, tmp_path / "run.html", "a test run")
    seconds = time.monotonic() - start
    html = output.read_text()
    print(f"exported {len(run.times)} samples in {seconds:.3f} s: {len(html) / 1e6:.2f} MB")
    assert not re.search(r"<(script|link|img|iframe)[^>]*\b(src|href)\s*=", html, flags=re.IGNORECASE)
    assert set(re.findall(r"https?://[^\s\"'<>)]+", html)) <= {"http://www.w3.org/1999/xhtml"}
    assert "MeshCat.Viewer" in html and "<title>a test run</title>" in html
    commands = commands_of(html)
    assert commands[-1]["type"] == "set_animation", "the animation comes after the objects it moves"
    clips = {entry["path"]: entry["clip"] for entry in commands[-1]["animations"]}
    expected_frames = 61  # 2 s at 30 frames per second, both ends
    assert frames == expected_frames
    link_6 = clips["/meshcat/robot/visuals/link_6_0"]
    assert link_6["fps"] == 30 and {track["name"] for track in link_6["tracks"]} == {".position", ".quaternion"}
    assert all(len(track["keys"]) == expected_frames for track in link_6["tracks"])
    target = {track["name"]: track for track in clips["/meshcat/target"]["tracks"]}
    assert target[".position"]["keys"][0]["value"] == pytest.approx([0.5, 0.1, 0.6])
    assert target[".position"]["keys"][-1]["value"] == pytest.approx([0.5, 0.2, 0.6])
    drawn = {command["path"] for command in commands if command["type"] == "set_object"}
    assert {f"/meshcat/{END_EFFECTOR_PATH}", f"/meshcat/{REFERENCE_PATH}", "/meshcat/target/x"} <= drawn
    assert seconds < 2.0


def test_bag_view_writes_the_recorded_run(recorded_run, tmp_path, capsys):  # noqa: F811
    assert bag_view_module.main([str(recorded_run["bag"]), "--html", str(tmp_path / "run.html")]) == 0
    assert "wrote" in capsys.readouterr().out
    commands = commands_of((tmp_path / "run.html").read_text())
    clips = {entry["path"]: entry["clip"] for entry in commands[-1]["animations"]}
    robot = RobotModel(recorded_run["urdf"])
    scene = RobotScene(robot)
    # the last frame of link_6 is the recorded final q
    final = geometry_placements(robot, scene, recorded_run["q"])[scene.visual_model.getGeometryId("link_6_0")]
    position = {t["name"]: t for t in clips["/meshcat/robot/visuals/link_6_0"]["tracks"]}[".position"]
    assert np.allclose(position["keys"][-1]["value"], final[:3, 3], atol=1e-6)


def test_bag_view_refuses_a_bag_without_joint_states(tmp_path, capsys):
    assert bag_view_module.main([str(tmp_path / "missing"), "--html", str(tmp_path / "x.html")]) == 2
    assert "bag_view: error:" in capsys.readouterr().err
    with pytest.raises(BagViewError):
        bag_view(tmp_path / "missing", tmp_path / "x.html")


def test_chromium_draws_the_robot_of_the_exported_html(tmp_path):
    robot, run = kr5_run()
    page, _ = export_run(robot, run, tmp_path / "run.html", "robot")
    srdf = robots.urdf_path("kuka_kr5").with_suffix(".srdf")  # the same home q: the same camera
    bare = RobotModel(re.sub(r"<visual>.*?</visual>", "", robot.urdf, flags=re.DOTALL), srdf)
    empty, _ = export_run(bare, run, tmp_path / "empty.html", "no robot")
    start = time.monotonic()
    with_robot = screenshot(page.as_uri(), tmp_path / "robot.png")
    without = screenshot(empty.as_uri(), tmp_path / "empty.png")
    robot_count, empty_count = orange_pixels(with_robot), orange_pixels(without)
    print(f"orange pixels: {robot_count} with the robot, {empty_count} without; {time.monotonic() - start:.2f} s")
    assert robot_count > 2000, f"expected the KR5's orange in > 2000 pixels, saw {robot_count}"
    assert empty_count < 300, f"expected next to no orange without the robot, saw {empty_count}"
    assert np.mean(np.any(with_robot != without, axis=2)) > 0.005


def test_the_world_objects_are_drawn_at_their_poses() -> None:
    """Each object of kr5_table and a plane/sphere/cylinder world at its pose; a cylinder's axis along z."""
    from control_core.world.description import parse_world, shipped_world

    robot = RobotModel.shipped("kuka_kr5")
    table = shipped_world("kr5_table")
    scene = RobotScene(robot, world=table)
    for item in table.objects:
        path = f"meshcat/world/{item.name}"
        assert scene.recorder.has_object(path), path
        np.testing.assert_allclose(scene.recorder.transform(path)[:3, 3], item.position, atol=1e-12)
    shapes = parse_world(
        {
            "objects": [
                {"name": "floor", "shape": "plane", "pose": {"xyz": [0, 0, 0.1]}},
                {"name": "ball", "shape": "sphere", "radius": 0.1, "pose": {"xyz": [0.5, 0, 0.3]}},
                {"name": "post", "shape": "cylinder", "radius": 0.05, "length": 0.4, "pose": {"rpy": [0.3, 0, 0]}},
            ]
        }
    )
    scene = RobotScene(robot, world=shapes)
    floor = scene.recorder.transform("meshcat/world/floor")
    assert floor[2, 3] == pytest.approx(0.1 - 0.0005)  # its top face on the plane
    post = scene.recorder.transform("meshcat/world/post")
    rotation = pin.rpy.rpyToMatrix(0.3, 0.0, 0.0)
    np.testing.assert_allclose(post[:3, 1], rotation[:, 2], atol=1e-12)  # meshcat's cylinder axis (y) on z
    np.testing.assert_allclose(scene.recorder.transform("meshcat/world/ball")[:3, 3], [0.5, 0, 0.3], atol=1e-12)
    assert not RobotScene(robot).recorder.has_object("meshcat/world/table")


def test_bag_view_draws_the_acrobot_of_a_recorded_swing(tmp_path, capsys):
    """An acrobot_spong bag (joint_states only, no reference): the exported page's first and last frames
    put the links where pinocchio's forward kinematics of the first and last recorded q does."""
    robot = RobotModel.shipped("acrobot_spong")
    times = np.arange(1.0, 2.0 + 1e-9, 0.1)  # stamps from 1 s (a zero stamp reads as unstamped)
    q = np.column_stack([-np.pi / 2 + 1.5 * np.sin(3.0 * times), 2.0 * np.sin(5.0 * times)])
    bag = tmp_path / "acrobot_bag"
    write_joint_states(bag, times, q, names=robot.joint_names)
    assert bag_view_module.main([str(bag), "--robot", "acrobot_spong", "--html", str(tmp_path / "acrobot.html")]) == 0
    assert "wrote" in capsys.readouterr().out
    clips = {
        entry["path"]: entry["clip"] for entry in commands_of((tmp_path / "acrobot.html").read_text())[-1]["animations"]
    }
    scene = RobotScene(robot)
    for visual in ("link_1_0", "link_2_1"):  # the upper link and the tip's mass
        tracks = {t["name"]: t for t in clips[f"/meshcat/robot/visuals/{visual}"]["tracks"]}
        keys = tracks[".position"]["keys"]
        index = scene.visual_model.getGeometryId(visual)
        for key, q_k in ((keys[0], q[0]), (keys[-1], q[-1])):
            expected = geometry_placements(robot, scene, q_k)[index][:3, 3]
            assert np.allclose(key["value"], expected, atol=1e-6), f"{visual}: {key['value']} != {expected}"
    assert not np.allclose(keys[0]["value"], keys[-1]["value"], atol=0.1), "the tip did not move"
