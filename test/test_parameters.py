"""Parameters: the shipped YAML files load, bad values are refused with a reason, nothing half-applied."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml
from graph import parameters
from processes import executable, ros_args
from rclpy.parameter import Parameter

from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from task_publishers.circle import CirclePublisherNode
from task_publishers.constant_pose import ConstantPosePublisherNode
from task_publishers.joint_trajectory import JointTrajectoryPublisherNode
from task_publishers.lemniscate import LemniscatePublisherNode
from task_publishers.waypoints import WaypointsPublisherNode

CONFIG = Path(__file__).resolve().parents[1] / "config"
NODES = {
    "robot_sim": RobotSimNode,
    "kinematic_controller": KinematicControllerNode,
    "constant_pose_publisher": ConstantPosePublisherNode,
    "circle_publisher": CirclePublisherNode,
    "lemniscate_publisher": LemniscatePublisherNode,
    "waypoints_publisher": WaypointsPublisherNode,
    "joint_trajectory_publisher": JointTrajectoryPublisherNode,
}


@pytest.mark.parametrize("name", sorted(NODES))
def test_each_shipped_parameter_file_loads_into_its_node(graph, name):
    path = CONFIG / f"{name}.yaml"
    expected = yaml.safe_load(path.read_text())[name]["ros__parameters"]
    node = NODES[name](context=graph.context, cli_args=["--ros-args", "--params-file", str(path)])
    graph.nodes.append(node)
    for key, value in expected.items():
        assert node.get_parameter(key).value == pytest.approx(value), key
        assert node.describe_parameter(key).description, f"{key} has no description"


def test_live_changes_are_checked_and_applied_whole(graph):
    controller = graph.add(KinematicControllerNode)
    law = controller.law
    refused = controller.set_parameters_atomically(
        [Parameter("gain", value=5.0), Parameter("end_effector_frame", value="gripper")]
    )
    assert not refused.successful and "gripper" in refused.reason
    assert controller.law is law and controller.get_parameter("gain").value == 2.0
    assert not controller.set_parameters([Parameter("damping", value=-1.0)])[0].successful
    assert not controller.set_parameters([Parameter("task", value="orientation")])[0].successful
    assert not controller.set_parameters([Parameter("robot", value="two_link_planar")])[0].successful
    assert controller.law is law
    assert controller.set_parameters_atomically(
        [Parameter("task", value="position"), Parameter("gain", value=5.0)]
    ).successful
    assert controller.law.task.dimension == 3 and controller.law.control_function.gain == 5.0


@pytest.mark.process
@pytest.mark.parametrize(
    ("executable_name", "parameters", "reason"),
    [
        ("robot_sim", {"mode": "fast"}, "mode must be one of"),
        ("robot_sim", {"robot": "r2d2"}, "no shipped robot 'r2d2'"),
        ("robot_sim", {"initial_positions": "[0.0, 1.0]"}, "initial_positions has 2 values"),
        ("kinematic_controller", {"end_effector_frame": "gripper"}, "no frame 'gripper'"),
        ("kinematic_controller", {"damping": -1.0}, "damping"),
        ("circle_publisher", {"center": "[0.0, 1.0]"}, "center must be 3"),
        ("circle_publisher", {"points_per_message": "0"}, "points_per_message out of range"),
    ],
)
def test_an_executable_with_a_bad_parameter_exits_with_one_line_reason(executable_name, parameters, reason):
    result = subprocess.run(
        [executable(executable_name), *ros_args(**parameters)], capture_output=True, text=True, timeout=60
    )
    assert result.returncode != 0
    assert reason in result.stderr, result.stderr
    assert "Traceback" not in result.stderr, result.stderr


def test_every_control_function_is_chosen_and_shaped_from_parameters(graph):
    from control_core.control.control_functions import ArctanControl, PowerControl

    controller = graph.add(KinematicControllerNode, control_function="arctan", gain=0.5, sharpness=20.0)
    assert isinstance(controller.law.control_function, ArctanControl)
    changed = controller.set_parameters_atomically(
        [Parameter("control_function", value="power"), Parameter("exponent", value=0.7)]
    )
    assert changed.successful, changed.reason
    assert isinstance(controller.law.control_function, PowerControl)


def test_a_task_stack_is_configured_per_task_and_bad_entries_are_refused_by_name(graph):
    stack = {
        "tasks": ["reach", "keep_z"],
        "reach.type": "position",
        "keep_z.type": "position_and_axis",
        "keep_z.gain": 7.0,
    }
    controller = graph.add(KinematicControllerNode, **stack)
    assert controller.law.task.dimension == 3 + 4
    np.testing.assert_array_equal(controller.law.control_function.gain, [2.0] * 3 + [7.0] * 4)
    changed = controller.set_parameters_atomically([Parameter("reach.gain", value=3.0)])
    assert changed.successful, changed.reason
    np.testing.assert_array_equal(controller.law.control_function.gain, [3.0] * 3 + [7.0] * 4)
    refused = controller.set_parameters_atomically([Parameter("keep_z.frames", value=["tool0", "link_3"])])
    assert not refused.successful and "keep_z.frames" in refused.reason
    with pytest.raises(ValueError, match=r"ball\.frames: a midpoint task needs two frames"):
        KinematicControllerNode(
            context=graph.context,
            parameter_overrides=parameters(tasks=["ball"], **{"ball.type": "midpoint", "ball.frames": ["tool0"]}),
        )
    # a relative task that takes its offset from the first state is checked before that state
    for frames, reason in ((["tool0"], "two frames"), (["tool0", "no_such_frame"], "no_such_frame")):
        with pytest.raises(ValueError, match=reason):
            KinematicControllerNode(
                context=graph.context,
                parameter_overrides=parameters(
                    tasks=["apart"], **{"apart.type": "relative_position", "apart.frames": frames}
                ),
            )


def test_partial_pose_keeps_the_chosen_rows(graph):
    controller = graph.add(KinematicControllerNode, task="partial_pose", position_components="xz", aligned_axes="y")
    assert controller.law.task.component_names == ("position_x", "position_z", "axis_y")
    refused = controller.set_parameters_atomically([Parameter("aligned_axes", value="w")])
    assert not refused.successful and "aligned_axes" in refused.reason
