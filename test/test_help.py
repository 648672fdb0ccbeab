"""`<executable> --help` and `-h`: usage, every parameter and topic, exit 0, no rclpy and no node.

The executables are the console scripts setup.py declares (read from its source). Each runs
as a process with a sitecustomize that makes rclpy.init, Context.init and Node.__init__ end
the process with status 97, so a --help that starts ROS or builds a node fails the test.
"""

from __future__ import annotations

import ast
import os
import subprocess
from pathlib import Path

import pytest
from processes import executable

from graph_tools.recording.parameters import BAG_PLAY, BAG_RECORD
from graph_tools.views.parameters import LIVE_VIEW
from joint_controllers.parameters import SCHEMA as LQR_CONTROLLER
from joint_controllers.trajectory_server_parameters import SCHEMA as JOINT_TRAJECTORY_CONTROLLER
from kinematic_controller.parameters import SCHEMA as KINEMATIC_CONTROLLER
from path_planning.parameters import SCHEMA as PATH_PLANNER
from robot_sim.parameters import SCHEMA as ROBOT_SIM
from task_publishers.parameters import CIRCLE, CONSTANT_POSE, JOINT_TRAJECTORY, LEMNISCATE, WAYPOINTS

ROOT = Path(__file__).resolve().parents[1]
SCHEMAS = {
    schema.executable: schema
    for schema in (
        ROBOT_SIM,
        KINEMATIC_CONTROLLER,
        CONSTANT_POSE,
        CIRCLE,
        LEMNISCATE,
        WAYPOINTS,
        JOINT_TRAJECTORY,
        BAG_RECORD,
        BAG_PLAY,
        LIVE_VIEW,
        LQR_CONTROLLER,
        JOINT_TRAJECTORY_CONTROLLER,
        PATH_PLANNER,
    )
}
#: The command-line tools (argparse): what their help must name, what they read and write.
TOOLS = {
    "plot_run": ("bag", "PNG"),
    "bag_repair": ("bag", "new", "output"),
    "bag_view": ("bag", "HTML"),
    "cspace_plot": ("world", "PNG"),
    "region_of_attraction": ("robot", "PNG"),
    "swing_up_plot": ("robot", "PNG"),
    "path_tracking_plot": ("torque", "PNG"),
    "node_container": ("YAML", "nodes", "namespace", "parameters", "SIGINT"),
}
FORBIDDEN = 97
#: [s] a hang guard on each --help: 15 s serially on a loaded machine, over 20 s with four xdist workers.
HELP_GUARD = 60
NO_ROS = f"""
import sys
import rclpy
import rclpy.context
import rclpy.node


def _forbidden(*args, **kwargs):
    print("--help initialized rclpy or built a node", file=sys.stderr)
    raise SystemExit({FORBIDDEN})


rclpy.init = _forbidden
rclpy.context.Context.init = _forbidden
rclpy.node.Node.__init__ = _forbidden
"""


def console_scripts() -> list[str]:
    """The names in setup.py's entry_points["console_scripts"] ("name = module:function")."""
    tree = ast.parse((ROOT / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values, strict=True):
                if isinstance(key, ast.Constant) and key.value == "console_scripts":
                    return [entry.value.split("=")[0].strip() for entry in value.elts]
    raise AssertionError("setup.py declares no console_scripts")


@pytest.fixture(scope="module")
def no_ros_environment(tmp_path_factory) -> dict[str, str]:
    folder = tmp_path_factory.mktemp("no_ros")
    (folder / "sitecustomize.py").write_text(NO_ROS)
    path = os.pathsep.join(filter(None, [str(folder), os.environ.get("PYTHONPATH")]))
    return dict(os.environ, PYTHONPATH=path)


def test_every_console_script_is_covered():
    assert sorted(console_scripts()) == sorted([*SCHEMAS, *TOOLS])


def test_the_guard_stops_a_script_that_starts_ros(no_ros_environment):
    """A node started under the guard (no --help) ends with the guard's status, not by running on."""
    result = subprocess.run(
        [executable("robot_sim")], env=no_ros_environment, capture_output=True, text=True, timeout=HELP_GUARD
    )
    assert result.returncode == FORBIDDEN, result.stderr


@pytest.mark.process
@pytest.mark.parametrize(("name", "flag"), [(name, "--help") for name in sorted(SCHEMAS)] + [("bag_record", "-h")])
def test_a_node_prints_its_parameters_and_topics_and_exits(no_ros_environment, name, flag):
    result = subprocess.run(
        [executable(name), flag], env=no_ros_environment, capture_output=True, text=True, timeout=HELP_GUARD
    )
    assert result.returncode == 0, result.stderr
    text = result.stdout
    assert text.startswith(f"usage: {name} "), text[:200]
    schema = SCHEMAS[name]
    listed = text[text.index("\nparameters (") :].splitlines()  # the topics come before
    missing = [spec.name for spec in schema.all_parameters if not any(f"  {spec.name} (" in line for line in listed)]
    assert not missing, f"parameters not in {name} --help: {missing}"
    for spec in schema.all_parameters:
        line = next(line for line in listed if line.startswith(f"  {spec.name} ("))
        assert "default" in line, line
        if spec.choices:
            assert all(choice in line for choice in spec.choices), line
        if spec.minimum is not None:
            assert "range [" in line, line
    topics = [topic.name for topic in schema.subscribes + schema.publishes]
    assert topics and all(topic in text for topic in topics)


@pytest.mark.process
@pytest.mark.parametrize("name", sorted(TOOLS))
def test_a_tool_says_what_it_reads_and_writes(no_ros_environment, name):
    result = subprocess.run(
        [executable(name), "--help"], env=no_ros_environment, capture_output=True, text=True, timeout=HELP_GUARD
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f"usage: {name} ")
    missing = [word for word in TOOLS[name] if word not in result.stdout]
    assert not missing, f"{name} --help does not mention {missing}:\n{result.stdout}"


def test_the_node_arguments_after_ros_args_are_not_help():
    from ros_adapters.node_support import help_requested

    assert help_requested(["robot_sim", "--help"])
    assert help_requested(["robot_sim", "-h", "--ros-args", "-p", "dt:=0.01"])
    assert not help_requested(["robot_sim", "--ros-args", "-p", "robot_description:=-h"])
    assert not help_requested(["robot_sim"])
