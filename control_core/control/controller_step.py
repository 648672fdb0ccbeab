"""One cycle of the kinematic controller, the same for the node and the core loop (notes 000).

Given the state (q, and qd for the effort output), the reference sample and t:

    u = J_r^{+(eps)} (F(r) - dr/dt)                the law (damping rule, null-space objective)
    u <- the random motion while recovering        RecoveringLaw, with failure_detection
    u <- s u,  s = min(1, min_i qdot_max_i / |u_i|)   limit_velocity: the direction is kept
    u <- 0 when q + u dt would cross a margin      the supervisor, on the u the robot will run
    command = output(u, q, qd)                     velocity u, position q_d, effort tau

The node converts messages and picks the reference sample; `run_closed_loop` drives a
SimulatedRobot; both call `ControllerStep.compute`, so the graph equals the core loop by
construction, limits, supervision and recovery included.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from control_core.control.control_law import KinematicControlLaw
from control_core.control.failure_detection import RecoveringLaw, State
from control_core.control.outputs import Output, limit_velocity
from control_core.control.supervision import Supervisor, Verdict
from control_core.model.robot_model import Kinematics
from control_core.references.pose_reference import PoseReference


class CycleResult(NamedTuple):
    """What one controller cycle computed.

    Attributes:
        command: for the output interface: u [rad/s], q_d [rad] or tau [N m], shape (n,).
        velocity: u after recovery, velocity limit and supervision [rad/s or m/s], (n,).
        task_value: r(q, t), shape (g,).
        velocity_scale: s of limit_velocity, 1 when the limit did not bind (or is off).
        verdict: the supervisor's, None without supervision.
        recovery_state: 'tracking', 'stalled' or 'recovering'; None without failure detection.
    """

    command: np.ndarray
    velocity: np.ndarray
    task_value: np.ndarray
    velocity_scale: float
    verdict: Verdict | None
    recovery_state: State | None


class ControllerStep:
    """The law, its recovery, the velocity limit, the supervisor and the output, in that order.

    Args:
        law: the control law (u from the task, F and the damped pseudoinverse).
        output: turns u into the interface's command; it holds the position / effort integral.
        velocity_limit: qdot_max (n,) [rad/s or m/s] u is scaled down to; None: not limited.
        supervisor: checks each u before it is sent; None: not supervised.
        recovery: a RecoveringLaw wrapping `law`; None: no failure detection.
    """

    def __init__(
        self,
        law: KinematicControlLaw,
        output: Output,
        velocity_limit: np.ndarray | None = None,
        supervisor: Supervisor | None = None,
        recovery: RecoveringLaw | None = None,
    ) -> None:
        if recovery is not None and recovery.law is not law:
            raise ValueError("the recovery must wrap the step's own law")
        self.law = law
        self.output = output
        self.velocity_limit = None if velocity_limit is None else np.asarray(velocity_limit, dtype=float)
        self.supervisor = supervisor
        self.recovery = recovery

    @property
    def interface(self) -> str:
        """The robot interface the commands are for: velocity, position or effort."""
        return self.output.interface

    def compute(
        self, kinematics: Kinematics, reference: PoseReference, t: float, qd: np.ndarray | None = None
    ) -> CycleResult:
        """The cycle at the state `kinematics` was updated at (q), the reference sample and t [s].

        qd [rad/s] is the measured velocity, used by the effort output only. q and qd are
        taken as n finite numbers: the adapters refuse any other state before it gets here
        (ros_adapters.joint_order), so the hot path does not check them twice.
        """
        q = kinematics.q
        if self.recovery is None:
            step = self.law.compute(kinematics, reference)
        else:
            step = self.recovery.compute(kinematics, reference, t)
        u, scale = step.command, 1.0
        if self.velocity_limit is not None:
            u, scale = limit_velocity(u, self.velocity_limit)
        verdict = None
        if self.supervisor is not None:
            verdict = self.supervisor.check(q, u)
            u = verdict.command
        recovery_state = None if self.recovery is None else self.recovery.state
        return CycleResult(self.output.command(u, q, qd), u, step.task_value, scale, verdict, recovery_state)

    def stop(self, q: np.ndarray, qd: np.ndarray | None = None) -> np.ndarray:
        """The command that stops the robot at the measured state for one cycle (Output.stop)."""
        return self.output.stop(q, qd)

    def __repr__(self) -> str:
        parts = [repr(self.recovery if self.recovery is not None else self.law)]
        parts.append("velocity limited" if self.velocity_limit is not None else "velocity not limited")
        if self.supervisor is not None:
            parts.append(repr(self.supervisor))
        return f"ControllerStep({', '.join(parts)}, {self.interface} output)"
