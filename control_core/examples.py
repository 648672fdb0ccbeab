"""The notes' Examples 1 and 2 (000) as parameter sets, runnable in the core or as a graph.

Each example names the parameters the three nodes take (robot_sim, kinematic_controller,
a task publisher); `run_in_core` runs the same thing with no ROS, through the same
factories, so the graph and the core cannot drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from control_core.closed_loop import ClosedLoopRun, run_closed_loop
from control_core.control.configuration import make_control_function, make_task
from control_core.control.control_law import KinematicControlLaw
from control_core.inverse_kinematics import InverseKinematics
from control_core.metrics import settling_time
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.trajectories import Circle, Trajectory, offset_pose
from control_core.simulation.simulator import SimulatedRobot

LINEAR = {"control_function": "linear", "gain": 2.0}
SATURATED = {"control_function": "saturated", "saturation": 0.25, "tolerance": 0.01}


@dataclass(frozen=True)
class Example:
    """One of the notes' runs: the nodes' parameters and the number of 0.01 s cycles."""

    name: str
    cycles: int
    controller: dict[str, Any]
    publisher: str  # the task publisher's executable
    publisher_parameters: dict[str, Any]
    sim: dict[str, Any] = field(default_factory=lambda: {"robot": "kuka_kr5", "dt": 0.01})


def _example_1(name: str, control: dict[str, Any]) -> Example:
    return Example(
        name,
        600,
        {"robot": "kuka_kr5", "task": "pose", **control},
        "constant_pose_publisher",
        {"robot": "kuka_kr5", "relative_to_start": True, "position": [-0.3, 0.2, -0.3]},
    )


def _example_2(name: str, control: dict[str, Any]) -> Example:
    return Example(
        name,
        1200,
        {"robot": "kuka_kr5", "task": "position_and_axis", "aligned_axis": "z", **control},
        "circle_publisher",
        {
            "radius": 0.2,
            "center": [0.0, 0.6, 0.6],
            "angular_speed": float(np.pi / 2),
            "plane": "xz",
            "fixed_axis": [0.0, 1.0, 0.0],
        },
    )


EXAMPLES = {
    example.name: example
    for example in (
        _example_1("example1_linear", LINEAR),
        _example_1("example1_saturated", SATURATED),
        _example_2("example2_linear", LINEAR),
        _example_2("example2_saturated", SATURATED),
    )
}


def trajectory_for(example: Example, robot: RobotModel, q0: np.ndarray) -> Trajectory:
    """The reference the example's task publisher streams, built from its parameters."""
    values = example.publisher_parameters
    if example.publisher == "constant_pose_publisher":
        kinematics = Kinematics(robot)
        kinematics.update(q0)
        start = kinematics.pose(robot.frame_id(robot.default_end_effector))
        return offset_pose(start, values["position"], [0.0, 0.0, 0.0])
    return Circle(values["radius"], values["center"], values["angular_speed"], values["plane"])


def law_for(example: Example, robot: RobotModel) -> KinematicControlLaw:
    values = example.controller
    task = make_task(robot, values["task"], robot.default_end_effector, values.get("aligned_axis", "z"))
    control_function = make_control_function(
        values["control_function"],
        values.get("gain", 2.0),
        values.get("saturation", 0.25),
        values.get("tolerance", 0.01),
    )
    return KinematicControlLaw(task, control_function)


def run_in_core(example: Example, enforce_limits: bool = False) -> ClosedLoopRun:
    """The example's run with no ROS: the notes' ideal integrator unless limits are enforced."""
    robot = RobotModel.shipped(example.sim["robot"])
    sim = SimulatedRobot(robot, example.sim["dt"], enforce_limits=enforce_limits)
    trajectory = trajectory_for(example, robot, sim.q)
    return run_closed_loop(law_for(example, robot), sim, trajectory.sample, example.cycles)


def settle_time(run: ClosedLoopRun, tolerance: float = 1e-3) -> float | None:
    """The first t from which every |r_i| stays below tolerance, or None if it never does."""
    return settling_time(run.time, run.task_values, tolerance)


def example1_goal_positions(robot: RobotModel) -> np.ndarray:
    """The KR5 configuration at Example 1's goal pose (the start's tool pose moved by
    (-0.3, 0.2, -0.3) m), by inverse kinematics from the start: what a planner aims at."""
    example = EXAMPLES["example1_linear"]
    target = trajectory_for(example, robot, robot.initial_positions).sample(0.0)
    solution = InverseKinematics(robot, robot.default_end_effector, seed=1).solve(target, robot.initial_positions)
    if not solution.success:
        raise ValueError(f"Example 1's goal pose has no IK solution: {solution.reason}")
    return solution.positions
