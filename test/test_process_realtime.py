"""The three executables as separate processes, in real time at 100 Hz, bring the KR5 to
Example 1's pose."""

from __future__ import annotations

import numpy as np
import pytest
from processes import logs, ros_args, running
from sensor_msgs.msg import JointState

from kinematic_control.examples import EXAMPLES, law_for, trajectory_for
from kinematic_control.messages import time_ns
from kinematic_control.robot_model import Kinematics, RobotModel
from kinematic_control.time import seconds

pytestmark = pytest.mark.process


def test_realtime_processes_reach_example_1_pose_within_5_seconds(graph, tmp_path):
    """Measured on the sim's own stamps: from the first state the robot moves in to the
    first state from which every |r_i| stays below 1e-3, r computed from the published q."""
    example = EXAMPLES["example1_linear"]
    robot = RobotModel.shipped("kuka_kr5")
    task = law_for(example, robot).task
    kinematics = Kinematics(robot)
    states: list[tuple[int, np.ndarray, np.ndarray]] = []
    monitor = graph.node("monitor")
    monitor.create_subscription(
        JointState,
        "joint_states",
        lambda m: states.append((time_ns(m.header.stamp), np.array(m.position), np.array(m.velocity))),
        1000,
    )
    sim = {"robot_sim": ros_args(mode="realtime", **example.sim)}
    control = {
        "kinematic_controller": ros_args(**example.controller),
        example.publisher: ros_args(**example.publisher_parameters),
    }
    with running(sim, tmp_path) as sim_process, running(control, tmp_path) as control_processes:
        try:
            graph.spin_until(lambda: states, 30, "joint_states from robot_sim")
            target = trajectory_for(example, robot, states[0][1]).sample(0.0)
            graph.spin_until(lambda: np.any(states[-1][2]), 30, "the robot to move")

            def error(q: np.ndarray) -> float:
                kinematics.update(q)
                return float(np.max(np.abs(task.evaluate(kinematics, target).value)))

            graph.spin_until(lambda: error(states[-1][1]) < 1e-3, 10, "every |r_i| < 1e-3")
            graph.spin_for(0.5)  # it must stay there
        except AssertionError as failure:
            raise AssertionError(f"{failure}\n{logs(tmp_path)}") from None
        alive = {name: p.exited() is None for name, p in {**sim_process, **control_processes}.items()}
    assert all(alive.values()), f"a process died: {alive}\n{logs(tmp_path)}"
    moving = next(i for i, (_, _, velocity) in enumerate(states) if np.any(velocity))
    errors = np.array([error(q) for _, q, _ in states[moving:]])
    assert errors[-1] < 1e-3
    settled = moving + int(np.flatnonzero(errors >= 1e-3)[-1]) + 1
    settle_time = seconds(states[settled][0] - states[moving][0])
    assert settle_time <= 5.0, f"every |r_i| < 1e-3 only {settle_time:.2f} s after the robot started moving"
    print(f"every |r_i| < 1e-3 {settle_time:.2f} s after the robot started moving (the core loop: 3.03 s)")
