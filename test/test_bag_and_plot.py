"""bag_record records the lockstep graph exactly; plot_run draws and summarizes the bag; the demo runs."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from graph import Graph
from rclpy.qos import DurabilityPolicy, QoSProfile
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from std_msgs.msg import String

from graph_tools.examples import EXAMPLES, run_in_core, settle_time
from graph_tools.plots import plot_run as plot_run_module
from graph_tools.plots.plot_run import plot_run
from graph_tools.recording.bag_record import BagRecorder
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from task_publishers.constant_pose import ConstantPosePublisherNode

EXAMPLE = EXAMPLES["example1_linear"]  # 600 cycles of 0.01 s
POSE_COMPONENTS = "position_x,position_y,position_z,axis_x,axis_y,axis_z"
REPO = Path(__file__).resolve().parents[1]


def read_bag(path: Path) -> dict[str, list[tuple[int, object]]]:
    """topic: [(bag timestamp, decoded message)] of every message in the bag."""
    topics: dict[str, list[tuple[int, object]]] = {}
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, stamp, data in reader.messages():
            topics.setdefault(connection.topic, []).append((stamp, reader.deserialize(data, connection.msgtype)))
    return topics


@pytest.fixture(scope="module")
def recorded_run(tmp_path_factory):
    """Example 1 through the lockstep graph, recorded; what the nodes ended with."""
    bag = tmp_path_factory.mktemp("recorded") / "bag"
    with Graph() as graph:
        recorder = graph.add(BagRecorder, output=str(bag), use_sim_time=True)
        # The nodes come one at a time and the recorder hears each one's topics before the
        # next: the loop only runs once all three are there, and the bag has it from its start.
        sim = graph.add(RobotSimNode, mode="lockstep", enforce_joint_limits=False, **EXAMPLE.sim)
        graph.spin_until(
            lambda: all(recorder.matched(t) for t in ("joint_states", "/clock", "robot_description")),
            10,
            "the recorder to subscribe to the sim's topics",
        )
        controller = graph.add(KinematicControllerNode, use_sim_time=True, **EXAMPLE.controller)
        graph.spin_until(
            lambda: all(recorder.matched(t) for t in ("task_error", "velocity_commands")),
            10,
            "the recorder to subscribe to the controller's topics",
        )
        graph.add(ConstantPosePublisherNode, use_sim_time=True, **EXAMPLE.publisher_parameters)
        graph.spin_until(lambda: sim.sim.steps >= EXAMPLE.cycles, 60, f"{EXAMPLE.cycles} lockstep steps")
        graph.executor.remove_node(controller)  # no more commands: the sim holds its last state
        graph.spin_until(
            lambda: recorder.recorded("task_error") == controller.cycles == recorder.recorded("velocity_commands"),
            10,
            "every task_error and velocity_commands the controller published to be recorded",
        )
        states = recorder.recorded("joint_states")
        # The sim repeats its (final) state every 0.25 s while idle: two more and the last one is it.
        graph.spin_until(lambda: recorder.recorded("joint_states") >= states + 2, 10, "the sim's repeated state")
        recorder.close()
        yield {
            "bag": bag,
            "q": sim.sim.q.copy(),
            "velocity": sim.sim.velocity.copy(),
            "steps": sim.sim.steps,
            "dt_ns": sim.sim.dt_ns,
            "joint_names": list(sim.robot.joint_names),
            "urdf": sim.robot.urdf,
            "cycles": controller.cycles,
            "last_task_value": controller.last_task_value.copy(),
            "counts": dict(recorder.counts),
        }


@pytest.fixture(scope="module")
def core_run():
    return run_in_core(EXAMPLE)


def test_the_bag_holds_the_lockstep_run(recorded_run, core_run):
    run = recorded_run
    topics = read_bag(run["bag"])
    assert {"/joint_states", "/velocity_commands", "/task_error", "/reference", "/robot_description", "/clock"} <= set(
        topics
    )
    assert {topic: len(messages) for topic, messages in topics.items()} == run["counts"]

    errors = [message for _, message in topics["/task_error"]]
    assert len(errors) == run["cycles"] == run["steps"]
    for message in errors:
        assert len(message.data) == 6 and np.all(np.isfinite(message.data))
        assert message.layout.dim[0].label == POSE_COMPONENTS
    np.testing.assert_array_equal(errors[-1].data, run["last_task_value"])
    task_values = np.array([message.data for message in errors])
    np.testing.assert_allclose(task_values, core_run.task_values[: len(errors)], rtol=0, atol=1e-9)

    commands = [message for _, message in topics["/velocity_commands"]]
    assert len(commands) == run["cycles"]
    np.testing.assert_array_equal(commands[-1].data, run["velocity"])  # ideal integrator: u is the velocity

    states = [message for _, message in topics["/joint_states"]]
    assert all(list(message.name) == run["joint_names"] for message in states)
    np.testing.assert_array_equal(states[-1].position, run["q"])
    by_stamp = {}  # the sim repeats a state while it waits: one per stamp
    for message in states:
        by_stamp.setdefault(message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec, message)
    assert sorted(by_stamp) == [k * run["dt_ns"] for k in range(run["steps"] + 1)]  # every state, q_0 to q_N
    positions = np.array([by_stamp[stamp].position for stamp in sorted(by_stamp)])
    np.testing.assert_allclose(positions, core_run.positions[: len(positions)], rtol=0, atol=1e-9)

    descriptions = topics["/robot_description"]
    assert len(descriptions) == 1 and descriptions[0][1].data == run["urdf"]


def test_the_bag_records_offered_qos_and_sim_time(recorded_run):
    with AnyReader([recorded_run["bag"]], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
        errors = [stamp for c, stamp, _ in reader.messages() if c.topic == "/task_error"]
    assert qos["/robot_description"][0].durability.name == "TRANSIENT_LOCAL"
    assert qos["/joint_states"][0].durability.name == "VOLATILE"
    # with use_sim_time the receive time is the sim's: one cycle per dt
    spacing = np.diff(errors) / recorded_run["dt_ns"]
    assert np.median(spacing) == 1.0


def test_plot_run_writes_a_png_and_summarizes(recorded_run, core_run, tmp_path):
    output = tmp_path / "figures" / "run.png"
    summary = plot_run(recorded_run["bag"], output)
    assert output.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and output.stat().st_size > 10_000
    last = recorded_run["last_task_value"]
    assert summary.final_error == float(np.max(np.abs(last)))
    assert summary.final_task_value == list(last)
    assert summary.task_errors == summary.commands == recorded_run["cycles"]
    assert summary.components == POSE_COMPONENTS.split(",")
    assert 0.5 < summary.peak_command < 5.0
    # the bag's timestamps are the sim's times, so the settling time is the core loop's
    assert math.isclose(summary.duration, (recorded_run["cycles"] - 1) * 0.01, abs_tol=1e-9)
    assert summary.settling_time is not None
    assert math.isclose(summary.settling_time, settle_time(core_run), abs_tol=1e-9)
    text = summary.text()
    assert f"{summary.final_error:.3e}" in text and f"{recorded_run['cycles']} task_error" in text


def test_settling_time():
    times = np.arange(5.0)
    values = np.array([[1.0, 0.0], [1e-4, 0.0], [0.0, 2e-3], [0.0, 1e-4], [1e-4, -1e-4]])
    assert plot_run_module.settling_time(times, values) == 3.0
    assert plot_run_module.settling_time(times[:3], values[:3]) is None
    assert plot_run_module.settling_time(times[3:], values[3:]) == 3.0


@pytest.mark.parametrize("kind", ["missing", "garbage file", "empty directory"])
def test_plot_run_refuses_an_unreadable_bag(tmp_path, capsys, kind):
    path = tmp_path / "bag"
    if kind == "garbage file":
        path.write_bytes(b"not a bag\n" * 10)
    elif kind == "empty directory":
        path.mkdir()
    assert plot_run_module.main([str(path), "--output", str(tmp_path / "x.png")]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("plot_run: error: ") and captured.err.count("\n") == 1
    assert "Traceback" not in captured.err
    assert not (tmp_path / "x.png").exists()


def test_the_recorder_picks_up_a_late_latched_topic_into_sqlite3(graph, tmp_path):
    bag = tmp_path / "bag"
    recorder = graph.add(BagRecorder, output=str(bag), storage="sqlite3", topics=["chatter"])
    graph.spin_for(0.5)  # a few discovery rounds with no such topic
    talker = graph.node("talker")
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    publisher = talker.create_publisher(String, "chatter", latched)
    publisher.publish(String(data="before the recorder subscribed"))
    graph.spin_until(lambda: recorder.recorded("chatter") == 1, 10, "the latched message")
    for index in range(5):
        publisher.publish(String(data=f"message {index}"))
    graph.spin_until(lambda: recorder.recorded("chatter") == 6, 10, "all six messages")
    recorder.close()
    assert [m.data for _, m in read_bag(bag)["/chatter"]] == ["before the recorder subscribed"] + [
        f"message {i}" for i in range(5)
    ]
    assert "storage_identifier: sqlite3" in (bag / "metadata.yaml").read_text()


def test_the_recorder_refuses_an_existing_output(graph, tmp_path):
    with pytest.raises(ValueError, match="exists already"):
        graph.add(BagRecorder, output=str(tmp_path))


@pytest.mark.process
def test_the_demo_converges_and_writes_its_results(tmp_path):
    output = tmp_path / "example1"
    result = subprocess.run(
        [sys.executable, "-m", "graph_tools.demo", "--output", str(output)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=180,  # a hang guard: 46 s serially on a loaded machine, 80 s with four xdist workers beside it
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert "converged: every |r_i| < 0.001 after" in result.stdout
    assert (output / "bag" / "metadata.yaml").is_file()
    assert (output / "example1.png").read_bytes()[:4] == b"\x89PNG"
    assert (output / "example1.html").read_text().count("MeshCat.Viewer") == 1 and "3D view:" in result.stdout
