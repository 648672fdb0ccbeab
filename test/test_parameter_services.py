"""Every parameter has a value through the services `ros2 param` uses, and a dump loads back.

`ros2 param dump` lists a node's parameters (rcl_interfaces/srv/ListParameters), then asks
for all the listed names in one GetParameters request; rclpy answers that request with no
values at all if one name has none. These tests do the same with an rclpy client, then
write the answer as `ros2 param dump` writes it (`/node: ros__parameters: ...`, dotted names
nested) and start a new node from it with `--params-file`.
"""

from __future__ import annotations

from typing import Any

import pytest
import yaml
from graph import Graph
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters
from rclpy.parameter import Parameter, parameter_value_to_python

from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from task_publishers.waypoints import WaypointsPublisherNode

STACK = {"tasks": ["reach", "level"], "reach.type": "position", "level.type": "position_and_axis"}
NODES = {
    "robot_sim": (RobotSimNode, {}),
    "kinematic_controller": (KinematicControllerNode, {}),
    "kinematic_controller_with_a_stack": (KinematicControllerNode, STACK),
    "waypoints_publisher": (WaypointsPublisherNode, {}),
}
#: Array parameters whose default is the empty list, by the node that declares them (README, issue 11).
EMPTY_BY_DEFAULT = {
    "robot_sim": {"initial_positions", "wrench_bias"},
    "kinematic_controller": {"tasks", "obstacles", "supervised_frames"},
    "kinematic_controller_with_a_stack": {"obstacles", "supervised_frames", "reach.frames", "reach.offset"},
    "waypoints_publisher": {"orientations_rpy"},
}


def call(graph, client_node, service_type, name: str, request: Any) -> Any:
    client = client_node.create_client(service_type, name)
    graph.spin_until(client.service_is_ready, 10.0, f"service {name}")
    future = client.call_async(request)
    graph.spin_until(future.done, 10.0, f"an answer from {name}")
    return future.result()


def dump(graph, node_name: str) -> tuple[dict[str, Any], dict[str, int]]:
    """{name: value} and {name: described type} of every parameter, the way `ros2 param dump` asks."""
    client = graph.node(f"param_client_{len(graph.nodes)}")
    listed = call(graph, client, ListParameters, f"/{node_name}/list_parameters", ListParameters.Request())
    names = list(listed.result.names)
    values = call(graph, client, GetParameters, f"/{node_name}/get_parameters", GetParameters.Request(names=names))
    assert len(values.values) == len(names), (
        f"get_parameters answered {len(values.values)} values for the {len(names)} listed names"
    )
    unset = [
        name for name, value in zip(names, values.values, strict=True) if value.type == ParameterType.PARAMETER_NOT_SET
    ]
    assert not unset, f"parameters with no value: {unset}"
    described = call(
        graph, client, DescribeParameters, f"/{node_name}/describe_parameters", DescribeParameters.Request(names=names)
    )
    types = {d.name: d.type for d in described.descriptors}
    value_types = {name: value.type for name, value in zip(names, values.values, strict=True)}
    assert value_types == types, "each value has the type its descriptor declares"
    return {name: parameter_value_to_python(v) for name, v in zip(names, values.values, strict=True)}, types


def dump_file(node_name: str, values: dict[str, Any]) -> str:
    """The YAML `ros2 param dump` writes: the node's full name, ros__parameters, dotted names nested."""
    nested: dict[str, Any] = {}
    for name, value in values.items():
        *groups, leaf = name.split(".")
        level = nested
        for group in groups:
            level = level.setdefault(group, {})
        level[leaf] = list(value) if isinstance(value, (list, tuple)) else value
    return yaml.dump({f"/{node_name}": {"ros__parameters": nested}}, default_flow_style=False)


@pytest.mark.parametrize("case", sorted(NODES))
def test_every_listed_parameter_has_a_value_and_a_dump_loads_back(graph, tmp_path, case):
    node_class, overrides = NODES[case]
    node = graph.add(node_class, **overrides)
    name = node.get_name()
    values, types = dump(graph, name)
    declared = set(node._specs)  # every spec the node declared, the per-task ones included
    assert declared <= set(values), f"not listed: {sorted(declared - set(values))}"
    for parameter in EMPTY_BY_DEFAULT[case]:
        assert values[parameter] == [], parameter
        assert types[parameter] in (ParameterType.PARAMETER_DOUBLE_ARRAY, ParameterType.PARAMETER_STRING_ARRAY)
    print(f"{case}: {len(values)} parameters listed, {len(values)} with a value")  # the count, for the report
    graph.executor.remove_node(node)
    graph.nodes.remove(node)
    node.destroy_node()  # its name is the new node's; the first graph is not spun again (queued timer events)

    path = tmp_path / "dump.yaml"
    path.write_text(dump_file(name, values))
    with Graph() as second:
        again = NODES[case][0](context=second.context, cli_args=["--ros-args", "--params-file", str(path)])
        second.nodes.append(again)
        second.executor.add_node(again)
        reloaded, reloaded_types = dump(second, name)
    assert reloaded == values
    assert reloaded_types == types


def test_an_empty_list_in_a_params_file_keeps_the_parameter_type(graph, tmp_path):
    path = tmp_path / "stack.yaml"
    path.write_text(
        "/kinematic_controller:\n  ros__parameters:\n    tasks: [reach]\n    supervised_frames: []\n"
        "    reach:\n      frames: []\n      offset: []\n"
    )
    controller = KinematicControllerNode(context=graph.context, cli_args=["--ros-args", "--params-file", str(path)])
    graph.nodes.append(controller)
    for name, kind in (
        ("supervised_frames", ParameterType.PARAMETER_STRING_ARRAY),
        ("reach.frames", ParameterType.PARAMETER_STRING_ARRAY),
        ("reach.offset", ParameterType.PARAMETER_DOUBLE_ARRAY),
    ):
        assert controller.get_parameter(name).value == []
        assert controller.describe_parameter(name).type == kind
    changed = controller.set_parameters_atomically([Parameter("supervised_frames", value=["tool0"])])
    assert changed.successful, changed.reason


def test_an_empty_python_list_given_in_code_is_the_empty_list_of_the_parameter_type(graph):
    """Parameter("tasks", value=[]) is a byte array to rclpy; the node takes it as the empty string list."""
    controller = graph.add(KinematicControllerNode, tasks=[], obstacles=[])
    assert controller.get_parameter("tasks").type_ == Parameter.Type.STRING_ARRAY
    assert controller.get_parameter("obstacles").type_ == Parameter.Type.DOUBLE_ARRAY
    assert controller.get_parameter("tasks").value == [] and controller.law.task.dimension == 6
    refused = controller.set_parameters([Parameter("tasks", value=["reach"])])[0]
    assert not refused.successful and "read-only" in refused.reason, "tasks stays read-only"
