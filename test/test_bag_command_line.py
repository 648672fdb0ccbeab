"""bag_record and bag_play take the `ros2 bag record` / `ros2 bag play` forms users type from
habit (issue 11, point 4), beside `--ros-args`: the mapping to parameters, clashes refused in
one line with exit 2, and the real executables recording and playing with them."""

from __future__ import annotations

import subprocess

import pytest
from processes import executable, logs, running
from rosbags.rosbag2 import Reader
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, String
from test_replay import write_small_bag

from graph_tools.recording.bag_command_line import CommandLineError, with_ros2_bag_forms
from graph_tools.recording.bag_play import _play_options, _play_parameters
from graph_tools.recording.bag_record import _record_options, _record_parameters


def record_argv(*arguments: str) -> list[str]:
    return with_ros2_bag_forms(["bag_record", *arguments], "bag_record", _record_options, _record_parameters)


def play_argv(*arguments: str) -> list[str]:
    return with_ros2_bag_forms(["bag_play", *arguments], "bag_play", _play_options, _play_parameters)


@pytest.mark.parametrize(
    ("arguments", "parameters"),
    [
        (
            ["-o", "run", "-s", "sqlite3", "joint_states", "/tf"],
            ["output:='run'", "storage:='sqlite3'", "topics:=['joint_states', '/tf']"],
        ),
        (["--output", "007", "--topics", "a", "b"], ["output:='007'", "topics:=['a', 'b']"]),  # 007 stays a string
        (["-a"], ["all_topics:=true"]),
        (["--all-topics", "-o", "it's"], ["output:='it''s'", "all_topics:=true"]),
    ],
)
def test_record_forms_become_parameters(arguments, parameters):
    argv = record_argv(*arguments)
    assert argv[:2] == ["bag_record", "--ros-args"]
    assert argv[3::2] == parameters and set(argv[2::2]) == {"-p"}


@pytest.mark.parametrize(
    ("arguments", "parameters"),
    [
        (["run", "-r", "2", "-l"], ["bag:='run'", "rate:=2.0", "loop:=true"]),
        (["run", "--clock"], ["bag:='run'", "clock:=true"]),  # clock_rate keeps its 40 Hz, ros2 bag's default
        (
            ["run", "--clock", "100", "--topics", "a", "/b"],
            ["bag:='run'", "topics:=['a', '/b']", "clock:=true", "clock_rate:=100.0"],
        ),
        (["run", "--start-offset", "1.5"], ["bag:='run'", "start_offset:=1.5"]),
    ],
)
def test_play_forms_become_parameters(arguments, parameters):
    argv = play_argv(*arguments)
    assert argv[:2] == ["bag_play", "--ros-args"] and argv[3::2] == parameters


def test_ros_args_stay_and_help_passes_through_untouched():
    ros = ["--ros-args", "-p", "flush_period:=0.5", "-r", "__ns:=/arm1"]
    assert record_argv("-o", "run", *ros) == ["bag_record", *ros, "--ros-args", "-p", "output:='run'"]
    assert record_argv(*ros) == ["bag_record", *ros]
    for help_flag in ("-h", "--help"):
        assert record_argv("-o", "run", help_flag) == ["bag_record", "-o", "run", help_flag]
        assert play_argv(help_flag) == ["bag_play", help_flag]


@pytest.mark.parametrize(
    ("argv", "reason"),
    [
        (["-o", "a", "--ros-args", "-p", "output:=b"], "output is given twice"),
        (["-a", "joint_states"], "not allowed with"),
        (["joint_states", "--topics", "tf"], "not allowed with"),
        (["-s", "zip"], "invalid choice"),
        (["-o"], "expected one argument"),
    ],
)
def test_record_clashes_and_bad_values_are_refused(argv, reason):
    with pytest.raises(CommandLineError, match=reason):
        record_argv(*argv)


@pytest.mark.parametrize(
    ("argv", "reason"),
    [
        (["run", "--ros-args", "-p", "bag_play:bag:=other"], "bag is given twice"),
        (["run", "-r", "0"], "must be > 0"),
        (["run", "-r", "fast"], "not a number"),
        (["run", "--start-offset", "-1"], "must be >= 0"),
        (["run", "other"], "unrecognized arguments"),
    ],
)
def test_play_clashes_and_bad_values_are_refused(argv, reason):
    with pytest.raises(CommandLineError, match=reason):
        play_argv(*argv)


# The real executables ------------------------------------------------------------------------


@pytest.mark.process
@pytest.mark.parametrize(
    ("name", "arguments", "reason"),
    [
        ("bag_record", ["-o", "{tmp}/a", "--ros-args", "-p", "output:={tmp}/b"], "output is given twice"),
        ("bag_play", ["{tmp}/bag", "-r", "0"], "must be > 0"),
    ],
)
def test_a_clash_is_a_one_line_error_with_exit_2(tmp_path, name, arguments, reason):
    command = [executable(name), *(argument.format(tmp=tmp_path) for argument in arguments)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=30)
    assert result.returncode == 2, result
    assert result.stderr.startswith(f"{name}: error: ") and result.stderr.count("\n") == 1, result.stderr
    assert reason in result.stderr
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


@pytest.mark.process
def test_bag_record_with_ros2_bag_forms_records_what_they_say(graph, tmp_path):
    """`-o DIR -s sqlite3 TOPIC` records that topic alone into DIR as sqlite3 (DIR named 007:
    a string, not the number YAML would read), and `-a` records a topic outside the default
    list and leaves hidden ones out."""
    probe = graph.node("probe")
    samples = probe.create_publisher(Float64MultiArray, "samples", 100)
    other = probe.create_publisher(String, "other", 100)
    hidden = probe.create_publisher(String, "/_hidden", 100)
    runs = {"007": ["-s", "sqlite3", "samples"], "all": ["-a"]}
    for directory, arguments in runs.items():
        bag = tmp_path / directory
        log_directory = tmp_path / f"log_{directory}"
        log_directory.mkdir()
        with running({"bag_record": ["-o", str(bag), *arguments]}, log_directory):
            try:
                graph.spin_until(lambda: samples.get_subscription_count() > 0, 30, "bag_record subscribed to samples")
                for index in range(20):
                    samples.publish(Float64MultiArray(data=[float(index)]))
                    other.publish(String(data="x"))
                    hidden.publish(String(data="x"))
                graph.spin_for(1.0)  # reliable: the 20 messages reach the recorder
            except AssertionError as failure:
                raise AssertionError(f"{failure}\n{logs(log_directory)}") from None
        with Reader(bag) as reader:
            counts = {connection.topic: connection.msgcount for connection in reader.connections}
            storage = {path.suffix for path in bag.iterdir()} - {".yaml"}
        assert counts["/samples"] == 20, counts
        assert "/_hidden" not in counts, counts
        if directory == "007":
            assert set(counts) == {"/samples"} and storage == {".db3"}, (counts, storage)
        else:
            assert counts.get("/other") == 20 and storage == {".mcap"}, (counts, storage)


@pytest.mark.process
def test_bag_play_with_ros2_bag_forms_plays_what_they_say(graph, tmp_path):
    """`BAG -r 10 -l --clock 100 --topics /other --start-offset 0.25`: /other from 0.25 s of bag
    time on (its messages at 0.05, 0.25, 0.45, 0.65, 0.85 s: o1 to o4), looping, with /clock;
    /chatter not at all."""
    write_small_bag(tmp_path / "bag")
    heard: list[tuple[str, str]] = []
    clocks = []
    probe = graph.node("probe")
    for topic in ("/chatter", "/other"):
        probe.create_subscription(String, topic, lambda m, t=topic: heard.append((t, m.data)), 100)
    probe.create_subscription(Clock, "/clock", clocks.append, 100)
    arguments = [str(tmp_path / "bag"), "-r", "10", "-l", "--clock", "100", "--topics", "/other"]
    arguments += ["--start-offset", "0.25"]
    with running({"bag_play": arguments}, tmp_path) as processes:
        try:
            # Loops of 0.06 s: once matched, every loop is heard whole.
            graph.spin_until(lambda: [d for _, d in heard].count("o4") >= 3, 30, "three loops of /other")
        except AssertionError as failure:
            raise AssertionError(f"{failure}\n{logs(tmp_path)}") from None
        log = processes["bag_play"].log_path.read_text()
    assert {topic for topic, _ in heard} == {"/other"}
    assert {data for _, data in heard} == {"o1", "o2", "o3", "o4"}
    assert clocks, "no /clock from --clock"
    assert "at rate 10.0, publishing /clock" in log and "playing it again" in log, log
