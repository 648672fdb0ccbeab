"""The lemniscate and waypoint streams drive the KR5 through the lockstep graph."""

from __future__ import annotations

import numpy as np
from trajectory_msgs.msg import MultiDOFJointTrajectory

from control_core.references.pose_reference import PoseReference
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.messages import reference_message
from task_publishers.joint_trajectory import JointTrajectoryPublisherNode
from task_publishers.lemniscate import LemniscatePublisherNode
from task_publishers.waypoints import WaypointsPublisherNode


def run(graph, publisher, publisher_parameters, cycles, **controller):
    sim = graph.add(RobotSimNode, mode="lockstep", enforce_joint_limits=False)
    control = graph.add(KinematicControllerNode, use_sim_time=True, **controller)
    graph.add(publisher, use_sim_time=True, **publisher_parameters)
    graph.spin_until(lambda: sim.sim.steps >= cycles, 120, f"{cycles} lockstep steps")
    return control


def test_the_kr5_tracks_the_lemniscate_within_a_centimetre_after_the_first_lap(graph):
    control = run(graph, LemniscatePublisherNode, {}, 1200, task="position_and_axis", control_function="saturated")
    assert np.max(np.abs(control.last_task_value[:3])) < 0.01, control.last_task_value


def test_the_kr5_reaches_the_last_waypoint_and_holds_it(graph):
    waypoints = {"times": [0.0, 1.5, 3.0], "positions": [0.0, 0.56, 0.79, 0.2, 0.6, 0.6, -0.2, 0.6, 0.5]}
    control = run(graph, WaypointsPublisherNode, waypoints, 500, task="position")
    assert np.max(np.abs(control.last_task_value)) < 1e-3, control.last_task_value


def test_the_joint_task_follows_a_joint_trajectory_to_its_last_configuration(graph):
    last = [0.8, -1.4, 0.2, -0.3, 0.6, -0.2]
    trajectory = {"times": [0.0, 1.5], "positions": [1.57, -1.57, 0.0, 0.0, 0.0, 0.0, *last]}
    sim = graph.add(RobotSimNode, mode="lockstep")
    control = graph.add(KinematicControllerNode, use_sim_time=True, task="joint")
    graph.add(JointTrajectoryPublisherNode, use_sim_time=True, **trajectory)
    graph.spin_until(lambda: sim.sim.steps >= 500, 60, "500 lockstep steps")
    np.testing.assert_allclose(sim.sim.q, last, atol=1e-3)
    assert control.source == "joint_reference" and control.law.task.dimension == 6


def test_a_pose_stream_is_refused_by_the_joint_task_and_the_node_lives_on(graph):
    control = graph.add(KinematicControllerNode, task="joint")
    probe = graph.node("probe")
    publisher = probe.create_publisher(MultiDOFJointTrajectory, "reference", 10)
    graph.spin_until(lambda: publisher.get_subscription_count() > 0, 10, "the controller")
    publisher.publish(reference_message(PoseReference(np.zeros(3)), 0, "", ""))
    graph.spin_until(lambda: control.rejected["reference"] == 1, 5, "the pose stream refused")
    assert "joint_reference" in control.last_rejection
