"""The notes' control cycle run entirely in the core, with no ROS (notes 000):

    for each cycle: q = get_configuration(); command = controller(q, t); set_command(command)

The controller is the ControllerStep the kinematic_controller node calls (law, recovery,
velocity limit, supervisor, output), so the graph of nodes (robot_sim, kinematic_controller,
a task publisher) in lockstep gives the same numbers as this loop, to the bit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from control_core.control.control_law import KinematicControlLaw
from control_core.control.controller_step import ControllerStep
from control_core.control.failure_detection import RecoveringLaw
from control_core.control.outputs import VelocityOutput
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
        commands: the interface's command at t_k (u, q_d or tau), shape (K, n).
        velocity_scales: s_k of the velocity limit (1: it did not bind), shape (K,).
        supervisor_stops: True where the supervisor replaced u by zero, shape (K,).
        recovery_states: the failure detection's state per cycle ('' without it), length K.
    """

    time: np.ndarray
    positions: np.ndarray
    task_values: np.ndarray
    commands: np.ndarray
    velocity_scales: np.ndarray
    supervisor_stops: np.ndarray
    recovery_states: tuple[str, ...]


def as_controller(law: ControllerStep | KinematicControlLaw | RecoveringLaw, dt: float) -> ControllerStep:
    """A bare law as a step on the velocity interface with no limit and no supervisor (the notes' loop)."""
    if isinstance(law, ControllerStep):
        return law
    if isinstance(law, RecoveringLaw):
        return ControllerStep(law.law, VelocityOutput(dt), recovery=law)
    return ControllerStep(law, VelocityOutput(dt))


def run_closed_loop(
    controller: ControllerStep | KinematicControlLaw | RecoveringLaw,
    robot: SimulatedRobot,
    reference: Callable[[float], PoseReference],
    cycles: int,
) -> ClosedLoopRun:
    """Run `cycles` cycles of `controller` on `robot` against `reference(t)`.

    The command goes to the robot interface the controller's output is for (velocity,
    position or effort); a bare law runs as `as_controller` makes it.
    """
    step = as_controller(controller, robot.dt)
    send = {
        "velocity": robot.set_velocity_command,
        "position": robot.set_position_command,
        "effort": robot.set_effort_command,
    }[step.interface]
    measured_velocity = step.interface == "effort"
    kinematics = Kinematics(robot.robot)
    time, positions, task_values, commands = [], [robot.q.copy()], [], []
    scales, stops, states = [], [], []
    for _ in range(cycles):
        t = robot.time
        kinematics.update(robot.q)  # get_configuration
        result = step.compute(kinematics, reference(t), t, robot.velocity.copy() if measured_velocity else None)
        send(result.command)  # set_configuration_speed, or the position / effort command
        robot.step()
        time.append(t)
        positions.append(robot.q.copy())
        task_values.append(result.task_value)
        commands.append(result.command)
        scales.append(result.velocity_scale)
        stops.append(result.verdict is not None and not result.verdict.allowed)
        states.append(result.recovery_state or "")
    return ClosedLoopRun(
        np.array(time),
        np.array(positions),
        np.array(task_values),
        np.array(commands),
        np.array(scales),
        np.array(stops),
        tuple(states),
    )
