"""The lemniscate and waypoint streams drive the KR5 through the lockstep graph."""

from __future__ import annotations

import numpy as np

from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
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
