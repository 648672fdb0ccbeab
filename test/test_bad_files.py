"""Bad files: a URDF with no inertias (effort refused with the reason, the other interfaces
work), an unknown joint type, a 50 MB URDF, a malformed or missing params file, and a
robot_description changed mid-run (refused live through the parameter service, as
`ros2 param set` asks). Each gives a one-line error and exit 2 at start, or a refused change,
or works; none a traceback."""

from __future__ import annotations

import re
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from processes import executable
from rcl_interfaces.msg import Parameter as ParameterMessage
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from control_core.model.robot_model import RobotModel
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode

REPO = Path(__file__).resolve().parents[1]
KR5_URDF = (REPO / "config" / "robots" / "kuka_kr5.urdf").read_text()
KR5 = RobotModel.shipped("kuka_kr5")


def _without_inertias(urdf: str) -> str:
    """The URDF with no <inertial> and no transmissions (whose rotor inertia would stand in)."""
    urdf = re.sub(r"<inertial>.*?</inertial>", "", urdf, flags=re.S)
    return re.sub(r"<transmission.*?</transmission>", "", urdf, flags=re.S)


def _run(name: str, arguments: list[str], timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([executable(name), *arguments], capture_output=True, text=True, timeout=timeout)


def _one_line_error(result: subprocess.CompletedProcess, *words: str) -> str:
    """Exit 2, no traceback, the error in one line of stderr that names `words`."""
    assert result.returncode == 2, (result.returncode, result.stdout[-2000:], result.stderr[-2000:])
    assert "Traceback" not in result.stderr, result.stderr
    errors = [line for line in result.stderr.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1, result.stderr
    for word in words:
        assert word in errors[0], errors[0]
    return errors[0]


def test_a_urdf_without_inertias_refuses_effort_with_the_reason_and_the_other_interfaces_work(graph):
    urdf = _without_inertias(KR5_URDF)
    assert "<inertial" not in urdf
    sim = graph.add(RobotSimNode, mode="lockstep", robot_description=urdf)
    probe = graph.node("probe")
    states: list[np.ndarray] = []
    probe.create_subscription(JointState, "joint_states", lambda m: states.append(np.array(m.position)), 100)
    publishers = {
        topic: probe.create_publisher(Float64MultiArray, topic, 10)
        for topic in ("effort_commands", "velocity_commands", "position_commands")
    }
    for topic, publisher in publishers.items():
        graph.spin_until(lambda p=publisher: p.get_subscription_count() > 0, 10, f"robot_sim on {topic}")
    graph.spin_until(lambda: states, 10, "joint_states")
    start = states[-1].copy()
    publishers["effort_commands"].publish(Float64MultiArray(data=[1.0] * 6))
    graph.spin_until(lambda: sim.sim.counters.rejected == 1, 5, "the effort command refused")
    assert "no inertia" in sim.last_rejection and "<inertial>" in sim.last_rejection, sim.last_rejection
    np.testing.assert_array_equal(sim.sim.q, start)
    # Velocity: one lockstep step of 0.1 rad/s; position: towards a target, at most at the limits.
    publishers["velocity_commands"].publish(Float64MultiArray(data=[0.1] * 6))
    graph.spin_until(lambda: sim.sim.steps == 1, 5, "a step on the velocity command")
    np.testing.assert_allclose(sim.sim.q, start + 0.1 * 0.01, atol=1e-12)
    publishers["position_commands"].publish(Float64MultiArray(data=(start + 0.005).tolist()))
    graph.spin_until(lambda: sim.sim.steps == 2, 5, "a step on the position command")
    np.testing.assert_allclose(sim.sim.q, start + 0.005, atol=1e-12)
    assert np.all(np.isfinite(sim.sim.q)) and sim.sim.counters.rejected == 1


def test_a_urdf_without_inertias_refuses_lower_level_control_at_start(tmp_path):
    path = tmp_path / "no_inertias.urdf"
    path.write_text(_without_inertias(KR5_URDF))
    arguments = ["--ros-args", "-p", f"robot_description_file:={path}", "-p", "lower_level_control:=true"]
    _one_line_error(_run("robot_sim", arguments), "no inertia")


@pytest.mark.parametrize("name", ["robot_sim", "kinematic_controller"])
def test_an_unknown_joint_type_exits_2_in_one_line(tmp_path, name):
    path = tmp_path / "helical.urdf"
    path.write_text(KR5_URDF.replace('type="revolute"', 'type="helical"', 1))
    _one_line_error(_run(name, ["--ros-args", "-p", f"robot_description_file:={path}"]), "robot description")


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("robot_sim:\n  ros__parameters:\n    dt: [0.01\n    mode: : realtime\n", ["not valid YAML", "line 4"]),
        ("- just\n- a list\n", ["not a mapping"]),
        (None, ["cannot read", "No such file"]),
    ],
    ids=["malformed", "a list", "missing"],
)
def test_a_bad_params_file_exits_2_in_one_line(tmp_path, text, words):
    path = tmp_path / "params.yaml"
    if text is not None:
        path.write_text(text)
    _one_line_error(_run("robot_sim", ["--ros-args", "--params-file", str(path)]), *words)


@pytest.mark.process
def test_an_inline_urdf_that_rcl_cannot_read_exits_2_in_one_line_that_names_the_way_around():
    """`-p robot_description:=<the KR5's URDF>`: rcl reads a -p value as YAML (rcl_parse_yaml_value), and the
    URDF's comments hold ': ', so rcl refuses the rule, quoting all of it; the error is one line (the rule cut at
    its first line) that names the ways that work."""
    result = _run("robot_sim", ["--ros-args", "-p", f"robot_description:={KR5_URDF}"])
    error = _one_line_error(result, "Couldn't parse parameter override rule", "robot_description_file", "params-file")
    assert KR5_URDF.splitlines()[1] not in result.stderr, "the URDF is not echoed"
    print(error)


def test_the_same_urdf_in_a_params_file_loads(graph, tmp_path):
    """The way around rcl's -p parsing: the URDF in a --params-file as a YAML block literal (`|`, the XML
    indented under it, as a user writes it by hand), read as it is."""
    path = tmp_path / "inline_urdf.yaml"
    indented = "".join(f"      {line}" if line.strip() else line for line in KR5_URDF.splitlines(keepends=True))
    path.write_text(f"robot_sim:\n  ros__parameters:\n    robot_description: |\n{indented}")
    assert yaml.safe_load(path.read_text())["robot_sim"]["ros__parameters"]["robot_description"] == KR5_URDF
    node = RobotSimNode(context=graph.context, cli_args=["--ros-args", "--params-file", str(path)])
    graph.nodes.append(node)
    assert node.get_parameter("robot_description").value == KR5_URDF
    assert node.robot.joint_names == KR5.joint_names and node.robot.urdf == KR5_URDF


def test_a_50_mb_urdf_loads_and_the_sim_runs(graph, tmp_path):
    """A valid URDF of 50 MB (a 50 MB comment inside the KR5's): the sim starts within a bound,
    publishes joint_states and the whole description on robot_description."""
    path = tmp_path / "big.urdf"
    path.write_text(KR5_URDF.replace("</robot>", "<!--" + "x" * (50 * 2**20) + "-->\n</robot>"))
    states: list[JointState] = []
    descriptions: list[int] = []
    probe = graph.node("probe")
    probe.create_subscription(JointState, "joint_states", states.append, 10)
    probe.create_subscription(
        String,
        "robot_description",
        lambda m: descriptions.append(len(m.data)),
        QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL),
    )
    log = (tmp_path / "robot_sim.log").open("wb")
    started = time.monotonic()
    process = subprocess.Popen(
        [executable("robot_sim"), "--ros-args", "-p", f"robot_description_file:={path}", "-p", "mode:=realtime"],
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    try:
        # Reading, parsing and publishing 50 MB took ~4 s here; 60 s leaves room for a loaded machine.
        graph.spin_until(lambda: states, 60, "joint_states from the sim of the 50 MB URDF")
        running = time.monotonic() - started
        graph.spin_until(lambda: descriptions, 30, "the 50 MB robot_description")
        assert descriptions[0] == path.stat().st_size
        assert list(states[-1].name) == KR5.joint_names
        assert process.poll() is None
    finally:
        process.send_signal(2)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        log.close()
    print(f"50 MB URDF: joint_states {running:.1f} s after the start, robot_description of {descriptions[0]} bytes")


@pytest.mark.parametrize("node_class", [RobotSimNode, KinematicControllerNode], ids=["robot_sim", "controller"])
def test_a_robot_description_changed_mid_run_is_refused_and_nothing_changes(graph, node_class):
    """Through the node's set_parameters service, as `ros2 param set` calls it."""
    node = graph.add(node_class)
    robot = node.robot
    client_node = graph.node("param_client")
    client = client_node.create_client(SetParameters, f"/{node.get_name()}/set_parameters")
    graph.spin_until(lambda: client.service_is_ready(), 10, "the set_parameters service")
    value = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=_without_inertias(KR5_URDF))
    future = client.call_async(
        SetParameters.Request(parameters=[ParameterMessage(name="robot_description", value=value)])
    )
    graph.spin_until(future.done, 10, "the answer of set_parameters")
    result = future.result().results[0]
    assert not result.successful and "read-only" in result.reason, result
    assert node.robot is robot and node.get_parameter("robot_description").value == ""
    print(f"{node.get_name()}: robot_description set live: refused, '{result.reason}'")
