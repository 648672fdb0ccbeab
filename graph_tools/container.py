"""node_container: many of the package's nodes in one process, one rclpy context and one
EventsExecutor, from one YAML file, as a ROS 2 component container with a launch file.

    node_container FILE [--ros-args ...]

The file lists the nodes, each with the executable it would otherwise run as:

    nodes:
      - executable: robot_sim            # any node executable of the package
        namespace: /arm1                 # default: the root (or the container's __ns)
        name: robot_sim                  # default: the executable's node name
        params_file: ../robot_sim.yaml   # or a list; relative to this file's folder
        parameters: {mode: realtime}     # inline, over the files' values
        remappings: {joint_states: states}

Each node is built by the class its executable's main() hands to run_node, with the
namespace, name, params files and remappings as that executable's `--ros-args` (`-r __ns:=`,
`-r __node:=`, `--params-file`, `-r from:=to`) and the inline parameters as overrides, so it
behaves exactly as `<executable> --ros-args ...` would. The container's own `--ros-args`
are global arguments, given to every node (a log level, say). The nodes are built in the
file's order; the first that cannot start (a bad parameter, an unknown robot) stops the
start: the nodes built so far are destroyed, the node's name and reason are printed in one
line, exit 2. SIGINT or SIGTERM stops them all, exit 0. A malformed file is one line, exit 2.

A node's real-time options (robot_sim's and kinematic_controller's `thread_priority` and
`cpu_affinity`) act on the process, that is on every node of the container.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter

from ros_adapters.node_support import init_rclpy, load_yaml_file, params_file_problem, rcl_reason
from ros_adapters.spinning import spin_nodes

#: The node executables and the node class each one's main() runs, as module:class. Imported only
#: when a file names it, so a container pays no memory for the libraries of nodes it does not run
#: (OMPL for path_planner, matplotlib and meshcat for the views).
NODE_CLASSES: dict[str, str] = {
    "robot_sim": "robot_sim.node:RobotSimNode",
    "kinematic_controller": "kinematic_controller.node:KinematicControllerNode",
    "lqr_controller": "joint_controllers.lqr_node:LqrControllerNode",
    "joint_trajectory_controller": "joint_controllers.trajectory_server:TrajectoryServerNode",
    "path_planner": "path_planning.node:PathPlannerNode",
    "constant_pose_publisher": "task_publishers.constant_pose:ConstantPosePublisherNode",
    "circle_publisher": "task_publishers.circle:CirclePublisherNode",
    "lemniscate_publisher": "task_publishers.lemniscate:LemniscatePublisherNode",
    "waypoints_publisher": "task_publishers.waypoints:WaypointsPublisherNode",
    "joint_trajectory_publisher": "task_publishers.joint_trajectory:JointTrajectoryPublisherNode",
    "bag_record": "graph_tools.recording.bag_record:BagRecorder",
    "bag_play": "graph_tools.recording.bag_play:BagPlayer",
    "live_view": "graph_tools.views.live_view:LiveViewNode",
}


def node_class(executable: str) -> Callable[..., Node]:
    """The node class the executable's main() runs."""
    module, name = NODE_CLASSES[executable].split(":")
    return getattr(importlib.import_module(module), name)


ENTRY_KEYS = ("executable", "name", "namespace", "params_file", "parameters", "remappings")


class ContainerFileError(Exception):
    """The container file cannot be used; the text is the one-line reason."""


@dataclass(frozen=True)
class NodeEntry:
    """One node of the container file."""

    executable: str
    name: str = ""  # empty: the executable's own node name
    namespace: str = ""  # empty: the root, or the container's __ns remapping
    params_files: tuple[Path, ...] = ()
    parameters: dict[str, Any] = field(default_factory=dict)
    remappings: dict[str, str] = field(default_factory=dict)

    @property
    def label(self) -> str:
        """The node as the user wrote it: /namespace/name (executable)."""
        path = "/".join(part.strip("/") for part in (self.namespace, self.name or self.executable) if part.strip("/"))
        return f"/{path} ({self.executable})"

    def ros_arguments(self) -> list[str]:
        """The node's own `--ros-args`, as its executable's command line would carry them."""
        arguments = ["--ros-args"]
        if self.namespace:
            arguments += ["-r", f"__ns:={self.namespace}"]
        if self.name:
            arguments += ["-r", f"__node:={self.name}"]
        for path in self.params_files:
            arguments += ["--params-file", str(path)]
        for source, target in self.remappings.items():
            arguments += ["-r", f"{source}:={target}"]
        return arguments

    def build(self) -> Node:
        """The node, built as its executable's main() builds it, with these arguments."""
        overrides = [Parameter(name, value=value) for name, value in self.parameters.items()]
        return node_class(self.executable)(cli_args=self.ros_arguments(), parameter_overrides=overrides)


def read_container_file(path: Path) -> list[NodeEntry]:
    """The nodes `path` lists, every entry checked; ContainerFileError with the first problem."""
    try:
        content = load_yaml_file(path, "the container file")
    except ValueError as error:
        raise ContainerFileError(str(error)) from error
    if not isinstance(content, dict) or not isinstance(content.get("nodes"), list) or not content["nodes"]:
        raise ContainerFileError(f"{path} must be a mapping with a non-empty list `nodes`")
    if set(content) != {"nodes"}:
        raise ContainerFileError(f"{path}: unknown top-level keys {sorted(set(content) - {'nodes'})}")
    entries = [_entry(path, index, item) for index, item in enumerate(content["nodes"], start=1)]
    labels = [entry.label.split(" ")[0] for entry in entries]
    twice = sorted({label for label in labels if labels.count(label) > 1})
    if twice:
        raise ContainerFileError(f"{path}: two nodes with the same name {', '.join(twice)}: give each its own")
    return entries


def _entry(path: Path, index: int, item: Any) -> NodeEntry:
    """Entry number `index` of the file's `nodes`, checked."""
    where = f"{path}, node {index}"
    if not isinstance(item, dict):
        raise ContainerFileError(f"{where}: an entry must be a mapping with `executable`")
    unknown = sorted(set(item) - set(ENTRY_KEYS))
    if unknown:
        raise ContainerFileError(f"{where}: unknown keys {unknown} (known: {', '.join(ENTRY_KEYS)})")
    executable = item.get("executable")
    if executable not in NODE_CLASSES:
        raise ContainerFileError(f"{where}: executable must be one of {', '.join(NODE_CLASSES)}, got {executable!r}")
    for key in ("name", "namespace"):
        if not isinstance(item.get(key, ""), str):
            raise ContainerFileError(f"{where}: {key} must be a string")
    files = item.get("params_file", [])
    files = [files] if isinstance(files, str) else files
    if not isinstance(files, list) or not all(isinstance(name, str) for name in files):
        raise ContainerFileError(f"{where}: params_file must be a file name or a list of them")
    params_files = tuple(path.parent / name for name in files)  # absolute names stay as they are
    for params_file in params_files:
        problem = params_file_problem(["--ros-args", "--params-file", str(params_file)])
        if problem:
            raise ContainerFileError(f"{where}: {problem}")
    parameters = item.get("parameters", {})
    if not isinstance(parameters, dict):
        raise ContainerFileError(f"{where}: parameters must be a mapping of names to values")
    for name, value in parameters.items():
        try:
            Parameter(str(name), value=value)
        except (TypeError, ValueError) as error:
            raise ContainerFileError(f"{where}: parameter {name}: {error}") from error
    remappings = item.get("remappings", {})
    if not isinstance(remappings, dict) or not all(isinstance(v, str) for v in [*remappings, *remappings.values()]):
        raise ContainerFileError(f"{where}: remappings must be a mapping of topic names to topic names")
    return NodeEntry(
        executable,
        item.get("name", ""),
        item.get("namespace", ""),
        params_files,
        {str(name): value for name, value in parameters.items()},
        dict(remappings),
    )


def build_nodes(entries: Sequence[NodeEntry]) -> list[Node]:
    """Every entry's node, in order, in the default context (rclpy initialized).

    The first that cannot start raises ValueError naming it with its reason, after the
    nodes built before it are destroyed."""
    nodes: list[Node] = []
    try:
        for entry in entries:
            try:
                nodes.append(entry.build())
            except (ValueError, ParameterException) as error:
                raise ValueError(f"{entry.label} cannot start: {error}") from error
            except RCLError as error:  # a malformed remapping or name
                raise ValueError(f"{entry.label} cannot start: {rcl_reason(error)}") from error
    except BaseException:
        for node in nodes:
            node.destroy_node()
        raise
    return nodes


def parse_command_line(argv: Sequence[str]) -> argparse.Namespace:
    """The container file from the arguments before --ros-args (argparse exits on -h and errors)."""
    arguments = list(argv[1:])
    if "--ros-args" in arguments:
        arguments = arguments[: arguments.index("--ros-args")]
    parser = argparse.ArgumentParser(
        prog="node_container",
        usage="node_container [-h] FILE [--ros-args ...]",
        description="Start the nodes a YAML file lists in one process, on one executor; SIGINT or SIGTERM "
        "stops them all.",
        epilog=f"The file: `nodes:`, a list of entries with the keys {', '.join(ENTRY_KEYS)} (executable one "
        f"of {', '.join(NODE_CLASSES)}; params_file relative to the file's folder; parameters inline, over "
        "the files). Shipped: config/containers/example1.yaml, example2.yaml, example3.yaml.",
    )
    parser.add_argument("file", type=Path, help="the container YAML file listing the nodes")
    return parser.parse_args(arguments)


def main(args: list[str] | None = None) -> int:
    argv = sys.argv if args is None else args
    path = parse_command_line(argv).file
    try:
        entries = read_container_file(path)
    except ContainerFileError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if not init_rclpy(argv):
        return 2
    try:
        nodes = build_nodes(entries)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):  # Ctrl-C during the start: a shutdown
        rclpy.try_shutdown()
        return 0
    return spin_nodes(nodes)
