"""The three executables as separate processes, in real time at 100 Hz, bring the KR5 to
Example 1's pose, through the sim's velocity, position and effort interfaces."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from processes import logs, ros_args, running
from sensor_msgs.msg import JointState

from control_core.model.robot_model import Kinematics, RobotModel
from control_core.time import seconds
from graph_tools.examples import EXAMPLES, controller_for, trajectory_for
from ros_adapters.messages import time_ns

#: serial: each run must converge within a bound of the sim's real-time stamps.
pytestmark = [pytest.mark.process, pytest.mark.serial]

EXAMPLE = EXAMPLES["example1_linear"]


@dataclass
class RealtimeRun:
    """What a monitor saw of one run: the sim's states and its last diagnostics."""

    stamps: np.ndarray  # (k,) [ns], the sim's own stamps
    positions: np.ndarray  # (k, n)
    velocities: np.ndarray  # (k, n)
    efforts: list[np.ndarray]  # the effort field of each state, as published
    errors: np.ndarray  # (k,) max |r_i| at each state, r from the published q
    sim_status: dict[str, str]  # robot_sim's /diagnostics values, the last received
    moving: int  # index of the first state with a nonzero velocity
    settle_time: float  # [s] from `moving` to the first state from which every |r_i| < 1e-3


def run_example_1_in_realtime(graph, tmp_path, output_interface: str) -> RealtimeRun:
    """robot_sim (realtime, 100 Hz), kinematic_controller (output_interface) and the constant
    pose publisher as processes, until every |r_i| < 1e-3 and 0.5 s more; fails with the logs."""
    robot = RobotModel.shipped("kuka_kr5")
    task = controller_for(EXAMPLE, robot, robot.initial_positions).law.task
    kinematics = Kinematics(robot)
    states: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = []
    statuses: list[dict[str, str]] = []
    monitor = graph.node("monitor")
    monitor.create_subscription(
        JointState,
        "joint_states",
        lambda m: states.append(
            (time_ns(m.header.stamp), np.array(m.position), np.array(m.velocity), np.array(m.effort))
        ),
        1000,
    )
    monitor.create_subscription(
        DiagnosticArray,
        "/diagnostics",
        lambda m: statuses.extend(
            {kv.key: kv.value for kv in status.values} for status in m.status if status.name == "robot_sim"
        ),
        100,
    )
    sim = {"robot_sim": ros_args(mode="realtime", **EXAMPLE.sim)}
    control = {
        "kinematic_controller": ros_args(output_interface=output_interface, **EXAMPLE.controller),
        EXAMPLE.publisher: ros_args(**EXAMPLE.publisher_parameters),
    }
    with running(sim, tmp_path) as sim_process:
        # The controller starts once the monitor hears the sim: a subscription matched late
        # (discovery takes up to ~3 s here) would miss the start and take a moved pose for it.
        try:
            graph.spin_until(lambda: states, 30, "joint_states from robot_sim")
        except AssertionError as failure:
            raise AssertionError(f"{failure}\n{logs(tmp_path)}") from None
        target = trajectory_for(EXAMPLE, robot, states[0][1]).sample(0.0)

        def error(q: np.ndarray) -> float:
            kinematics.update(q)
            return float(np.max(np.abs(task.evaluate(kinematics, target).value)))

        with running(control, tmp_path) as control_processes:
            try:
                graph.spin_until(lambda: np.any(states[-1][2]), 30, "the robot to move")
                graph.spin_until(lambda: error(states[-1][1]) < 1e-3, 15, "every |r_i| < 1e-3")
                graph.spin_for(0.5)  # it must stay there
                graph.spin_until(
                    lambda: statuses and statuses[-1].get("active_interface") == output_interface,
                    5,
                    f"robot_sim's /diagnostics reporting the {output_interface} interface",
                )
            except AssertionError as failure:
                seen = f"{len(states)} states, max |r_i| = {error(states[-1][1]):.3g} at the last"
                raise AssertionError(f"{failure} ({seen})\n{logs(tmp_path)}") from None
            alive = {name: p.exited() is None for name, p in {**sim_process, **control_processes}.items()}
    assert all(alive.values()), f"a process died: {alive}\n{logs(tmp_path)}"
    stamps = np.array([stamp for stamp, *_ in states])
    velocities = np.array([velocity for _, _, velocity, _ in states])
    moving = int(np.flatnonzero(np.any(velocities, axis=1))[0])
    assert moving > 0, "the first state the monitor heard was already moving"
    errors = np.array([error(q) for _, q, _, _ in states])
    assert errors[-1] < 1e-3
    settled = int(np.flatnonzero(errors >= 1e-3)[-1]) + 1
    return RealtimeRun(
        stamps=stamps,
        positions=np.array([q for _, q, _, _ in states]),
        velocities=velocities,
        efforts=[effort for *_, effort in states],
        errors=errors,
        sim_status=statuses[-1],
        moving=moving,
        settle_time=seconds(int(stamps[settled] - stamps[moving])),
    )


def test_realtime_processes_reach_example_1_pose_within_5_seconds(graph, tmp_path):
    """Measured on the sim's own stamps: from the first state the robot moves in to the
    first state from which every |r_i| stays below 1e-3, r computed from the published q."""
    run = run_example_1_in_realtime(graph, tmp_path, "velocity")
    assert run.settle_time <= 5.0, f"every |r_i| < 1e-3 only {run.settle_time:.2f} s after the robot started moving"
    print(f"every |r_i| < 1e-3 {run.settle_time:.2f} s after the robot started moving (the core loop: 3.03 s)")


@pytest.mark.parametrize(
    ("output_interface", "bound"),
    [
        # q_d = q_0 + integral of u on the ideal position interface: the velocity run's motion.
        ("position", 5.0),
        # Computed torque along the same reference on the KR5's rigid-body dynamics: measured
        # 3.09-3.18 s here (10 runs, also with a CPU hog); the bound leaves room for a loaded machine.
        ("effort", 8.0),
    ],
)
def test_realtime_processes_reach_example_1_pose_through_the_interface(graph, tmp_path, output_interface, bound):
    """The controller's position / effort output drives the sim's interface of that name; the
    same pose, within `bound` seconds of the sim's stamps after the robot starts moving."""
    run = run_example_1_in_realtime(graph, tmp_path, output_interface)
    status = run.sim_status
    assert status["active_interface"] == output_interface
    accepted = int(status[f"{output_interface}_commands"].split()[0])
    assert accepted > 100, f"robot_sim took only {accepted} {output_interface} commands: {status}"
    assert status["rejected_commands"] == "0", status
    assert status["watchdog_tripped"] == "False", status
    if output_interface == "effort":
        # The sim integrates the dynamics and reports the torques it applied.
        moving = run.efforts[run.moving :]
        assert all(len(effort) == 6 for effort in moving), "joint_states carries no effort on the effort run"
        applied = np.array(moving)
        assert np.all(np.isfinite(applied)) and np.any(np.abs(applied) > 1.0), "no torque in joint_states.effort"
    assert run.settle_time <= bound, (
        f"every |r_i| < 1e-3 only {run.settle_time:.2f} s after the robot started moving ({output_interface})"
    )
    print(f"{output_interface}: every |r_i| < 1e-3 {run.settle_time:.2f} s after the robot started moving")
