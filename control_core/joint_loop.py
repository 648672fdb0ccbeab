"""A joint-level torque control loop run entirely in the core, with no ROS:

    for each cycle k: (q_k, qd_k) = the robot's state; tau_k = controller(q_k, qd_k); apply tau_k for dt

on the simulator's effort interface (tau held over dt, clamped there to the effort limits and to
zero at passive joints). The graph (robot_sim in lockstep, a joint controller node) runs the
same cycle through joint_states and effort_commands and gives the same numbers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from control_core.model.dynamics import RigidBodyDynamics
from control_core.simulation.simulator import SimulatedRobot


@dataclass(frozen=True)
class JointLoopRun:
    """The history of K cycles.

    Attributes:
        time: t_k [s], (K + 1,). positions, velocities: q_k, qd_k, (K + 1, n) (the last row is the
        state after the last cycle). torques: tau_k as commanded, (K, n).
    """

    time: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    torques: np.ndarray


def run_effort_loop(
    torque_of: Callable[[np.ndarray, np.ndarray], np.ndarray], robot: SimulatedRobot, cycles: int
) -> JointLoopRun:
    """Run `cycles` cycles of tau = torque_of(q, qd) on `robot`'s effort interface."""
    positions, velocities, torques = [robot.q.copy()], [robot.velocity.copy()], []
    time = [robot.time]
    for _ in range(cycles):
        tau = torque_of(robot.q, robot.velocity)
        robot.set_effort_command(tau)
        robot.step()
        torques.append(np.array(tau, dtype=float))
        positions.append(robot.q.copy())
        velocities.append(robot.velocity.copy())
        time.append(robot.time)
    return JointLoopRun(
        np.array(time), np.array(positions), np.array(velocities), np.array(torques).reshape(cycles, -1)
    )


def run_drive_limited_loop(
    dynamics: RigidBodyDynamics,
    torque_of: Callable[[float, np.ndarray, np.ndarray], np.ndarray],
    q0: np.ndarray,
    drive_limit: np.ndarray,
    dt: float,
    cycles: int,
    disturbance: Callable[[float], np.ndarray] | None = None,
) -> JointLoopRun:
    """`cycles` cycles from rest at q0 of tau_k = torque_of(t_k, q_k, qd_k), applied clamped to
    +-drive_limit (drives weaker than the URDF's) plus a load disturbance d(t_k) the controller
    does not know, held over dt (RigidBodyDynamics.step); `torques` holds the commanded tau_k."""
    q, qd = np.array(q0, dtype=float), np.zeros(dynamics.n)
    positions, velocities, torques = [q], [qd], []
    for k in range(cycles):
        t = k * dt
        tau = np.asarray(torque_of(t, q, qd), dtype=float)
        applied = np.clip(tau, -drive_limit, drive_limit)
        if disturbance is not None:
            applied = applied + disturbance(t)
        q, qd = dynamics.step(q, qd, applied, dt)
        torques.append(tau)
        positions.append(q)
        velocities.append(qd)
    time = np.arange(cycles + 1) * dt
    return JointLoopRun(time, np.array(positions), np.array(velocities), np.array(torques).reshape(cycles, -1))
