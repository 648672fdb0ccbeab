"""plot_run's figures and summary: the recorded lockstep run, synthetic joint_states, partial bags."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from rosbags.rosbag2 import Writer
from rosbags.typesys import Stores, get_typestore
from test_bag_and_plot import recorded_run  # noqa: F401 (the module fixture)

from control_core import metrics
from graph_tools.plots import plot_run as plot_run_module
from graph_tools.plots.plot_run import figure_paths, plot_run

PNG = b"\x89PNG\r\n\x1a\n"
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
JOINT_STATE = "sensor_msgs/msg/JointState"


def assert_png(path) -> None:
    assert path.read_bytes()[:8] == PNG and 20_000 < path.stat().st_size < 2_000_000, path


def test_every_figure_of_the_recorded_run(recorded_run, tmp_path):  # noqa: F811
    output = tmp_path / "run.png"
    summary = plot_run(recorded_run["bag"], output)
    paths = figure_paths(output)
    assert [p.name for p in paths.values()] == [
        "run.png",
        "run_task.png",
        "run_commands.png",
        "run_joints.png",
        "run_path.png",
        "run_force.png",
    ]
    assert summary.figures == list(paths.values())  # the sim's wrist sensor is on: wrench is recorded
    for path in summary.figures:
        assert_png(path)
    # the ideal integrator's joint_states velocity is the command: the peak speeds agree
    assert summary.peak_joint_speed_source == "joint_states velocities"
    assert math.isclose(summary.peak_joint_speed, summary.peak_command, rel_tol=1e-12)
    assert summary.counts["joint_states"] == recorded_run["counts"]["/joint_states"]
    assert summary.jerk_rms is not None and summary.jerk_rms > 0
    assert summary.notes == []
    text = summary.text()
    assert "rad/s^3" in text and "missing" not in text and f"{summary.peak_joint_speed:.4g} rad/s" in text


def test_the_jerk_rms_of_the_recorded_run_is_the_third_difference_of_q(recorded_run, tmp_path):  # noqa: F811
    summary = plot_run(recorded_run["bag"], tmp_path / "run.png")
    run = plot_run_module.read_bag(recorded_run["bag"])
    dt = recorded_run["dt_ns"] * 1e-9
    q = run.joints.positions
    assert np.allclose(np.diff(run.joints.stamps), dt)
    expected = np.sqrt(np.mean((np.diff(q, n=3, axis=0) / dt**3) ** 2))
    assert math.isclose(summary.jerk_rms, expected, rel_tol=1e-6)


def write_joint_states(path, times, positions, velocities=None, names=("j1", "j2"), extra_topics=()) -> None:
    JointState = TYPESTORE.types[JOINT_STATE]
    Header = TYPESTORE.types["std_msgs/msg/Header"]
    Time = TYPESTORE.types["builtin_interfaces/msg/Time"]
    with Writer(path, version=8) as writer:
        connection = writer.add_connection("/joint_states", JOINT_STATE, typestore=TYPESTORE)
        for index, t in enumerate(times):
            ns = round(float(t) * 1e9)
            message = JointState(
                header=Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id=""),
                name=list(names),
                position=np.asarray(positions[index], dtype=np.float64),
                velocity=np.asarray(velocities[index] if velocities is not None else [], dtype=np.float64),
                effort=np.zeros(0, dtype=np.float64),
            )
            writer.write(connection, ns + 1_000_000_000, TYPESTORE.serialize_cdr(message, JOINT_STATE))


@pytest.mark.parametrize("with_velocities", [True, False])
def test_peak_speed_and_jerk_of_a_sine(tmp_path, with_velocities):
    a, w, dt = 0.5, 2 * math.pi, 0.001  # q = a sin(w t) over two periods
    times = np.arange(0.0, 2.0 + dt / 2, dt)
    positions = np.column_stack([a * np.sin(w * times), 0.5 * a * np.sin(w * times)])
    velocities = np.column_stack([a * w * np.cos(w * times), 0.5 * a * w * np.cos(w * times)])
    bag = tmp_path / "bag"
    write_joint_states(bag, times, positions, velocities if with_velocities else None)
    summary = plot_run(bag, tmp_path / "sine.png")
    assert math.isclose(summary.peak_joint_speed, a * w, rel_tol=1e-4)
    assert summary.peak_joint_speed_source == (
        "joint_states velocities" if with_velocities else "differences of joint_states positions"
    )
    jerk = np.sqrt((1 + 0.25) / 2) * a * w**3 / math.sqrt(2)  # RMS over both joints
    assert math.isclose(summary.jerk_rms, jerk, rel_tol=1e-3)
    assert summary.final_error is None and summary.task_errors == 0
    assert summary.counts == {"joint_states": len(times)}
    text = summary.text()
    for missing in ("task_error", "velocity_commands", "robot_description", "reference and target_pose"):
        assert any(note.startswith(missing) for note in summary.notes), missing
        assert f"missing: {missing}" in text
    assert f"{summary.jerk_rms:.4g} rad/s^3" in text
    paths = figure_paths(tmp_path / "sine.png")
    assert summary.figures == [paths["overview"], paths["joints"]]
    for path in summary.figures:
        assert_png(path)
    assert not paths["task"].exists() and not paths["path"].exists()


def test_repeated_states_count_once():
    stamps = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    q = stamps[:, None] ** 3  # jerk 6 everywhere
    assert math.isclose(plot_run_module.jerk_rms(stamps, q), 6.0, rel_tol=1e-9)
    assert plot_run_module.jerk_rms(stamps[:3], q[:3]) is None


def test_a_bag_of_other_topics_is_a_one_line_error(tmp_path, capsys):
    bag = tmp_path / "bag"
    String = TYPESTORE.types["std_msgs/msg/String"]
    with Writer(bag, version=8) as writer:
        connection = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=TYPESTORE)
        writer.write(connection, 1, TYPESTORE.serialize_cdr(String(data="hi"), "std_msgs/msg/String"))
    assert plot_run_module.main([str(bag), "--output", str(tmp_path / "x.png")]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith("plot_run: error: ") and captured.err.count("\n") == 1
    assert "no task_error" in captured.err
    assert not (tmp_path / "x.png").exists()


def test_the_metrics_and_the_bag_reader_load_without_matplotlib():
    """The run metrics live in the ground and the bag reader beside the figures: the notes'
    examples and bag_view import neither matplotlib nor the figures."""
    probe = (
        "import sys, graph_tools.examples, control_core.metrics\n"
        "import graph_tools.plots.run_data, graph_tools.views.bag_view\n"
        "print(sorted(m for m in sys.modules if m.startswith(('matplotlib', 'graph_tools.plots.figures'))))"
    )
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]", f"loaded: {result.stdout}"


def test_the_peak_speed_from_differences_of_q_is_the_largest_slope():
    stamps = np.array([0.0, 0.1, 0.3, 0.4])
    q = np.array([[0.0, 0.0], [0.1, -0.05], [0.2, -0.65], [0.2, -0.6]])  # slopes 1, 0.5 / -0.5, -3, 0 / 0.5
    assert math.isclose(metrics.peak_difference_speed(stamps, q), 3.0, rel_tol=1e-12)
    assert metrics.peak_magnitude(np.array([[1.0, np.nan], [-2.5, 0.0]])) == 2.5
