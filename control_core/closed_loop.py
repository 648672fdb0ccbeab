"""The notes' control cycle run entirely in the core, with no ROS (notes 000):

    for each cycle: q = get_configuration(); u = controller(q, t); set_configuration_speed(u)

The graph of nodes (robot_sim, kinematic_controller, a task publisher) runs the same cycle
through topics; in lockstep mode it gives the same numbers as this loop.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from control_core.control.control_law import KinematicControlLaw
from control_core.control.failure_detection import RecoveringLaw
from control_core.model.robot_model import Kinematics
from control_core.references.pose_reference import PoseReference
from control_core.simulation.simulator import SimulatedRobot


@dataclass(frozen=True)
class ClosedLoopRun:
    """The history of a run of K cycles.

    Attributes:
        time: t_k [s], shape (K,).
        positions: q_k, shape (K + 1, n) (the last row is the state after the last cycle).
        task_values: r(q_k, t_k), shape (K, g).
        commands: u_k, shape (K, n).
    """

    time: np.ndarray
    positions: np.ndarray
    task_values: np.ndarray
    commands: np.ndarray


def run_closed_loop(
    law: KinematicControlLaw | RecoveringLaw,
    robot: SimulatedRobot,
    reference: Callable[[float], PoseReference],
    cycles: int,
) -> ClosedLoopRun:
    """Run `cycles` control cycles of `law` on `robot` against `reference(t)` (a RecoveringLaw also gets t)."""
    kinematics = Kinematics(robot.robot)
    time, positions, task_values, commands = [], [robot.q.copy()], [], []
    for _ in range(cycles):
        t = robot.time
        kinematics.update(robot.q)  # get_configuration
        if isinstance(law, RecoveringLaw):  # its stall detection runs on time
            step = law.compute(kinematics, reference(t), t)
        else:
            step = law.compute(kinematics, reference(t))
        robot.set_velocity_command(step.command)  # set_configuration_speed
        robot.step()
        time.append(t)
        positions.append(robot.q.copy())
        task_values.append(step.task_value)
        commands.append(step.command)
    return ClosedLoopRun(np.array(time), np.array(positions), np.array(task_values), np.array(commands))
