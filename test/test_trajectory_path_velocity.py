"""joint_trajectory_controller's `path_velocity_control` through the graph (lockstep, one
process): path_planner plans the two-link arm around the notes' disc for the URDF's 100 N m
drives; robot_sim and the controller run a URDF whose effort limits are halved (the sim clamps
every torque to them), so the plan's timing is infeasible.

The path error is the distance of the measured q(t) from the geometric path of the trajectory
the controller received, min_s |q(t) - f(s)| with f(s) = q_d(t_0 + s T) its spline
(`path_error`: f sampled at 20,001 points, a k-d tree finds the nearest): f is the spline
itself, not anything path velocity control computes.

Measured (100 Hz lockstep, K_p 400, K_d 40; load average ~11): nominal T = 0.581 s; largest path
error plain 0.970 rad (90 torques clamped by the sim), path velocity control 0.0129 rad (1
clamped); at the goal within 1e-3 rad after 1.35 s plain, 1.32 s PVC (the core loop of
test_path_velocity_control.py, at 1 kHz on a time-optimal profile, stays within 0.0002 rad).
The trajectory's time ran at 0.49 of the clock from 50 ms on, reached its end 1.2 s after the
start, and the arm was within 1e-3 rad of the goal 0.12 s later. With the sim's dt at 2 ms
(500 Hz cycles) PVC's largest path error is 0.0024 rad (plain 0.95 rad), at the goal after
1.22 s: most of the 0.013 rad at 100 Hz is the cycle's zero-order hold.
"""

from __future__ import annotations

import numpy as np
import pytest
from control_msgs.msg import JointTrajectoryControllerState
from graph import Graph
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from control_core.control.path_velocity_control import SplineTiming, path_error
from control_core.model import robots
from control_core.simulation.simulator import Interface
from ros_adapters.messages import time_ns

pytest.importorskip("control_msgs.action")
from joint_controllers.trajectory_server import TrajectoryServerNode
from path_planning.node import PathPlannerNode
from robot_sim.node import RobotSimNode

WAIT = 120.0  # [s of wall time], every wait's bound
NS = 1_000_000_000
CONTROLLER_TOPIC = "/joint_trajectory_controller/joint_trajectory"
START, GOAL = [-0.2, 0.2], [1.4, 2.5]
DRIVE_FRACTION = 0.5  # the effort limits of the sim and the controller, of the plan's
GOAL_TOLERANCE = 1e-3  # [rad]


def weakened_urdf(fraction: float) -> str:
    """The two-link URDF with every effort limit scaled by `fraction`."""
    with open(robots.urdf_path("two_link_planar")) as file:
        text = file.read()
    assert text.count('effort="100.0"') == 2, "the two-link URDF's effort limits changed"
    return text.replace('effort="100.0"', f'effort="{100.0 * fraction}"')


def run(path_velocity_control: bool) -> dict[str, float]:
    """Plan, track with or without path velocity control; the run's figures."""
    urdf = weakened_urdf(DRIVE_FRACTION)
    with Graph() as graph:
        states: dict[int, np.ndarray] = {}
        trajectories: list[JointTrajectory] = []
        probe = graph.node("path_velocity_probe")
        probe.create_subscription(
            JointState, "joint_states", lambda m: states.__setitem__(time_ns(m.header.stamp), np.array(m.position)), 100
        )
        probe.create_subscription(JointTrajectory, CONTROLLER_TOPIC, trajectories.append, 10)
        scaling: list[float] = []
        probe.create_subscription(
            JointTrajectoryControllerState,
            "/joint_trajectory_controller/controller_state",
            lambda m: scaling.append(m.speed_scaling_factor),
            100,
        )
        goals = probe.create_publisher(JointState, "planning_goal", 10)
        sim = graph.add(
            RobotSimNode, mode="lockstep", robot_description=urdf, publish_tf=False, initial_positions=START
        )
        controller = graph.add(
            TrajectoryServerNode,
            use_sim_time=True,
            robot_description=urdf,
            command_interfaces=["effort"],
            path_velocity_control=path_velocity_control,
        )
        planner = graph.add(
            PathPlannerNode,
            robot="two_link_planar",
            world="two_link_notes",
            margin=0.01,
            planner="RRTConnect",
            seed=7,
            trajectory_topic=CONTROLLER_TOPIC,
        )
        graph.spin_until(lambda: planner.start is not None and sim.sim.steps > 5, WAIT, "the sim stepping")
        goals.publish(JointState(name=["joint_1", "joint_2"], position=GOAL))
        graph.spin_until(lambda: len(controller.spline.times_ns) > 2, WAIT, "the controller taking the plan")
        assert planner.counts["planned"] == 1, planner.last_failure
        spline = controller.spline
        duration = (spline.end_ns - spline.start_ns) / NS
        horizon_ns = spline.start_ns + round((3.0 * duration + 0.5) * NS)
        graph.spin_until(lambda: max(states) >= horizon_ns, WAIT, "the run's horizon")
        stamps = sorted(s for s in states if s >= spline.start_ns)
        q = np.array([states[s] for s in stamps])
        away = np.flatnonzero(np.abs(q - GOAL).max(axis=1) >= GOAL_TOLERANCE)
        arrival = np.inf if away.size and away[-1] == len(q) - 1 else (stamps[away[-1] + 1] - spline.start_ns) / NS
        return {
            "duration": duration,
            "path_error": float(path_error(SplineTiming(spline), q).max()),
            "arrival": arrival,
            "clamped": sim.sim.counters[Interface.EFFORT].clamped,
            "lowest_scaling": min(scaling),
            "refused": controller.counts["refused"] + controller.internal_errors,
        }


def test_path_velocity_control_keeps_the_arm_on_the_planned_path_under_halved_drives():
    plain, scaled = run(False), run(True)
    print(
        f"\ndrives at {DRIVE_FRACTION:.0%} of the plan's: nominal T = {plain['duration']:.3f} s; largest path error "
        f"plain {plain['path_error']:.4f} rad, path velocity control {scaled['path_error']:.5f} rad; at the goal "
        f"(within {GOAL_TOLERANCE} rad) after plain {plain['arrival']:.3f} s, PVC {scaled['arrival']:.3f} s; "
        f"clamped torques plain {plain['clamped']}, PVC {scaled['clamped']}; lowest speed_scaling_factor "
        f"plain {plain['lowest_scaling']:.3f}, PVC {scaled['lowest_scaling']:.3f}"
    )
    assert plain["refused"] == 0 and scaled["refused"] == 0
    assert plain["lowest_scaling"] == 1.0, "without the option the time runs at its rate"
    assert scaled["lowest_scaling"] < 0.9, "the controller was meant to slow the trajectory's time"
    assert scaled["path_error"] < 0.02, f"PVC left the path by {scaled['path_error']:.4g} rad"
    assert plain["path_error"] > 10.0 * scaled["path_error"], f"plain tracking's path error {plain['path_error']:.4g}"
    assert scaled["duration"] < scaled["arrival"] < 3.0 * scaled["duration"], "PVC reaches the goal, late"
