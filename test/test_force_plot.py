"""plot_run's force figure and bag_view's force arrow: the data they draw is the recorded wrench,
rotated into the base frame by pinocchio's own forward kinematics of the recorded joint_states."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from rosbags.rosbag2 import Writer
from rosbags.typesys import Stores, get_typestore
from test_scene import commands_of

from control_core.model.robot_model import RobotModel
from graph_tools.plots.figures import figure_paths
from graph_tools.plots.plot_run import plot_run
from graph_tools.plots.run_data import forces, read_bag
from graph_tools.recording.parameters import DEFAULT_TOPICS
from graph_tools.views import bag_view as bag_view_module
from graph_tools.views.scene import FORCE

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
T = TYPESTORE.types
JOINT_STATE, WRENCH, STRING = "sensor_msgs/msg/JointState", "geometry_msgs/msg/WrenchStamped", "std_msgs/msg/String"
DT_NS = 7_000_000  # no frame of bag_view's 30 per second falls on a sample
SAMPLES = 20


def header(ns: int, frame: str = ""):
    stamp = T["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)


def wrench(ns: int, frame: str, values: np.ndarray):
    vector = T["geometry_msgs/msg/Vector3"]
    body = T["geometry_msgs/msg/Wrench"](force=vector(*values[:3]), torque=vector(*values[3:]))
    return T[WRENCH](header=header(ns, frame), wrench=body)


def write_press(path, robot: RobotModel) -> dict:
    """A KR5 run written directly: joint_states moving, the sensor's wrench (tool0) stamped like
    each state, and two references (base_link, then tool0's axes)."""
    rng = np.random.default_rng(3)
    q = robot.initial_positions + 0.3 * np.sin(np.linspace(0, 2, SAMPLES))[:, None] * np.linspace(1, 0.5, robot.nq)
    measured = rng.normal(scale=5.0, size=(SAMPLES, 6))
    references = [(2, "base_link", np.array([0, 0, 10.0, 0, 0, 0])), (12, "tool0", np.array([1.0, -2, 3, 0, 0, 0]))]
    with Writer(path, version=8) as writer:
        description = writer.add_connection("/robot_description", STRING, typestore=TYPESTORE)
        states = writer.add_connection("/joint_states", JOINT_STATE, typestore=TYPESTORE)
        sensor = writer.add_connection("/wrench", WRENCH, typestore=TYPESTORE)
        reference = writer.add_connection("/wrench_reference", WRENCH, typestore=TYPESTORE)
        writer.write(description, 1, TYPESTORE.serialize_cdr(T[STRING](data=robot.urdf), STRING))
        for k in range(SAMPLES):
            ns = 1_000_000_000 + k * DT_NS
            writer.write(sensor, ns, TYPESTORE.serialize_cdr(wrench(ns, "tool0", measured[k]), WRENCH))
            state = T[JOINT_STATE](
                header=header(ns),
                name=list(robot.joint_names),
                position=q[k].astype(np.float64),
                velocity=np.zeros(0),
                effort=np.zeros(0),
            )
            writer.write(states, ns + 1, TYPESTORE.serialize_cdr(state, JOINT_STATE))
            for at, frame, values in references:
                if at == k:
                    writer.write(reference, ns + 2, TYPESTORE.serialize_cdr(wrench(0, frame, values), WRENCH))
    return {"q": q, "measured": measured, "references": references}


def rotation(robot: RobotModel, q: np.ndarray, frame: str) -> np.ndarray:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.model.getFrameId(frame)].rotation.copy()


def test_bag_record_records_the_wrenches_by_default():
    assert {"wrench", "wrench_reference", "external_wrench"} <= set(DEFAULT_TOPICS)


def test_plot_run_draws_the_recorded_forces_in_the_base_frame(tmp_path):
    robot = RobotModel.shipped("kuka_kr5")
    bag = tmp_path / "bag"
    written = write_press(bag, robot)
    notes: list[str] = []
    force = forces(read_bag(bag), robot, notes)
    assert notes == [] and force.frame == "base_link"
    expected = np.array(
        [rotation(robot, q, "tool0") @ f[:3] for q, f in zip(written["q"], written["measured"], strict=True)]
    )
    assert np.allclose(force.measured, expected, rtol=0, atol=1e-12)
    # timed from the first joint_states, received 1 ns after the first reading
    assert np.allclose(force.times, (np.arange(SAMPLES) * DT_NS - 1) * 1e-9, atol=1e-12)
    (_, _, base), (late, _, in_tool) = written["references"]
    assert np.allclose(force.reference[0], base[:3], atol=1e-12)  # base_link: as recorded
    # tool0's axes at the last joint_states received before it (the one of its step)
    assert np.allclose(force.reference[1], rotation(robot, written["q"][late], "tool0") @ in_tool[:3], atol=1e-12)
    summary = plot_run(bag, tmp_path / "run.png")
    assert figure_paths(tmp_path / "run.png")["force"] in summary.figures


def test_without_a_urdf_the_forces_are_drawn_in_the_sensor_frame(tmp_path):
    robot = RobotModel.shipped("kuka_kr5")
    bag = tmp_path / "bag"
    written = write_press(bag, robot)
    run = read_bag(bag)
    notes: list[str] = []
    force = forces(run, None, notes)
    assert force.frame == "tool0" and np.array_equal(force.measured, written["measured"][:, :3])
    assert force.reference is None
    assert notes == ["wrench_reference in the base frame (no robot_description or joint_states to express it)"]


def test_bag_view_animates_the_measured_force_as_an_arrow(tmp_path, capsys):
    robot = RobotModel.shipped("kuka_kr5")
    bag = tmp_path / "bag"
    written = write_press(bag, robot)
    scale = 0.02
    assert bag_view_module.main([str(bag), "--html", str(tmp_path / "run.html"), "--force-scale", str(scale)]) == 0
    commands = commands_of((tmp_path / "run.html").read_text())
    assert any(c["type"] == "set_object" and c["path"] == f"/meshcat/{FORCE}" for c in commands)
    clips = {entry["path"]: entry["clip"] for entry in commands[-1]["animations"]}
    tracks = {track["name"]: track["keys"] for track in clips[f"/meshcat/{FORCE}"]["tracks"]}
    assert set(tracks) == {".position", ".quaternion", ".scale"}
    frames = len(tracks[".position"])
    assert frames == 4  # 0.133 s of stamps at 30 frames per second, both ends
    data = robot.model.createData()
    for frame in range(frames):
        sample = int(np.floor(frame / 30 / (DT_NS * 1e-9) + 1e-9))  # the reading at or before the frame
        pin.framesForwardKinematics(robot.model, data, written["q"][sample])
        tool = data.oMf[robot.model.getFrameId("tool0")]
        force = tool.rotation @ written["measured"][sample, :3]
        length = scale * np.linalg.norm(force)
        direction = force / np.linalg.norm(force)
        assert np.allclose(tracks[".position"][frame]["value"], tool.translation + 0.5 * length * direction, atol=1e-9)
        assert np.allclose(tracks[".scale"][frame]["value"], [1.0, length, 1.0], atol=1e-12)
        x, y, z, w = tracks[".quaternion"][frame]["value"]
        assert np.allclose(pin.Quaternion(w, x, y, z).matrix()[:, 1], direction, atol=1e-9)  # the cylinder's axis
