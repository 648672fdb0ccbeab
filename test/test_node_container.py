"""node_container: the package's nodes in one process from one YAML file.

Example 1 through the container (the shipped file, in lockstep) gives the
core loop's states to the bit; a node that cannot start stops the whole start with its name
and reason; SIGINT stops every node with exit 0; a bad file is one line and exit 2.
"""

from __future__ import annotations

import dataclasses
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from processes import executable, logs, running
from rclpy.node import Node
from sensor_msgs.msg import JointState
from test_help import SCHEMAS

from graph_tools.container import NODE_CLASSES, ContainerFileError, main, node_class, read_container_file
from graph_tools.examples import EXAMPLES, run_in_core
from ros_adapters.messages import time_ns

ROOT = Path(__file__).resolve().parents[1]
CONTAINERS = ROOT / "config" / "containers"
#: The monitor in another process hears the states from when discovery matches it with the container, 0.3 s
#: to over 3 s in, when the graph may be thousands of steps on (4 runs here: first heard steps 0, 4236, 4659,
#: 4843; a run that waited for the state of step 1000 timed out having heard up to step 91687); and, falling
#: behind a graph of ~1500 steps/s, it misses some (the sim's publisher keeps 10: 81 of steps 4236..5316
#: once). The first CYCLES states it hears are compared with a core run as long as they reach.
CYCLES = 1000


def lockstep_variant(shipped: Path, folder: Path) -> Path:
    """The shipped container file with the sim in lockstep and the others on sim time."""
    content = yaml.safe_load(shipped.read_text())
    for entry in content["nodes"]:
        files = entry.get("params_file", [])
        entry["params_file"] = [str(shipped.parent / name) for name in ([files] if isinstance(files, str) else files)]
        lockstep = {"mode": "lockstep"} if entry["executable"] == "robot_sim" else {"use_sim_time": True}
        entry["parameters"] = {**entry.get("parameters", {}), **lockstep}
    path = folder / f"lockstep_{shipped.name}"
    path.write_text(yaml.safe_dump(content))
    return path


@pytest.mark.process
def test_example1_in_one_container_equals_the_core_loop_and_sigint_stops_it(graph, tmp_path):
    """The shipped file's params files are keyed by bare node names, so its nodes stay in the root namespace."""
    path = lockstep_variant(CONTAINERS / "example1.yaml", tmp_path)
    states: dict[int, np.ndarray] = {}
    monitor = graph.node("monitor")
    monitor.create_subscription(
        JointState, "joint_states", lambda m: states.setdefault(time_ns(m.header.stamp), np.array(m.position)), 1000
    )
    diagnostics: dict[str, str] = {}  # the last report of each node, to say where a stalled run stopped

    def keep_reports(message: DiagnosticArray) -> None:
        for status in message.status:
            diagnostics[status.name] = ", ".join(f"{pair.key}={pair.value}" for pair in status.values)[:400]

    monitor.create_subscription(DiagnosticArray, "/diagnostics", keep_reports, 100)
    dt_ns = 10_000_000
    with running({"node_container": [str(path)]}, tmp_path) as processes:
        container = processes["node_container"]
        try:
            graph.spin_until(lambda: len(states) >= CYCLES or container.exited() is not None, 90, f"{CYCLES} states")
        except AssertionError as stalled:
            last = max(states, default=-dt_ns) // dt_ns
            reports = "; ".join(f"{name}: {values}" for name, values in diagnostics.items())
            raise AssertionError(f"{stalled}; the last state heard was step {last}; diagnostics: {reports}") from None
        assert container.exited() is None, logs(tmp_path)
        container.popen.send_signal(signal.SIGINT)
        code = container.popen.wait(timeout=10)
    assert code == 0, logs(tmp_path)
    heard = sorted(k // dt_ns for k in states)[:CYCLES]
    expected = run_in_core(dataclasses.replace(EXAMPLES["example1_saturated"], cycles=heard[-1]), enforce_limits=True)
    np.testing.assert_array_equal(np.array([states[k * dt_ns] for k in heard]), expected.positions[heard])
    assert np.max(np.abs(expected.task_values[-1])) < 1e-3  # converged, so the container run did too
    print(f"container, lockstep Example 1: {len(heard)} states of steps {heard[0]}..{heard[-1]} equal the core loop")


@pytest.mark.process
def test_a_node_that_cannot_start_stops_the_start_with_its_name_and_reason(tmp_path):
    path = tmp_path / "bad_robot.yaml"
    path.write_text(
        "nodes:\n"
        "  - {executable: robot_sim, namespace: /arm1}\n"
        "  - {executable: kinematic_controller, namespace: /arm1, parameters: {robot: no_such_robot}}\n"
        "  - {executable: constant_pose_publisher, namespace: /arm1}\n"
    )
    result = subprocess.run([executable("node_container"), str(path)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result.stderr
    errors = [line for line in result.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "Traceback" not in result.stderr, result.stderr
    assert errors[0].startswith("error: /arm1/kinematic_controller (kinematic_controller) cannot start: ")
    assert "no_such_robot" in errors[0], errors[0]


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("nodes: [robot_sim\n", "is not valid YAML at line 2"),
        ("- robot_sim\n", "non-empty list `nodes`"),
        ("nodes: [{executable: robot_simm}]\n", "executable must be one of robot_sim,"),
        ("nodes: [{executable: robot_sim, namespaces: /a}]\n", "unknown keys ['namespaces']"),
        ("nodes: [{executable: robot_sim}, {executable: robot_sim}]\n", "two nodes with the same name /robot_sim"),
        ("nodes: [{executable: robot_sim, parameters: {dt: [1, a]}}]\n", "parameter dt:"),
        ("nodes: [{executable: robot_sim, params_file: missing.yaml}]\n", "cannot read the parameters file"),
        ("nodes: [{executable: robot_sim, remappings: [a]}]\n", "remappings must be a mapping"),
    ],
)
def test_a_bad_container_file_is_one_line_and_exit_2(tmp_path, capsys, text, reason):
    path = tmp_path / "container.yaml"
    path.write_text(text)
    with pytest.raises(ContainerFileError, match=None) as refused:
        read_container_file(path)
    assert reason in str(refused.value), str(refused.value)
    assert main(["node_container", str(path)]) == 2  # before rclpy starts
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and error.startswith("error: ") and reason in error, error


def test_the_shipped_container_files_are_read_and_every_node_executable_can_be_contained():
    for name in ("example1.yaml", "example2.yaml", "example3.yaml"):
        entries = read_container_file(CONTAINERS / name)
        assert [entry.executable for entry in entries][:2] == ["robot_sim", "kinematic_controller"], name
        assert all(path.is_file() for entry in entries for path in entry.params_files), name
    node_executables = {name for name, schema in SCHEMAS.items() if schema.subscribes or schema.publishes}
    assert node_executables == set(NODE_CLASSES)
    assert all(issubclass(node_class(name), Node) for name in NODE_CLASSES)


def test_a_container_imports_only_the_libraries_of_the_nodes_it_runs():
    """Example 2's nodes built from the container's table leave OMPL, matplotlib, meshcat and rosbags unimported
    (measured: 131 MB peak RSS against 238 MB with every node class imported)."""
    script = (
        "import sys\n"
        "from graph_tools.container import node_class\n"
        "for name in ('robot_sim', 'kinematic_controller', 'lemniscate_publisher'): node_class(name)\n"
        "print(sorted(m for m in ('ompl', 'matplotlib', 'meshcat', 'rosbags') if m in sys.modules))\n"
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60, check=True)
    assert result.stdout.strip() == "[]", result.stdout
